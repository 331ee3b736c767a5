//! The expression DAG: a hash-consed arena of nodes addressed by [`Id`].
//!
//! Every distinct subexpression exists once. Children are always created before their
//! parents, so arena order is a topological order, and the arena is already a straight-line
//! program (as egg's `RecExpr`). The constructors canonicalise: sums and products are
//! flattened and sorted, like terms and like factors are collected, constants are folded
//! (exactly, where they are exact), and `x + 0`, `x * 1`, `x * 0`, `x^1`, `x^0` vanish.

use std::collections::BTreeMap;
use std::collections::HashMap;
use std::fmt;

use crate::number::{Number, Rational};

/// A handle to a node in an [`Arena`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(u32);

impl Id {
    /// The index of the node in its arena.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The handle of the node at `index` (an index below the arena's length).
    pub(crate) fn from_index(index: usize) -> Id {
        Id(index as u32)
    }
}

/// A handle to a symbol (variable) in an [`Arena`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Var(u32);

impl Var {
    /// The index of the symbol in its arena.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a symbol stands for. Simplification factors symbols of earlier kinds first, so
/// that, e.g., the coefficient of each velocity product in `C(q, qd)` becomes one shared
/// subexpression of `q`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum VarKind {
    /// An input the result is linear or quadratic in (velocity, acceleration, force).
    Rate,
    /// A joint position.
    Position,
    /// A model parameter kept symbolic.
    Parameter,
}

/// One node of the DAG.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant.
    Num(Number),
    /// A symbol.
    Var(Var),
    /// `constant + sum(coefficient * term)`: terms sorted and distinct, coefficients
    /// nonzero, no term is a constant, a sum, or a product with a coefficient other than 1.
    Sum(Number, Box<[(Id, Number)]>),
    /// `coefficient * product(base ^ exponent)`: bases sorted and distinct, exponents
    /// nonzero, no base is a constant or a product.
    Product(Number, Box<[(Id, i32)]>),
    /// `sin(x)`.
    Sin(Id),
    /// `cos(x)`.
    Cos(Id),
    /// `sqrt(x)`.
    Sqrt(Id),
}

impl Node {
    /// The children of this node, in order.
    pub fn children(&self) -> Vec<Id> {
        match self {
            Node::Num(_) | Node::Var(_) => Vec::new(),
            Node::Sum(_, t) => t.iter().map(|&(id, _)| id).collect(),
            Node::Product(_, f) => f.iter().map(|&(id, _)| id).collect(),
            Node::Sin(x) | Node::Cos(x) | Node::Sqrt(x) => vec![*x],
        }
    }
}

#[derive(Clone, Debug)]
struct Symbol {
    name: String,
    kind: VarKind,
}

