//! Simplification: expand to the reduced polynomial form ([`Poly`]), then rebuild a compact
//! expression from it (common monomial factors, sign normalisation, multivariate Horner).
//!
//! Expansion is bounded: a subexpression whose expanded form would exceed
//! [`Simplifier::budget`] terms is kept as an opaque atom (with its own parts simplified),
//! so expression size cannot explode with the number of joints; the DAG keeps sharing it.
//!
//! Rebuilding factors atoms in a fixed priority: first symbols of kind
//! [`VarKind::Rate`] (velocities, accelerations, forces), then the others by how many terms
//! they occur in. So `C(q, qd)` becomes `sum(qd_i * coefficient_i(q))` and equal
//! coefficients in different entries are one shared node.

use std::collections::HashMap;
use std::fmt::Write as _;

use crate::expr::{Arena, Id, Node, VarKind};
use crate::number::Number;
use crate::poly::{Monomial, Poly};

/// A subexpression in simplified form.
#[derive(Clone, Debug)]
enum Form {
    /// Small enough to expand.
    Poly(Poly),
    /// Too large: an atom, standing for this (simplified) node.
    Atom(Id),
}

/// Simplifies expressions of one [`Arena`], memoising per node.
#[derive(Debug)]
pub struct Simplifier {
    /// The largest number of terms an expanded subexpression may have.
    pub budget: usize,
    forms: HashMap<Id, Form>,
    built: HashMap<Id, Id>,
    poly_built: HashMap<Vec<(Monomial, Number)>, Id>,
    class: HashMap<Id, VarKind>,
    work: u64,
}

impl Default for Simplifier {
    fn default() -> Simplifier {
        Simplifier::new()
    }
}

impl Simplifier {
    /// A simplifier with the default budget (256 terms).
    pub fn new() -> Simplifier {
        Simplifier::with_budget(256)
    }

    /// A simplifier that expands subexpressions of at most `budget` terms.
    pub fn with_budget(budget: usize) -> Simplifier {
        Simplifier {
            budget,
            forms: HashMap::new(),
            built: HashMap::new(),
            poly_built: HashMap::new(),
            class: HashMap::new(),
            work: 0,
        }
    }

    /// The work done so far: the number of polynomial terms of every subexpression form
    /// computed (each is kept in the memo, so this also measures the memory it holds,
    /// roughly 100 bytes a term). Deterministic, unlike time, so it can bound a derivation.
    pub fn work(&self) -> u64 {
        self.work
    }

    /// The simplified form of `id`: equal (as a function of its symbols) and canonical, so
    /// `simplify(a) == simplify(b)` whenever `a - b` reduces to zero within the budget.
    pub fn simplify(&mut self, arena: &mut Arena, id: Id) -> Id {
        if let Some(&b) = self.built.get(&id) {
            return b;
        }
        let r = match self.form(arena, id) {
            Form::Poly(p) => self.build(arena, &p),
            Form::Atom(a) => a,
        };
        self.built.insert(id, r);
        // The result is its own simplified form.
        self.built.insert(r, r);
        r
    }

    /// Simplifies `id` and keeps the result as an atom from now on: expressions built on it
    /// treat it as one symbol instead of expanding it. This is how the recursive algorithms
    /// keep each intermediate quantity (a velocity, a composite inertia) a shared temporary,
    /// as SYMORO does, so that the size of the equations grows with the chain's length
    /// instead of exploding. Constants and plain atoms are left as they are.
    pub fn freeze(&mut self, arena: &mut Arena, id: Id) -> Id {
        let r = self.simplify(arena, id);
        match self.form(arena, r) {
            Form::Poly(p) if p.len() <= 1 && p.terms().all(|(m, _)| m.len() <= 1) => {}
            _ => {
                self.forms.insert(r, Form::Atom(r));
                arena.mark_opaque(r);
            }
        }
        r
    }

    /// [`Simplifier::freeze`], also for a single power of one atom: a reciprocal `1 / x`
    /// that many products share is then computed once (one division) instead of once per
    /// product. Constants are left as they are.
    pub fn freeze_power(&mut self, arena: &mut Arena, id: Id) -> Id {
        let r = self.simplify(arena, id);
        if arena.as_num(r).is_none() && !matches!(arena.node(r), crate::Node::Var(_)) {
            self.forms.insert(r, Form::Atom(r));
            arena.mark_opaque(r);
        }
        r
    }

