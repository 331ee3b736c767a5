//! Lowering: expression DAG -> a hash-consed program of binary operations.
//!
//! Hash-consing the operations is common-subexpression elimination over all outputs of a
//! function jointly. n-ary products are split into binary ones so that factor pairs shared
//! by several products are computed once (`s2 * h` in `-qd2 s2 h`, `qd1 s2 h`): the pair
//! occurring in most products is extracted first, repeatedly.

use std::collections::{BTreeMap, HashMap};

use fcm_symbolic::{Arena, Id, Node, Number, Var};

/// A value of a [`Program`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Value(u32);

impl Value {
    /// Index in the program's list of operations.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One operation.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    /// A constant.
    Const(Number),
    /// An input symbol.
    Input(Var),
    /// `a + b`.
    Add(Value, Value),
    /// `a - b`.
    Sub(Value, Value),
    /// `a * b`.
    Mul(Value, Value),
    /// `a / b`.
    Div(Value, Value),
    /// `-a`.
    Neg(Value),
    /// `sin(a)`.
    Sin(Value),
    /// `cos(a)`.
    Cos(Value),
    /// `sqrt(a)`.
    Sqrt(Value),
    /// An n-ary product awaiting pair extraction (never left in a finished program).
    Product(Vec<Value>),
}

impl Op {
    /// The operands.
    pub fn operands(&self) -> Vec<Value> {
        match self {
            Op::Const(_) | Op::Input(_) => Vec::new(),
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => vec![*a, *b],
            Op::Neg(a) | Op::Sin(a) | Op::Cos(a) | Op::Sqrt(a) => vec![*a],
            Op::Product(v) => v.clone(),
        }
    }
}

/// A straight-line program computing a list of outputs.
#[derive(Clone, Debug, Default)]
pub struct Program {
    ops: Vec<Op>,
    index: HashMap<Op, Value>,
    /// The outputs, in order.
    pub outputs: Vec<Value>,
}

impl Program {
    /// The operation defining `v`.
    pub fn op(&self, v: Value) -> &Op {
        &self.ops[v.index()]
    }

    fn intern(&mut self, op: Op) -> Value {
        if let Some(&v) = self.index.get(&op) {
            return v;
        }
        let v = Value(u32::try_from(self.ops.len()).expect("fewer than 2^32 operations"));
        self.ops.push(op.clone());
        self.index.insert(op, v);
        v
    }

    fn constant(&mut self, n: Number) -> Value {
        self.intern(Op::Const(n))
    }

    fn mul(&mut self, a: Value, b: Value) -> Value {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Op::Mul(a, b))
    }

    fn add(&mut self, a: Value, b: Value) -> Value {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Op::Add(a, b))
    }

    /// Values reachable from the outputs, operands before users (depth-first, in output
    /// order): the order statements are emitted in.
    pub fn schedule(&self) -> Vec<Value> {
        let mut seen = vec![false; self.ops.len()];
        let mut order = Vec::new();
        for &out in &self.outputs {
            // iterative post-order
            let mut stack: Vec<(Value, usize)> = vec![(out, 0)];
            while let Some((v, child)) = stack.pop() {
                if seen[v.index()] {
                    continue;
                }
                let operands = self.op(v).operands();
                if child < operands.len() {
                    stack.push((v, child + 1));
                    let c = operands[child];
                    if !seen[c.index()] {
                        stack.push((c, 0));
                    }
                } else {
                    seen[v.index()] = true;
                    order.push(v);
                }
            }
        }
        order
    }

    /// How many times each value is used as an operand by scheduled ops, plus once per
    /// output occurrence.
    pub fn use_counts(&self, schedule: &[Value]) -> Vec<u32> {
        let mut uses = vec![0u32; self.ops.len()];
        for &v in schedule {
            for o in self.op(v).operands() {
                uses[o.index()] += 1;
            }
        }
        for &o in &self.outputs {
            uses[o.index()] += 1;
        }
        uses
    }
}

/// Lowers DAG nodes of one arena into a program.
pub struct Lowering<'a> {
    arena: &'a Arena,
    program: Program,
    memo: HashMap<Id, Value>,
}