/// The hash-consed store of nodes and symbols.
#[derive(Clone, Debug, Default)]
pub struct Arena {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
    symbols: Vec<Symbol>,
    symbol_index: HashMap<String, Var>,
    diff_memo: HashMap<(Id, Var), Id>,
    opaque: std::collections::HashSet<Id>,
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Arena {
        Arena::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// `true` if there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node behind `id`.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    /// All nodes in topological (creation) order.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = Id(u32::try_from(self.nodes.len()).expect("fewer than 2^32 nodes"));
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    /// Marks a sum or product as opaque: later sums and products keep it as one term or
    /// factor instead of flattening it into themselves. (A shared temporary stays shared.)
    pub fn mark_opaque(&mut self, id: Id) {
        self.opaque.insert(id);
    }

    /// `true` if `id` was marked with [`Arena::mark_opaque`].
    pub fn is_opaque(&self, id: Id) -> bool {
        self.opaque.contains(&id)
    }

    /// Looks a node up without creating it.
    pub fn find(&self, node: &Node) -> Option<Id> {
        self.index.get(node).copied()
    }

    // ---------------------------------------------------------------- symbols

    /// The symbol called `name`, created with `kind` if new.
    pub fn symbol(&mut self, name: &str, kind: VarKind) -> Var {
        if let Some(&v) = self.symbol_index.get(name) {
            return v;
        }
        let v = Var(u32::try_from(self.symbols.len()).expect("fewer than 2^32 symbols"));
        self.symbols.push(Symbol {
            name: name.to_string(),
            kind,
        });
        self.symbol_index.insert(name.to_string(), v);
        v
    }

    /// The node of symbol `v`.
    pub fn var(&mut self, v: Var) -> Id {
        self.intern(Node::Var(v))
    }

    /// A new or existing symbol's node, in one call.
    pub fn named(&mut self, name: &str, kind: VarKind) -> Id {
        let v = self.symbol(name, kind);
        self.var(v)
    }

    /// The name of symbol `v`.
    pub fn symbol_name(&self, v: Var) -> &str {
        &self.symbols[v.index()].name
    }

    /// The kind of symbol `v`.
    pub fn symbol_kind(&self, v: Var) -> VarKind {
        self.symbols[v.index()].kind
    }

    /// The symbol named `name`, if any.
    pub fn lookup_symbol(&self, name: &str) -> Option<Var> {
        self.symbol_index.get(name).copied()
    }

    /// Number of symbols.
    pub fn symbol_count(&self) -> usize {
        self.symbols.len()
    }

    // ---------------------------------------------------------------- constructors

    /// A constant.
    pub fn num(&mut self, n: Number) -> Id {
        self.intern(Node::Num(n))
    }

    /// The integer constant `n`.
    pub fn int(&mut self, n: i128) -> Id {
        self.num(Number::int(n))
    }

    /// The constant value of `id`, if it is one.
    pub fn as_num(&self, id: Id) -> Option<Number> {
        match self.node(id) {
            Node::Num(n) => Some(*n),
            _ => None,
        }
    }

    /// `true` if `id` is the constant zero.
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_num(id).is_some_and(|n| n.is_zero())
    }