    /// The expanded, reduced polynomial of `id`, if within the budget.
    pub fn polynomial(&mut self, arena: &mut Arena, id: Id) -> Option<Poly> {
        match self.form(arena, id) {
            Form::Poly(p) => Some(p),
            Form::Atom(_) => None,
        }
    }

    fn form(&mut self, arena: &mut Arena, id: Id) -> Form {
        if let Some(f) = self.forms.get(&id) {
            return f.clone();
        }
        let f = self.compute_form(arena, id);
        self.work += match &f {
            Form::Poly(p) => p.len() as u64 + 1,
            Form::Atom(_) => 1,
        };
        self.forms.insert(id, f.clone());
        f
    }

    fn compute_form(&mut self, arena: &mut Arena, id: Id) -> Form {
        let budget = self.budget;
        match arena.node(id).clone() {
            Node::Num(n) => Form::Poly(Poly::constant(n)),
            Node::Var(_) => Form::Poly(Poly::atom(id)),
            Node::Sin(x) => {
                let x = self.simplify(arena, x);
                let s = arena.sin(x);
                self.atom_or_constant(arena, s)
            }
            Node::Cos(x) => {
                let x = self.simplify(arena, x);
                let c = arena.cos(x);
                self.atom_or_constant(arena, c)
            }
            Node::Sqrt(x) => {
                let x = self.simplify(arena, x);
                let r = arena.sqrt(x);
                self.atom_or_constant(arena, r)
            }
            Node::Sum(c, terms) => {
                let mut acc = Poly::constant(c);
                let mut fits = true;
                for &(t, k) in terms.iter() {
                    let p = self.as_poly(arena, t);
                    acc.add_scaled(&p, k);
                    if acc.len() > budget {
                        fits = false;
                        break;
                    }
                }
                if fits {
                    Form::Poly(acc)
                } else {
                    let parts: Vec<(Id, Number)> = terms
                        .iter()
                        .map(|&(t, k)| (self.simplify(arena, t), k))
                        .collect();
                    let mut all = parts;
                    let cid = arena.num(c);
                    all.push((cid, Number::ONE));
                    Form::Atom(arena.linear_combination(&all))
                }
            }
            Node::Product(k, factors) => {
                let mut acc = Poly::constant(k);
                let mut fits = true;
                for &(b, e) in factors.iter() {
                    let p = if e > 0 {
                        let base = self.as_poly(arena, b);
                        let mut partner = |a: Id| sin_partner(arena, a);
                        base.pow(e as u32, budget, &mut partner)
                    } else {
                        let base = self.simplify(arena, b);
                        let r = arena.pow(base, e);
                        Some(Poly::atom(r))
                    };
                    let next = p.and_then(|p| {
                        let mut partner = |a: Id| sin_partner(arena, a);
                        acc.mul(&p, budget, &mut partner)
                    });
                    match next {
                        Some(n) => acc = n,
                        None => {
                            fits = false;
                            break;
                        }
                    }
                }
                if fits {
                    Form::Poly(acc)
                } else {
                    let mut fs = vec![arena.num(k)];
                    for &(b, e) in factors.iter() {
                        let s = self.simplify(arena, b);
                        fs.push(arena.pow(s, e));
                    }
                    Form::Atom(arena.product(&fs))
                }
            }
        }
    }

    fn atom_or_constant(&mut self, arena: &Arena, id: Id) -> Form {
        match arena.as_num(id) {
            Some(n) => Form::Poly(Poly::constant(n)),
            None => Form::Poly(Poly::atom(id)),
        }
    }

    fn as_poly(&mut self, arena: &mut Arena, id: Id) -> Poly {
        match self.form(arena, id) {
            Form::Poly(p) => p,
            Form::Atom(a) => Poly::atom(a),
        }
    }

    /// Builds a compact expression for a reduced polynomial.
    pub fn build(&mut self, arena: &mut Arena, p: &Poly) -> Id {
        let key: Vec<(Monomial, Number)> = p.terms().map(|(m, c)| (m.clone(), *c)).collect();
        if let Some(&id) = self.poly_built.get(&key) {
            return id;
        }
        let id = self.build_uncached(arena, p);
        self.poly_built.insert(key, id);
        id
    }