impl<'a> Lowering<'a> {
    /// Starts an empty program over `arena`.
    pub fn new(arena: &'a Arena) -> Lowering<'a> {
        Lowering {
            arena,
            program: Program::default(),
            memo: HashMap::new(),
        }
    }

    /// Adds an output.
    pub fn output(&mut self, id: Id) {
        let v = self.lower(id);
        self.program.outputs.push(v);
    }

    /// Finishes: splits products into shared binary multiplications.
    pub fn finish(mut self) -> Program {
        extract_product_pairs(&mut self.program);
        self.program
    }

    fn lower(&mut self, id: Id) -> Value {
        if let Some(&v) = self.memo.get(&id) {
            return v;
        }
        let v = match self.arena.node(id).clone() {
            Node::Num(n) => self.program.constant(n),
            Node::Var(x) => self.program.intern(Op::Input(x)),
            Node::Sin(x) => {
                let a = self.lower(x);
                self.program.intern(Op::Sin(a))
            }
            Node::Cos(x) => {
                let a = self.lower(x);
                self.program.intern(Op::Cos(a))
            }
            Node::Sqrt(x) => {
                let a = self.lower(x);
                self.program.intern(Op::Sqrt(a))
            }
            Node::Sum(c, terms) => self.lower_sum(c, &terms),
            Node::Product(k, factors) => self.lower_product(k, &factors),
        };
        self.memo.insert(id, v);
        v
    }

    /// `|k| * x` for a term `k * x`, and whether `k` is negative.
    fn term(&mut self, x: Id, k: Number) -> (Value, bool) {
        let xv = self.lower(x);
        let mag = k.abs();
        if mag.is_one() {
            (xv, k.is_negative())
        } else {
            let kv = self.program.constant(mag);
            (self.program.mul(kv, xv), k.is_negative())
        }
    }

    fn lower_sum(&mut self, c: Number, terms: &[(Id, Number)]) -> Value {
        let mut parts: Vec<(Value, bool)> = terms.iter().map(|&(x, k)| self.term(x, k)).collect();
        if !c.is_zero() {
            let cv = self.program.constant(c.abs());
            parts.push((cv, c.is_negative()));
        }
        // Start from a positive term so that no negation is needed when there is one.
        let start = parts.iter().position(|&(_, neg)| !neg).unwrap_or(0);
        let (first, first_neg) = parts.remove(start);
        let mut acc = if first_neg {
            self.program.intern(Op::Neg(first))
        } else {
            first
        };
        for (v, neg) in parts {
            acc = if neg {
                self.program.intern(Op::Sub(acc, v))
            } else {
                self.program.add(acc, v)
            };
        }
        acc
    }

    fn lower_product(&mut self, k: Number, factors: &[(Id, i32)]) -> Value {
        let mut num: Vec<Value> = Vec::new();
        let mut den: Vec<Value> = Vec::new();
        for &(b, e) in factors {
            let bv = self.lower(b);
            let list = if e > 0 { &mut num } else { &mut den };
            match e.unsigned_abs() {
                // squares and cubes as repeated factors, so that pair extraction can share
                // one of them with another product (`qd1 s2` of `qd1 qd2 s2 h` and `qd1² s2 k`)
                e @ 2..=3 => list.extend(std::iter::repeat_n(bv, e as usize)),
                e => {
                    let p = self.power(bv, e);
                    list.push(p);
                }
            }
        }
        let numerator = self.nary(num);
        let denominator = self.nary(den);
        let value = match denominator {
            None => numerator,
            Some(d) => {
                let n = match numerator {
                    Some(n) => n,
                    None => self.program.constant(Number::ONE),
                };
                Some(self.program.intern(Op::Div(n, d)))
            }
        };
        let Some(value) = value else {
            return self.program.constant(k);
        };
        if k.is_one() {
            value
        } else if k.is_minus_one() {
            self.program.intern(Op::Neg(value))
        } else {
            let kv = self.program.constant(k);
            self.program.mul(kv, value)
        }
    }

    /// `x^e` by repeated squaring; each power is its own shared value.
    fn power(&mut self, x: Value, e: u32) -> Value {
        match e {
            0 => self.program.constant(Number::ONE),
            1 => x,
            _ => {
                let half = self.power(x, e / 2);
                let sq = self.program.mul(half, half);
                if e % 2 == 1 {
                    self.program.mul(sq, x)
                } else {
                    sq
                }
            }
        }
    }

    fn nary(&mut self, mut vs: Vec<Value>) -> Option<Value> {
        vs.sort();
        match vs.len() {
            0 => None,
            1 => Some(vs[0]),
            2 => Some(self.program.mul(vs[0], vs[1])),
            _ => Some(self.program.intern(Op::Product(vs))),
        }
    }
}

/// Replaces every [`Op::Product`] by binary multiplications, extracting the factor pairs
/// shared by most products first.
fn extract_product_pairs(p: &mut Program) {
    let products: Vec<Value> = (0..p.ops.len())
        .map(|i| Value(i as u32))
        .filter(|&v| matches!(p.op(v), Op::Product(_)))
        .collect();
    let mut lists: Vec<Vec<Value>> = products
        .iter()
        .map(|&v| match p.op(v) {
            Op::Product(l) => l.clone(),
            _ => Vec::new(),
        })
        .collect();
    // Binary products already in the program count as occurrences of their pair.
    loop {
        let mut counts: BTreeMap<(Value, Value), usize> = BTreeMap::new();
        for l in &lists {
            let mut seen: Vec<(Value, Value)> = Vec::new();
            for i in 0..l.len() {
                for j in i + 1..l.len() {
                    let pair = (l[i], l[j]);
                    if !seen.contains(&pair) {
                        seen.push(pair);
                        *counts.entry(pair).or_insert(0) += 1;
                    }
                }
            }
        }
        for (&(a, b), n) in counts.iter_mut() {
            if p.index.contains_key(&Op::Mul(a, b)) {
                *n += 1;
            }
        }
        let best = counts
            .iter()
            .filter(|(_, &n)| n >= 2)
            .max_by(|x, y| x.1.cmp(y.1).then_with(|| y.0.cmp(x.0)))
            .map(|(&pair, _)| pair);
        let Some((a, b)) = best else { break };
        let m = p.mul(a, b);
        for l in lists.iter_mut() {
            if let (Some(i), Some(j)) = (
                l.iter().position(|&x| x == a),
                l.iter().rposition(|&x| x == b),
            ) {
                if i != j {
                    let (hi, lo) = if i > j { (i, j) } else { (j, i) };
                    l.remove(hi);
                    l.remove(lo);
                    l.push(m);
                    l.sort();
                }
            }
        }
    }
    for (idx, &v) in products.iter().enumerate() {
        let l = &lists[idx];
        if l.len() == 1 {
            forward_alias(p, v, l[0]);
            continue;
        }
        let mut acc = l[0];
        for &x in &l[1..l.len() - 1] {
            acc = p.mul(acc, x);
        }
        let last = l[l.len() - 1];
        let (a, b) = if acc <= last {
            (acc, last)
        } else {
            (last, acc)
        };
        let op = Op::Mul(a, b);
        match p.index.get(&op) {
            // The same product exists already: point the users there.
            Some(&existing) => forward_alias(p, v, existing),
            // Otherwise the product's value keeps its index and becomes the last
            // multiplication, so that its users need not change.
            None => {
                p.ops[v.index()] = op.clone();
                p.index.insert(op, v);
            }
        }
    }
}

/// Rewrites every use of `from` to `to`.
fn forward_alias(p: &mut Program, from: Value, to: Value) {
    let fix = |x: &mut Value| {
        if *x == from {
            *x = to;
        }
    };
    for op in p.ops.iter_mut() {
        match op {
            Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) => {
                fix(a);
                fix(b);
            }
            Op::Neg(a) | Op::Sin(a) | Op::Cos(a) | Op::Sqrt(a) => fix(a),
            Op::Product(v) => v.iter_mut().for_each(fix),
            Op::Const(_) | Op::Input(_) => {}
        }
    }
    for o in p.outputs.iter_mut() {
        fix(o);
    }
}