    /// `a + b`.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        self.sum(&[a, b])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.sum(&[a, nb])
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        self.scale(a, Number::MINUS_ONE)
    }

    /// `k * a`.
    pub fn scale(&mut self, a: Id, k: Number) -> Id {
        let kid = self.num(k);
        self.product(&[kid, a])
    }

    /// `a * b`.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        self.product(&[a, b])
    }

    /// `a / b`.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let rb = self.pow(b, -1);
        self.product(&[a, rb])
    }

    /// The sum of `terms`, canonicalised.
    pub fn sum(&mut self, terms: &[Id]) -> Id {
        let mut constant = Number::ZERO;
        let mut acc: BTreeMap<Id, Number> = BTreeMap::new();
        for &t in terms {
            self.sum_accumulate(t, Number::ONE, &mut constant, &mut acc);
        }
        self.build_sum(constant, acc)
    }

    /// `sum(coefficient * term)`, canonicalised.
    pub fn linear_combination(&mut self, terms: &[(Id, Number)]) -> Id {
        let mut constant = Number::ZERO;
        let mut acc: BTreeMap<Id, Number> = BTreeMap::new();
        for &(t, k) in terms {
            self.sum_accumulate(t, k, &mut constant, &mut acc);
        }
        self.build_sum(constant, acc)
    }

    fn sum_accumulate(
        &mut self,
        t: Id,
        k: Number,
        constant: &mut Number,
        acc: &mut BTreeMap<Id, Number>,
    ) {
        if k.is_zero() {
            return;
        }
        if self.opaque.contains(&t) {
            let e = acc.entry(t).or_insert(Number::ZERO);
            *e = e.add(k);
            return;
        }
        match self.node(t).clone() {
            Node::Num(n) => *constant = constant.add(n.mul(k)),
            Node::Sum(c, ts) => {
                *constant = constant.add(c.mul(k));
                for &(id, kk) in ts.iter() {
                    let e = acc.entry(id).or_insert(Number::ZERO);
                    *e = e.add(kk.mul(k));
                }
            }
            Node::Product(c, fs) if !c.is_one() => {
                let base = self.intern_product(Number::ONE, fs.to_vec());
                let e = acc.entry(base).or_insert(Number::ZERO);
                *e = e.add(c.mul(k));
            }
            _ => {
                let e = acc.entry(t).or_insert(Number::ZERO);
                *e = e.add(k);
            }
        }
    }

    fn build_sum(&mut self, constant: Number, acc: BTreeMap<Id, Number>) -> Id {
        let terms: Vec<(Id, Number)> = acc.into_iter().filter(|(_, k)| !k.is_zero()).collect();
        match terms.len() {
            0 => self.num(constant),
            1 if constant.is_zero() => {
                let (t, k) = terms[0];
                if k.is_one() {
                    t
                } else {
                    self.scale(t, k)
                }
            }
            _ => self.intern(Node::Sum(constant, terms.into_boxed_slice())),
        }
    }

    /// The product of `factors`, canonicalised.
    pub fn product(&mut self, factors: &[Id]) -> Id {
        let mut coeff = Number::ONE;
        let mut acc: BTreeMap<Id, i32> = BTreeMap::new();
        for &f in factors {
            self.product_accumulate(f, 1, &mut coeff, &mut acc);
        }
        self.build_product(coeff, acc)
    }

    fn product_accumulate(
        &mut self,
        f: Id,
        exp: i32,
        coeff: &mut Number,
        acc: &mut BTreeMap<Id, i32>,
    ) {
        if self.opaque.contains(&f) {
            *acc.entry(f).or_insert(0) += exp;
            return;
        }
        match self.node(f).clone() {
            Node::Num(n) => {
                // 0^-k never arises from the derivation; treat it as 0 to stay total.
                *coeff = coeff.mul(n.powi(exp).unwrap_or(Number::ZERO));
            }
            Node::Product(c, fs) => {
                *coeff = coeff.mul(c.powi(exp).unwrap_or(Number::ZERO));
                for &(b, e) in fs.iter() {
                    *acc.entry(b).or_insert(0) += e * exp;
                }
            }
            _ => *acc.entry(f).or_insert(0) += exp,
        }
    }

    fn build_product(&mut self, coeff: Number, acc: BTreeMap<Id, i32>) -> Id {
        if coeff.is_zero() {
            return self.num(Number::ZERO);
        }
        let factors: Vec<(Id, i32)> = acc.into_iter().filter(|&(_, e)| e != 0).collect();
        if factors.is_empty() {
            return self.num(coeff);
        }
        if factors.len() == 1 && factors[0].1 == 1 && coeff.is_one() {
            return factors[0].0;
        }
        self.intern_product(coeff, factors)
    }

    fn intern_product(&mut self, coeff: Number, factors: Vec<(Id, i32)>) -> Id {
        if factors.len() == 1 && factors[0].1 == 1 && coeff.is_one() {
            return factors[0].0;
        }
        self.intern(Node::Product(coeff, factors.into_boxed_slice()))
    }

    /// `a ^ exp` for an integer exponent.
    pub fn pow(&mut self, a: Id, exp: i32) -> Id {
        let mut coeff = Number::ONE;
        let mut acc = BTreeMap::new();
        self.product_accumulate(a, exp, &mut coeff, &mut acc);
        self.build_product(coeff, acc)
    }

    /// `sin(a)`; folds constants.
    pub fn sin(&mut self, a: Id) -> Id {
        if let Some(n) = self.as_num(a) {
            return if n.is_zero() {
                self.num(Number::ZERO)
            } else {
                self.num(Number::float(n.to_f64().sin()).unwrap_or(Number::ZERO))
            };
        }
        self.intern(Node::Sin(a))
    }

    /// `cos(a)`; folds constants.
    pub fn cos(&mut self, a: Id) -> Id {
        if let Some(n) = self.as_num(a) {
            return if n.is_zero() {
                self.num(Number::ONE)
            } else {
                self.num(Number::float(n.to_f64().cos()).unwrap_or(Number::ZERO))
            };
        }
        self.intern(Node::Cos(a))
    }

    /// `sqrt(a)`; folds constants (exactly for squares of rationals).
    pub fn sqrt(&mut self, a: Id) -> Id {
        if let Some(n) = self.as_num(a) {
            if let Some(r) = n.as_rational().and_then(exact_sqrt) {
                return self.num(Number::Rational(r));
            }
            let v = n.to_f64();
            if v >= 0.0 {
                return self.num(Number::float(v.sqrt()).unwrap_or(Number::ZERO));
            }
        }
        self.intern(Node::Sqrt(a))
    }

    // ---------------------------------------------------------------- analysis

    /// `true` if `id` depends on symbol `v`.
    pub fn depends_on(&self, id: Id, v: Var) -> bool {
        let mut seen = vec![false; id.index() + 1];
        let mut stack = vec![id];
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x.index()], true) {
                continue;
            }
            match self.node(x) {
                Node::Var(w) if *w == v => return true,
                n => stack.extend(n.children()),
            }
        }
        false
    }

    /// The symbols `id` depends on, sorted.
    pub fn free_symbols(&self, id: Id) -> Vec<Var> {
        let mut seen = vec![false; id.index() + 1];
        let mut stack = vec![id];
        let mut out = Vec::new();
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x.index()], true) {
                continue;
            }
            match self.node(x) {
                Node::Var(w) => out.push(*w),
                n => stack.extend(n.children()),
            }
        }
        out.sort();
        out
    }

    /// Number of distinct nodes reachable from `roots` (the DAG size).
    pub fn dag_size(&self, roots: &[Id]) -> usize {
        let max = roots.iter().map(|r| r.index() + 1).max().unwrap_or(0);
        let mut seen = vec![false; max];
        let mut stack: Vec<Id> = roots.to_vec();
        let mut count = 0;
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x.index()], true) {
                continue;
            }
            count += 1;
            stack.extend(self.node(x).children());
        }
        count
    }

    // ---------------------------------------------------------------- calculus

    /// `d id / d v`, memoised across calls.
    pub fn diff(&mut self, id: Id, v: Var) -> Id {
        let mut memo = std::mem::take(&mut self.diff_memo);
        let d = self.diff_with(id, v, &mut memo, &mut |_, _, d| d);
        self.diff_memo = memo;
        d
    }

    /// [`Arena::diff`] with the caller's memo, and `finish(arena, node, d)` applied to the
    /// derivative `d` of every node before it is memoised and used by the nodes above (to
    /// make the derivative of a temporary a temporary of its own, say).
    pub fn diff_with(
        &mut self,
        id: Id,
        v: Var,
        memo: &mut HashMap<(Id, Var), Id>,
        finish: &mut dyn FnMut(&mut Arena, Id, Id) -> Id,
    ) -> Id {
        if let Some(&d) = memo.get(&(id, v)) {
            return d;
        }
        let d = match self.node(id).clone() {
            Node::Num(_) => self.int(0),
            Node::Var(w) => self.int(if w == v { 1 } else { 0 }),
            Node::Sum(_, terms) => {
                let mut parts = Vec::with_capacity(terms.len());
                for &(t, k) in terms.iter() {
                    let dt = self.diff_with(t, v, memo, finish);
                    parts.push((dt, k));
                }
                self.linear_combination(&parts)
            }
            Node::Product(k, factors) => {
                let mut parts = Vec::new();
                for i in 0..factors.len() {
                    let (b, e) = factors[i];
                    let db = self.diff_with(b, v, memo, finish);
                    if self.is_zero(db) {
                        continue;
                    }
                    let mut fs: Vec<Id> = Vec::with_capacity(factors.len() + 1);
                    for (j, &(bj, ej)) in factors.iter().enumerate() {
                        if j == i {
                            let p = self.pow(bj, e - 1);
                            fs.push(p);
                        } else {
                            let p = self.pow(bj, ej);
                            fs.push(p);
                        }
                    }
                    fs.push(db);
                    let term = self.product(&fs);
                    parts.push((term, k.mul(Number::int(e as i128))));
                }
                self.linear_combination(&parts)
            }
            Node::Sin(x) => {
                let dx = self.diff_with(x, v, memo, finish);
                let c = self.cos(x);
                self.mul(c, dx)
            }
            Node::Cos(x) => {
                let dx = self.diff_with(x, v, memo, finish);
                let s = self.sin(x);
                let p = self.mul(s, dx);
                self.neg(p)
            }
            Node::Sqrt(x) => {
                let dx = self.diff_with(x, v, memo, finish);
                let r = self.sqrt(x);
                let inv = self.pow(r, -1);
                let p = self.mul(dx, inv);
                self.scale(p, Number::ratio(1, 2))
            }
        };
        let d = finish(self, id, d);
        memo.insert((id, v), d);
        d
    }

    /// Replaces symbols by expressions everywhere in `id`.
    pub fn substitute(&mut self, id: Id, map: &HashMap<Var, Id>) -> Id {
        let mut memo: HashMap<Id, Id> = HashMap::new();
        self.substitute_memo(id, map, &mut memo, None)
    }

    /// [`Arena::substitute`] in each of `roots`, sharing one memo, where every opaque node
    /// (a temporary, [`Arena::mark_opaque`]) that the substitution rebuilds as a new sum or
    /// product is opaque too: the result has the temporaries of the original, so sums that
    /// used a temporary as one term keep it as one term instead of taking its terms in.
    /// Nodes that existed before the call are never marked. For expressions to be
    /// generated, not simplified further (the simplifier does not know the new temporaries).
    pub fn substitute_keeping_temporaries(
        &mut self,
        roots: &[Id],
        map: &HashMap<Var, Id>,
    ) -> Vec<Id> {
        let mut memo: HashMap<Id, Id> = HashMap::new();
        let keep = Some(self.len());
        roots
            .iter()
            .map(|&id| self.substitute_memo(id, map, &mut memo, keep))
            .collect()
    }

    /// `keep`: the first node made by [`Arena::substitute_keeping_temporaries`], or `None`.
    fn substitute_memo(
        &mut self,
        id: Id,
        map: &HashMap<Var, Id>,
        memo: &mut HashMap<Id, Id>,
        keep: Option<usize>,
    ) -> Id {
        if let Some(&r) = memo.get(&id) {
            return r;
        }
        let r = match self.node(id).clone() {
            Node::Num(_) => id,
            Node::Var(v) => map.get(&v).copied().unwrap_or(id),
            Node::Sum(c, terms) => {
                let mut parts = Vec::with_capacity(terms.len() + 1);
                let cid = self.num(c);
                parts.push((cid, Number::ONE));
                for &(t, k) in terms.iter() {
                    let s = self.substitute_memo(t, map, memo, keep);
                    parts.push((s, k));
                }
                self.linear_combination(&parts)
            }
            Node::Product(k, factors) => {
                let mut fs = Vec::with_capacity(factors.len() + 1);
                fs.push(self.num(k));
                for &(b, e) in factors.iter() {
                    let s = self.substitute_memo(b, map, memo, keep);
                    let p = self.pow(s, e);
                    fs.push(p);
                }
                self.product(&fs)
            }
            Node::Sin(x) => {
                let s = self.substitute_memo(x, map, memo, keep);
                self.sin(s)
            }
            Node::Cos(x) => {
                let s = self.substitute_memo(x, map, memo, keep);
                self.cos(s)
            }
            Node::Sqrt(x) => {
                let s = self.substitute_memo(x, map, memo, keep);
                self.sqrt(s)
            }
        };
        let rebuilt = keep.is_some_and(|first| r.index() >= first);
        if rebuilt
            && self.opaque.contains(&id)
            && matches!(self.node(r), Node::Sum(..) | Node::Product(..))
        {
            self.opaque.insert(r);
        }
        memo.insert(id, r);
        r
    }

    /// Evaluates `roots` numerically, with `value(v)` giving each symbol's value.
    pub fn eval(&self, roots: &[Id], value: &dyn Fn(Var) -> f64) -> Vec<f64> {
        // Mark what is needed, then evaluate in arena (topological) order.
        let needed = self.needed(roots, &|_| true);
        let max = needed.len();
        let mut vals = vec![0.0f64; max];
        for i in 0..max {
            if !needed[i] {
                continue;
            }
            vals[i] = match &self.nodes[i] {
                Node::Num(n) => n.to_f64(),
                Node::Var(v) => value(*v),
                Node::Sum(c, terms) => terms.iter().fold(c.to_f64(), |acc, &(t, k)| {
                    acc + k.to_f64() * vals[t.index()]
                }),
                Node::Product(k, factors) => factors
                    .iter()
                    .fold(k.to_f64(), |acc, &(b, e)| acc * vals[b.index()].powi(e)),
                Node::Sin(x) => vals[x.index()].sin(),
                Node::Cos(x) => vals[x.index()].cos(),
                Node::Sqrt(x) => vals[x.index()].sqrt(),
            };
        }
        roots.iter().map(|r| vals[r.index()]).collect()
    }

    /// Which nodes up to the largest of `roots` the roots depend on, by index; the children
    /// of a node are followed where `descend(node)` holds.
    pub fn needed(&self, roots: &[Id], descend: &dyn Fn(&Node) -> bool) -> Vec<bool> {
        let max = roots.iter().map(|r| r.index() + 1).max().unwrap_or(0);
        let mut needed = vec![false; max];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut needed[x.index()], true) {
                continue;
            }
            let node = self.node(x);
            if descend(node) {
                stack.extend(node.children());
            }
        }
        needed
    }

    /// A displayable view of `id`.
    pub fn display(&self, id: Id) -> Display<'_> {
        Display {
            arena: self,
            id,
            short_trig: false,
        }
    }

    /// Like [`Arena::display`], with `sin(qK)` and `cos(qK)` written `sK` and `cK`.
    pub fn display_short(&self, id: Id) -> Display<'_> {
        Display {
            arena: self,
            id,
            short_trig: true,
        }
    }
}