    fn build_uncached(&mut self, arena: &mut Arena, p: &Poly) -> Id {
        if p.len() <= 1 {
            return match p.terms().next() {
                None => arena.int(0),
                Some((m, c)) => monomial_expr(arena, *c, m),
            };
        }
        let g = p.common_monomial();
        if !g.is_empty() {
            let rest = p.div_monomial(&g);
            let r = self.build(arena, &rest);
            let gm = monomial_expr(arena, Number::ONE, &g);
            return arena.mul(gm, r);
        }
        if p.leading_coefficient().is_some_and(|c| c.is_negative()) {
            let r = self.build(arena, &p.neg());
            return arena.neg(r);
        }
        let counts = p.atom_counts();
        let mut best: Option<(VarKind, std::cmp::Reverse<usize>, Id)> = None;
        for (&a, &n) in &counts {
            let key = (self.atom_class(arena, a), std::cmp::Reverse(n), a);
            if best.is_none_or(|b| key < b) {
                best = Some(key);
            }
        }
        let Some((_, _, x)) = best else {
            // Only a constant term can be left, and len() > 1 excludes that.
            return arena.int(0);
        };
        let (with, without) = p.split(x);
        let q = self.build(arena, &with);
        let xq = arena.mul(x, q);
        let r = self.build(arena, &without);
        arena.add(xq, r)
    }

    fn atom_class(&mut self, arena: &Arena, a: Id) -> VarKind {
        if let Some(&k) = self.class.get(&a) {
            return k;
        }
        let k = match arena.node(a) {
            Node::Var(v) => arena.symbol_kind(*v),
            _ => arena
                .free_symbols(a)
                .into_iter()
                .map(|v| arena.symbol_kind(v))
                .min()
                .unwrap_or(VarKind::Parameter),
        };
        self.class.insert(a, k);
        k
    }
}

/// The `cos(x)` partner of a `sin(x)` atom.
pub fn sin_partner(arena: &mut Arena, a: Id) -> Option<Id> {
    match arena.node(a) {
        Node::Sin(x) => {
            let x = *x;
            Some(arena.cos(x))
        }
        _ => None,
    }
}

/// `c * mono` as an expression.
pub fn monomial_expr(arena: &mut Arena, c: Number, mono: &Monomial) -> Id {
    let mut fs = Vec::with_capacity(mono.len() + 1);
    fs.push(arena.num(c));
    for &(a, e) in mono {
        fs.push(arena.pow(a, e as i32));
    }
    arena.product(&fs)
}

/// Total degree of a monomial.
pub fn degree(m: &Monomial) -> u32 {
    m.iter().map(|&(_, e)| e).sum()
}

/// `true` if atom `a`, written as one factor of a monomial (and possibly raised to a
/// power), must be parenthesised: a sum, a product, or a negative constant.
pub fn needs_parentheses(arena: &Arena, a: Id) -> bool {
    match arena.node(a) {
        Node::Sum(..) | Node::Product(..) => true,
        Node::Num(n) => n.is_negative(),
        Node::Var(_) | Node::Sin(_) | Node::Cos(_) | Node::Sqrt(_) => false,
    }
}

