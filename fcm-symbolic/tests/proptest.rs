//! Property tests of the computer algebra on random expression trees over three symbols
//! (with sines and cosines of them): simplification preserves the value, differentiation
//! agrees with finite differences, the canonical form is idempotent, and hash-consing gives
//! equal expressions equal ids.

use fcm_symbolic::{Arena, Id, Simplifier, Var, VarKind};
use proptest::prelude::*;

/// A random expression, built into an [`Arena`] by [`Tree::build`].
#[derive(Clone, Debug)]
enum Tree {
    Var(usize),
    Const(i8),
    Add(Box<Tree>, Box<Tree>),
    Sub(Box<Tree>, Box<Tree>),
    Mul(Box<Tree>, Box<Tree>),
    Pow(Box<Tree>, u8),
    Sin(Box<Tree>),
    Cos(Box<Tree>),
}

fn tree() -> impl Strategy<Value = Tree> {
    let leaf = prop_oneof![
        3 => (0usize..3).prop_map(Tree::Var),
        1 => (-4i8..=4).prop_map(Tree::Const),
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Add(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Sub(a.into(), b.into())),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Mul(a.into(), b.into())),
            (inner.clone(), 2u8..=3).prop_map(|(a, n)| Tree::Pow(a.into(), n)),
            inner.clone().prop_map(|a| Tree::Sin(a.into())),
            inner.prop_map(|a| Tree::Cos(a.into())),
        ]
    })
}

struct Symbols {
    vars: [Var; 3],
    ids: [Id; 3],
}

fn symbols(arena: &mut Arena) -> Symbols {
    let names = ["x", "y", "z"];
    let vars = names.map(|n| arena.symbol(n, VarKind::Position));
    let ids = vars.map(|v| arena.var(v));
    Symbols { vars, ids }
}

impl Tree {
    fn build(&self, a: &mut Arena, s: &Symbols) -> Id {
        match self {
            Tree::Var(k) => s.ids[*k],
            Tree::Const(c) => a.int(i128::from(*c)),
            Tree::Add(x, y) => {
                let (x, y) = (x.build(a, s), y.build(a, s));
                a.add(x, y)
            }
            Tree::Sub(x, y) => {
                let (x, y) = (x.build(a, s), y.build(a, s));
                a.sub(x, y)
            }
            Tree::Mul(x, y) => {
                let (x, y) = (x.build(a, s), y.build(a, s));
                a.mul(x, y)
            }
            Tree::Pow(x, n) => {
                let x = x.build(a, s);
                a.pow(x, i32::from(*n))
            }
            Tree::Sin(x) => {
                let x = x.build(a, s);
                a.sin(x)
            }
            Tree::Cos(x) => {
                let x = x.build(a, s);
                a.cos(x)
            }
        }
    }

    /// The value computed directly from the tree, in `f64`, independent of the arena.
    fn value(&self, p: &[f64; 3]) -> f64 {
        match self {
            Tree::Var(k) => p[*k],
            Tree::Const(c) => f64::from(*c),
            Tree::Add(x, y) => x.value(p) + y.value(p),
            Tree::Sub(x, y) => x.value(p) - y.value(p),
            Tree::Mul(x, y) => x.value(p) * y.value(p),
            Tree::Pow(x, n) => x.value(p).powi(i32::from(*n)),
            Tree::Sin(x) => x.value(p).sin(),
            Tree::Cos(x) => x.value(p).cos(),
        }
    }

    /// The largest magnitude of any subexpression: the scale rounding errors are relative to.
    fn scale(&self, p: &[f64; 3]) -> f64 {
        let here = self.value(p).abs();
        let below = match self {
            Tree::Var(_) | Tree::Const(_) => 0.0,
            Tree::Add(x, y) | Tree::Sub(x, y) | Tree::Mul(x, y) => x.scale(p).max(y.scale(p)),
            Tree::Pow(x, _) | Tree::Sin(x) | Tree::Cos(x) => x.scale(p),
        };
        here.max(below).max(1.0)
    }
}