fn exact_sqrt(r: Rational) -> Option<Rational> {
    fn isqrt(n: i128) -> Option<i128> {
        if n < 0 {
            return None;
        }
        let mut x = (n as f64).sqrt() as i128;
        while x > 0 && x.checked_mul(x)? > n {
            x -= 1;
        }
        while (x + 1).checked_mul(x + 1)? <= n {
            x += 1;
        }
        (x.checked_mul(x)? == n).then_some(x)
    }
    Rational::new(isqrt(r.numer())?, isqrt(r.denom())?)
}

/// Displays an expression in infix notation (`2*x^2 + sin(q1)`).
pub struct Display<'a> {
    arena: &'a Arena,
    id: Id,
    short_trig: bool,
}

impl Display<'_> {
    /// `K` for the symbol `qK`.
    fn joint_suffix(&self, x: Id) -> Option<&str> {
        match self.arena.node(x) {
            Node::Var(v) => self.arena.symbol_name(*v).strip_prefix('q'),
            _ => None,
        }
    }

    fn write(&self, f: &mut fmt::Formatter<'_>, id: Id, parent_prec: u8) -> fmt::Result {
        let a = self.arena;
        match a.node(id) {
            Node::Num(n) => {
                if n.is_negative() && parent_prec > 0 {
                    write!(f, "({n})")
                } else {
                    write!(f, "{n}")
                }
            }
            Node::Var(v) => write!(f, "{}", a.symbol_name(*v)),
            Node::Sin(x) | Node::Cos(x) if self.short_trig && self.joint_suffix(*x).is_some() => {
                let letter = if matches!(a.node(id), Node::Sin(_)) {
                    's'
                } else {
                    'c'
                };
                write!(f, "{letter}{}", self.joint_suffix(*x).unwrap_or_default())
            }
            Node::Sin(x) => {
                write!(f, "sin(")?;
                self.write(f, *x, 0)?;
                write!(f, ")")
            }
            Node::Cos(x) => {
                write!(f, "cos(")?;
                self.write(f, *x, 0)?;
                write!(f, ")")
            }
            Node::Sqrt(x) => {
                write!(f, "sqrt(")?;
                self.write(f, *x, 0)?;
                write!(f, ")")
            }
            Node::Sum(c, terms) => {
                if parent_prec > 0 {
                    write!(f, "(")?;
                }
                let mut first = true;
                for &(t, k) in terms.iter() {
                    let neg = k.is_negative();
                    let mag = k.abs();
                    if first {
                        if neg {
                            write!(f, "-")?;
                        }
                    } else {
                        write!(f, "{}", if neg { " - " } else { " + " })?;
                    }
                    if !mag.is_one() {
                        write!(f, "{mag}*")?;
                    }
                    self.write(f, t, 1)?;
                    first = false;
                }
                if !c.is_zero() {
                    let neg = c.is_negative();
                    write!(f, "{}{}", if neg { " - " } else { " + " }, c.abs())?;
                }
                if parent_prec > 0 {
                    write!(f, ")")?;
                }
                Ok(())
            }
            Node::Product(k, factors) => {
                let paren = parent_prec > 1 || (k.is_negative() && parent_prec > 0);
                if paren {
                    write!(f, "(")?;
                }
                if k.is_minus_one() {
                    write!(f, "-")?;
                } else if !k.is_one() {
                    write!(f, "{k}*")?;
                }
                for (i, &(b, e)) in factors.iter().enumerate() {
                    if i > 0 {
                        write!(f, "*")?;
                    }
                    self.write(f, b, 2)?;
                    if e != 1 {
                        write!(f, "^{e}")?;
                    }
                }
                if paren {
                    write!(f, ")")?;
                }
                Ok(())
            }
        }
    }
}