/// Writes a polynomial in expanded form, terms in canonical order: `0.5*x^2 - y + 3`;
/// `sin(qK)`, `cos(qK)` are written `sK`, `cK`.
pub fn format_poly(arena: &Arena, p: &Poly) -> String {
    if p.is_zero() {
        return "0".to_string();
    }
    let mut out = String::new();
    // highest degree first, constant last (a stable sort keeps canonical order otherwise)
    let mut terms: Vec<(&Monomial, &Number)> = p.terms().collect();
    terms.sort_by_key(|(m, _)| std::cmp::Reverse(degree(m)));
    for (i, (m, c)) in terms.into_iter().enumerate() {
        let neg = c.is_negative();
        let mag = c.abs();
        if i == 0 {
            if neg {
                out.push('-');
            }
        } else {
            out.push_str(if neg { " - " } else { " + " });
        }
        if m.is_empty() {
            let _ = write!(out, "{mag}");
            continue;
        }
        if !mag.is_one() {
            let _ = write!(out, "{mag}*");
        }
        for (j, &(a, e)) in m.iter().enumerate() {
            if j > 0 {
                out.push('*');
            }
            let atom = arena.display_short(a);
            if needs_parentheses(arena, a) {
                let _ = write!(out, "({atom})");
            } else {
                let _ = write!(out, "{atom}");
            }
            if e != 1 {
                let _ = write!(out, "^{e}");
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pythagoras_and_cancellation() {
        let mut a = Arena::new();
        let q = a.named("q", VarKind::Position);
        let s = a.sin(q);
        let c = a.cos(q);
        let s2 = a.mul(s, s);
        let c2 = a.mul(c, c);
        let e = a.add(s2, c2);
        let mut simp = Simplifier::new();
        let r = simp.simplify(&mut a, e);
        assert_eq!(a.as_num(r), Some(Number::ONE));
        // (s + c)^2 - 2 s c = 1
        let sc = a.add(s, c);
        let sq = a.pow(sc, 2);
        let p = a.mul(s, c);
        let two_sc = a.scale(p, Number::int(2));
        let e = a.sub(sq, two_sc);
        let r = simp.simplify(&mut a, e);
        assert_eq!(a.as_num(r), Some(Number::ONE));
        // s^4 - c^4 = s^2 - c^2 = 1 - 2 c^2
        let s4 = a.pow(s, 4);
        let c4 = a.pow(c, 4);
        let lhs = a.sub(s4, c4);
        let c2b = a.mul(c, c);
        let one = a.int(1);
        let rhs = a.sub(one, c2b);
        let rhs = a.sub(rhs, c2b);
        let l = simp.simplify(&mut a, lhs);
        let r = simp.simplify(&mut a, rhs);
        assert_eq!(l, r);
    }

    #[test]
    fn printed_polynomials_parse_back_to_their_value() {
        // A monomial whose atom is a sum (an opaque temporary): `2*y*(x + 1)^2` must not
        // print as `2*y*x + 1^2`.
        let mut a = Arena::new();
        let x = a.named("x", VarKind::Position);
        let y = a.named("y", VarKind::Rate);
        let one = a.int(1);
        let s = a.add(x, one);
        a.mark_opaque(s);
        let p = a.product(&[x, y]);
        a.mark_opaque(p);
        let mut poly = Poly::atom(s).pow(2, 64, &mut |_| None).unwrap();
        poly = poly.mul(&Poly::atom(y), 64, &mut |_| None).unwrap();
        poly.add_scaled(
            &Poly::atom(p).pow(3, 64, &mut |_| None).unwrap(),
            Number::int(2),
        );
        poly.add_scaled(&Poly::constant(Number::ratio(-3, 4)), Number::ONE);
        let text = format_poly(&a, &poly);
        assert!(
            text.contains("(x + 1)^2") && text.contains("(x*y)^3"),
            "{text}"
        );
        let mut b = Arena::new();
        let e = crate::parse::parse(&mut b, &text, &|_| VarKind::Position).unwrap();
        let value = |arena: &Arena, v: crate::expr::Var| match arena.symbol_name(v) {
            "x" => 0.7,
            _ => -1.3,
        };
        let want = {
            let (x, y) = (0.7f64, -1.3f64);
            y * (x + 1.0).powi(2) + 2.0 * (x * y).powi(3) - 0.75
        };
        let got = b.eval(&[e], &|v| value(&b, v))[0];
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }

    #[test]
    fn idempotent() {
        let mut a = Arena::new();
        let q = a.named("q", VarKind::Position);
        let v = a.named("v", VarKind::Rate);
        let s = a.sin(q);
        let c = a.cos(q);
        let k = a.num(Number::ratio(3, 7));
        let t = a.product(&[k, v, s, c, c]);
        let u = a.product(&[v, s]);
        let e = a.sum(&[t, u, c]);
        let mut simp = Simplifier::new();
        let r1 = simp.simplify(&mut a, e);
        let mut fresh = Simplifier::new();
        let r2 = fresh.simplify(&mut a, r1);
        assert_eq!(r1, r2);
    }
}