fn eval(a: &Arena, s: &Symbols, id: Id, p: &[f64; 3]) -> f64 {
    a.eval(&[id], &|v: Var| {
        s.vars
            .iter()
            .position(|w| *w == v)
            .map_or(f64::NAN, |k| p[k])
    })[0]
}

fn point() -> impl Strategy<Value = [f64; 3]> {
    [-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0]
}

/// Small case counts keep the suite at a few seconds; `PROPTEST_CASES=10000` runs more.
fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn simplification_preserves_value(t in tree(), p in point()) {
        let mut a = Arena::new();
        let s = symbols(&mut a);
        let e = t.build(&mut a, &s);
        let simple = Simplifier::new().simplify(&mut a, e);
        let (want, built, got) = (t.value(&p), eval(&a, &s, e, &p), eval(&a, &s, simple, &p));
        let tol = 1e-9 * t.scale(&p).powi(2);
        prop_assert!((built - want).abs() <= tol, "built {built} vs tree {want}: {}", a.display(e));
        prop_assert!((got - want).abs() <= tol, "simplified {got} vs {want}: {} -> {}", a.display(e), a.display(simple));
    }

    #[test]
    fn derivative_matches_finite_differences(t in tree(), p in point(), k in 0usize..3) {
        let mut a = Arena::new();
        let s = symbols(&mut a);
        let e = t.build(&mut a, &s);
        let de = a.diff(e, s.vars[k]);
        let d = eval(&a, &s, de, &p);
        // central difference with Richardson extrapolation: error O(h^4)
        let h = 1e-3;
        let at = |x: f64| {
            let mut q = p;
            q[k] += x;
            t.value(&q)
        };
        let c = |h: f64| (at(h) - at(-h)) / (2.0 * h);
        let fd = (4.0 * c(h / 2.0) - c(h)) / 3.0;
        let scale = t.scale(&p);
        let tol = 1e-6 * scale.powi(3);
        prop_assert!((d - fd).abs() <= tol, "d/d{} {} = {} = {d}, finite differences {fd}", ["x", "y", "z"][k], a.display(e), a.display(de));
    }

    #[test]
    fn simplification_is_idempotent(t in tree()) {
        let mut a = Arena::new();
        let s = symbols(&mut a);
        let e = t.build(&mut a, &s);
        let once = Simplifier::new().simplify(&mut a, e);
        // the same simplifier, and a fresh one that has not seen `e`
        let mut again = Simplifier::new();
        let twice = again.simplify(&mut a, once);
        prop_assert_eq!(once, twice, "{} -> {} -> {}", a.display(e), a.display(once), a.display(twice));
        let mut same = Simplifier::new();
        let first = same.simplify(&mut a, e);
        prop_assert_eq!(first, same.simplify(&mut a, first));
    }

    #[test]
    fn hash_consing_gives_equal_ids(t in tree(), u in tree()) {
        let mut a = Arena::new();
        let s = symbols(&mut a);
        // the same tree built twice
        let e1 = t.build(&mut a, &s);
        let len = a.len();
        let e2 = t.build(&mut a, &s);
        prop_assert_eq!(e1, e2);
        prop_assert_eq!(a.len(), len, "rebuilding added nodes");
        // commuted and re-associated sums and products
        let f = u.build(&mut a, &s);
        let (ef, fe) = (a.add(e1, f), a.add(f, e1));
        prop_assert_eq!(ef, fe);
        let (ef, fe) = (a.mul(e1, f), a.mul(f, e1));
        prop_assert_eq!(ef, fe);
        let x = s.ids[0];
        let left = { let ef = a.add(e1, f); a.add(ef, x) };
        let right = { let fx = a.add(f, x); a.add(e1, fx) };
        prop_assert_eq!(left, right);
        let left = { let ef = a.mul(e1, f); a.mul(ef, x) };
        let right = { let fx = a.mul(f, x); a.mul(e1, fx) };
        prop_assert_eq!(left, right);
    }
}