impl fmt::Display for Display<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write(f, self.id, 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_and_canonical_sums() {
        let mut a = Arena::new();
        let x = a.named("x", VarKind::Position);
        let y = a.named("y", VarKind::Position);
        let s1 = a.add(x, y);
        let s2 = a.add(y, x);
        assert_eq!(s1, s2);
        let xx = a.add(x, x);
        let two = a.int(2);
        let tx = a.mul(two, x);
        assert_eq!(xx, tx);
        let z = a.sub(x, x);
        assert!(a.is_zero(z));
        let zero = a.int(0);
        assert_eq!(a.add(x, zero), x);
        let one = a.int(1);
        assert_eq!(a.mul(x, one), x);
        let xz = a.mul(x, zero);
        assert!(a.is_zero(xz));
        assert_eq!(a.pow(x, 1), x);
        assert_eq!(a.pow(x, 0), one);
        let x2 = a.mul(x, x);
        assert_eq!(x2, a.pow(x, 2));
        let xy = a.mul(x, y);
        let yx2 = a.mul(y, x);
        assert_eq!(xy, yx2);
    }

    #[test]
    fn float_constants_that_cancel_give_the_exact_zero() {
        // proptest found (x - cos 3) + (cos 3 - y) + x and its re-association as two nodes:
        // the constants cancelled to a float 0.0 on one side and an exact 0 on the other
        let mut a = Arena::new();
        let x = a.named("x", VarKind::Position);
        let y = a.named("y", VarKind::Position);
        let three = a.int(3);
        let c = a.cos(three);
        let e1 = a.sub(x, c);
        let f = a.sub(c, y);
        let left = {
            let ef = a.add(e1, f);
            a.add(ef, x)
        };
        let right = {
            let fx = a.add(f, x);
            a.add(e1, fx)
        };
        assert_eq!(left, right);
        assert_eq!(Number::float(2.0), Some(Number::int(2)));
    }

    #[test]
    fn exact_constant_folding() {
        let mut a = Arena::new();
        let t = a.num(Number::ratio(1, 10));
        let u = a.num(Number::ratio(2, 10));
        let s = a.add(t, u);
        assert_eq!(a.as_num(s), Some(Number::ratio(3, 10)));
        let n = a.num(Number::ratio(9, 4));
        let r = a.sqrt(n);
        assert_eq!(a.as_num(r), Some(Number::ratio(3, 2)));
    }

    #[test]
    fn derivatives() {
        let mut a = Arena::new();
        let xv = a.symbol("x", VarKind::Position);
        let x = a.var(xv);
        let s = a.sin(x);
        let c = a.cos(x);
        let p = a.mul(s, c);
        let d = a.diff(p, xv);
        let val = a.eval(&[d], &|_| 0.3)[0];
        assert!((val - (0.3f64.cos().powi(2) - 0.3f64.sin().powi(2))).abs() < 1e-15);
        let r = a.sqrt(p);
        let dr = a.diff(r, xv);
        let v = a.eval(&[dr], &|_| 0.3)[0];
        let f = |x: f64| (x.sin() * x.cos()).sqrt();
        let fd = (f(0.3 + 1e-6) - f(0.3 - 1e-6)) / 2e-6;
        assert!((v - fd).abs() < 1e-8);
    }

    #[test]
    fn substitution() {
        let mut a = Arena::new();
        let xv = a.symbol("x", VarKind::Position);
        let x = a.var(xv);
        let y = a.named("y", VarKind::Position);
        let e = a.mul(x, x);
        let two = a.int(2);
        let map = HashMap::from([(xv, two)]);
        let r = a.substitute(e, &map);
        assert_eq!(a.as_num(r), Some(Number::int(4)));
        let map = HashMap::from([(xv, y)]);
        let r = a.substitute(e, &map);
        let y2 = a.pow(y, 2);
        assert_eq!(r, y2);
    }

    #[test]
    fn substitution_keeping_temporaries() {
        // a temporary t = x + y, one term of e = t + z; x is replaced by w
        let setup = || {
            let mut a = Arena::new();
            let xv = a.symbol("x", VarKind::Position);
            let x = a.var(xv);
            let [y, z, w] = ["y", "z", "w"].map(|n| a.named(n, VarKind::Position));
            let t = a.add(x, y);
            a.mark_opaque(t);
            let e = a.add(t, z);
            (a, HashMap::from([(xv, w)]), e, [y, z, w])
        };
        // plainly, the rebuilt t is no temporary and the result takes its terms in
        let (mut a, map, e, [y, z, w]) = setup();
        let r = a.substitute(e, &map);
        assert_eq!(r, a.sum(&[w, y, z]));
        // kept: the rebuilt t is a temporary, one term of the result, of the same value
        let (mut a, map, e, [y, z, w]) = setup();
        let r = a.substitute_keeping_temporaries(&[e], &map)[0];
        let Node::Sum(_, terms) = a.node(r).clone() else {
            panic!("a sum");
        };
        let t2 = terms.iter().map(|&(id, _)| id).find(|&id| id != z).unwrap();
        assert_eq!(terms.len(), 2);
        assert!(a.is_opaque(t2));
        assert_eq!(t2, a.add(w, y));
        let value = |v: Var| match a.symbol_name(v) {
            "w" => 2.0,
            "y" => 3.0,
            _ => 5.0,
        };
        assert_eq!(a.eval(&[r], &value)[0], 10.0);
        // an untouched temporary is the same node
        let uv = a.symbol("u", VarKind::Position);
        let map = HashMap::from([(uv, w)]);
        assert_eq!(a.substitute_keeping_temporaries(&[e], &map), vec![e]);
        // a node that existed before the call is not made a temporary
        let (mut a, map, e, [y, _, w]) = setup();
        let wy = a.add(w, y);
        let r = a.substitute_keeping_temporaries(&[e], &map)[0];
        assert!(!a.is_opaque(wy));
        assert!(matches!(a.node(r), Node::Sum(_, terms) if terms.len() == 3));
    }
}
