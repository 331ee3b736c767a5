//! Multiple-angle and angle-sum expansion: `sin(2*q2)` becomes `2*sin(q2)*cos(q2)`,
//! `cos(q1 - q2)` becomes `cos(q1)*cos(q2) + sin(q1)*sin(q2)`.
//!
//! The [`Simplifier`](crate::Simplifier) treats `sin(2*q2)` as an atom unrelated to
//! `sin(q2)`; after [`expand_trig`] every sine and cosine whose argument is an integer
//! combination of atoms (plus a constant) is a polynomial in the sines and cosines of those
//! atoms, so the simplifier's reduced polynomial decides equality again.
//!
//! ```
//! use fcm_symbolic::{expand_trig, Arena, Number, Simplifier, VarKind};
//!
//! let mut a = Arena::new();
//! let q = a.named("q", VarKind::Position);
//! let two_q = a.scale(q, Number::int(2));
//! let lhs = a.sin(two_q);
//! let (s, c) = (a.sin(q), a.cos(q));
//! let sc = a.mul(s, c);
//! let rhs = a.scale(sc, Number::int(2));
//! let lhs = expand_trig(&mut a, lhs);
//! let mut simp = Simplifier::new();
//! assert_eq!(simp.polynomial(&mut a, lhs), simp.polynomial(&mut a, rhs));
//! ```

use std::collections::HashMap;

use crate::expr::{Arena, Id, Node};
use crate::number::Number;

/// The largest multiple `n` in `sin(n*x)` that is expanded (larger ones stay atoms).
pub const MAX_MULTIPLE: i128 = 64;

/// Expands the sines and cosines of integer combinations of atoms in `id`.
pub fn expand_trig(arena: &mut Arena, id: Id) -> Id {
    TrigExpander::new().expand(arena, id)
}

/// [`expand_trig`] with a memo that persists across calls (expressions of one arena).
#[derive(Debug, Default)]
pub struct TrigExpander {
    memo: HashMap<Id, Id>,
}

impl TrigExpander {
    /// An empty memo.
    pub fn new() -> TrigExpander {
        TrigExpander::default()
    }

    /// The expanded form of `id`: equal as a function, with no `sin`/`cos` of a sum or of
    /// an integer multiple left (except multiples beyond [`MAX_MULTIPLE`]).
    pub fn expand(&mut self, arena: &mut Arena, id: Id) -> Id {
        if let Some(&r) = self.memo.get(&id) {
            return r;
        }
        let r = match arena.node(id).clone() {
            Node::Num(_) | Node::Var(_) => id,
            Node::Sum(c, terms) => {
                let mut parts = Vec::with_capacity(terms.len() + 1);
                parts.push((arena.num(c), Number::ONE));
                for &(t, k) in terms.iter() {
                    parts.push((self.expand(arena, t), k));
                }
                arena.linear_combination(&parts)
            }
            Node::Product(k, factors) => {
                let mut fs = Vec::with_capacity(factors.len() + 1);
                fs.push(arena.num(k));
                for &(b, e) in factors.iter() {
                    let x = self.expand(arena, b);
                    fs.push(arena.pow(x, e));
                }
                arena.product(&fs)
            }
            Node::Sqrt(x) => {
                let x = self.expand(arena, x);
                arena.sqrt(x)
            }
            Node::Sin(x) => {
                let x = self.expand(arena, x);
                match angle_terms(arena, x) {
                    Some((c, terms)) => sin_cos_of(arena, c, &terms).0,
                    None => arena.sin(x),
                }
            }
            Node::Cos(x) => {
                let x = self.expand(arena, x);
                match angle_terms(arena, x) {
                    Some((c, terms)) => sin_cos_of(arena, c, &terms).1,
                    None => arena.cos(x),
                }
            }
        };
        self.memo.insert(id, r);
        r
    }
}

/// `x = c + sum(n_i * atom_i)` with integer `n_i`, if it has that shape (nested sums and
/// scaled sums, as in `2*(q1 + q2)`, are flattened).
fn angle_terms(arena: &mut Arena, x: Id) -> Option<(Number, Vec<(Id, i128)>)> {
    let mut constant = Number::ZERO;
    let mut acc: Vec<(Id, Number)> = Vec::new();
    collect_angle(arena, x, Number::ONE, &mut constant, &mut acc, 0);
    let mut out = Vec::with_capacity(acc.len());
    for (atom, k) in acc {
        if k.is_zero() {
            continue;
        }
        let n = k.as_integer().filter(|n| n.abs() <= MAX_MULTIPLE)?;
        out.push((atom, n));
    }
    Some((constant, out))
}

fn collect_angle(
    arena: &mut Arena,
    x: Id,
    scale: Number,
    constant: &mut Number,
    acc: &mut Vec<(Id, Number)>,
    depth: usize,
) {
    let mut push = |atom: Id, k: Number| match acc.iter_mut().find(|(a, _)| *a == atom) {
        Some(e) => e.1 = e.1.add(k),
        None => acc.push((atom, k)),
    };
    match arena.node(x).clone() {
        Node::Num(n) => *constant = constant.add(n.mul(scale)),
        Node::Sum(c, terms) if depth < 16 => {
            *constant = constant.add(c.mul(scale));
            for &(t, k) in terms.iter() {
                collect_angle(arena, t, scale.mul(k), constant, acc, depth + 1);
            }
        }
        Node::Product(k, ref fs) if depth < 16 && !k.is_one() => {
            let unit = match k.recip() {
                Some(r) => arena.scale(x, r),
                None => return push(x, scale),
            };
            if fs.len() == 1 && fs[0].1 == 1 {
                collect_angle(arena, unit, scale.mul(k), constant, acc, depth + 1);
            } else {
                push(unit, scale.mul(k));
            }
        }
        _ => push(x, scale),
    }
}

/// `(sin, cos)` of `c + sum(n_i * atom_i)` by the angle-sum formulas.
fn sin_cos_of(arena: &mut Arena, c: Number, terms: &[(Id, i128)]) -> (Id, Id) {
    let cid = arena.num(c);
    let mut acc = (arena.sin(cid), arena.cos(cid));
    for &(atom, n) in terms {
        let m = multiple(arena, atom, n);
        acc = angle_sum(arena, acc, m);
    }
    acc
}

/// `(sin, cos)` of `n * atom`.
fn multiple(arena: &mut Arena, atom: Id, n: i128) -> (Id, Id) {
    let base = (arena.sin(atom), arena.cos(atom));
    let zero = arena.int(0);
    let mut acc = (zero, arena.int(1));
    for _ in 0..n.unsigned_abs() {
        acc = angle_sum(arena, acc, base);
    }
    if n < 0 {
        (arena.neg(acc.0), acc.1)
    } else {
        acc
    }
}

/// `(sin(a + b), cos(a + b))` from `(sin a, cos a)` and `(sin b, cos b)`.
fn angle_sum(arena: &mut Arena, (sa, ca): (Id, Id), (sb, cb): (Id, Id)) -> (Id, Id) {
    let (p, q) = (arena.mul(sa, cb), arena.mul(ca, sb));
    let s = arena.add(p, q);
    let (p, q) = (arena.mul(ca, cb), arena.mul(sa, sb));
    let c = arena.sub(p, q);
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{Var, VarKind};
    use crate::parse::parse;
    use crate::simplify::Simplifier;

    fn points(n: usize) -> Vec<[f64; 3]> {
        let mut state: u64 = 12345;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 8.0 - 4.0
        };
        (0..n).map(|_| [next(), next(), next()]).collect()
    }

    fn check(text: &str) {
        let mut a = Arena::new();
        let e = parse(&mut a, text, &|_| VarKind::Position).unwrap();
        let x = expand_trig(&mut a, e);
        let names = ["x", "y", "z"];
        let vars: Vec<Option<Var>> = names.iter().map(|n| a.lookup_symbol(n)).collect();
        for p in points(50) {
            let value = |v: Var| {
                vars.iter()
                    .position(|w| *w == Some(v))
                    .map_or(0.0, |i| p[i])
            };
            let (want, got) = (a.eval(&[e], &value)[0], a.eval(&[x], &value)[0]);
            assert!(
                (want - got).abs() < 1e-9 * (1.0 + want.abs()),
                "{text} at {p:?}: {want} vs {got}"
            );
        }
        // no sine or cosine of a sum or of a multiple is left
        let mut stack = vec![x];
        while let Some(n) = stack.pop() {
            if let Node::Sin(arg) | Node::Cos(arg) = a.node(n) {
                let atomic = match a.node(*arg) {
                    Node::Sum(..) | Node::Num(_) => false,
                    Node::Product(k, _) => k.is_one(),
                    _ => true,
                };
                assert!(atomic, "{text}: left {}", a.display(n));
            }
            stack.extend(a.node(n).children());
        }
    }

    #[test]
    fn numerically_equal_at_random_points() {
        for t in [
            "sin(2*x)",
            "cos(2*x)",
            "sin(3*x) + cos(-4*x)",
            "sin(x + y)",
            "cos(x - y)",
            "sin(2*x - 3*y + z) * cos(x + y)",
            "cos(2*(x + y))^2 - s(-x)",
            "sin(x + 0.5) - cos(1 - 2*y)",
            "sin(2*sin(2*x))",
            "sqrt(2 + cos(2*x))",
            "x*y + 3",
        ] {
            check(t);
        }
    }

    #[test]
    fn identities_hold_exactly() {
        let mut a = Arena::new();
        let mut simp = Simplifier::new();
        let mut ex = TrigExpander::new();
        for (l, r) in [
            ("sin(2*x)", "2*s(x)*c(x)"),
            ("cos(2*x)", "c(x)^2 - s(x)^2"),
            ("cos(2*x)", "1 - 2*s(x)^2"),
            ("sin(x + y)", "s(x)*c(y) + c(x)*s(y)"),
            ("cos(x - y)", "c(x)*c(y) + s(x)*s(y)"),
            ("sin(3*x)", "3*s(x) - 4*s(x)^3"),
            ("x/2*s(2*x)", "x*s(x)*c(x)"),
        ] {
            let le = parse(&mut a, l, &|_| VarKind::Position).unwrap();
            let re = parse(&mut a, r, &|_| VarKind::Position).unwrap();
            let le = ex.expand(&mut a, le);
            let re = ex.expand(&mut a, re);
            assert_eq!(
                simp.polynomial(&mut a, le),
                simp.polynomial(&mut a, re),
                "{l} = {r}"
            );
        }
    }

    #[test]
    fn non_integer_multiples_stay_atoms() {
        let mut a = Arena::new();
        let e = parse(&mut a, "sin(x/2) + cos(1000*x)", &|_| VarKind::Position).unwrap();
        assert_eq!(expand_trig(&mut a, e), e);
    }
}
