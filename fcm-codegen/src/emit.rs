//! Emission: programs -> straight-line Rust, generic over a `Real` trait.
//!
//! The emitted functions take fixed-size arrays, destructure them (no indexing), bind each
//! shared value once with `let`, evaluate `sin` and `cos` of an angle with one `sin_cos`
//! call, and return arrays. There are no loops, no allocation and no panicking operation.
//! Temporaries are named `t0, t1, ...` in the order they are first needed, so names are
//! canonical: they do not depend on how the DAG was built.

use std::collections::HashMap;
use std::fmt;

use fcm_symbolic::{Arena, Id, Number, Var};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::lower::{Lowering, Op, Program, Value};

/// Operation counts of one emitted function.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Multiplications.
    pub mul: usize,
    /// Additions and subtractions.
    pub add: usize,
    /// Negations.
    pub neg: usize,
    /// Divisions.
    pub div: usize,
    /// Sines (a `sin_cos` counts one sine and one cosine).
    pub sin: usize,
    /// Cosines.
    pub cos: usize,
    /// Square roots.
    pub sqrt: usize,
}

impl fmt::Display for OpCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} mul, {} add, {} neg, {} div, {} sin, {} cos, {} sqrt",
            self.mul, self.add, self.neg, self.div, self.sin, self.cos, self.sqrt
        )
    }
}

/// The shape of a function's result.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Shape {
    /// `[R; n]`.
    Vector(usize),
    /// `[[R; cols]; rows]`, row-major.
    Matrix(usize, usize),
    /// A tuple of shapes.
    Tuple(Vec<Shape>),
}

impl Shape {
    /// Number of scalars.
    pub fn len(&self) -> usize {
        match self {
            Shape::Vector(n) => *n,
            Shape::Matrix(r, c) => r * c,
            Shape::Tuple(s) => s.iter().map(Shape::len).sum(),
        }
    }

    /// `true` if there are no scalars.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn type_tokens(&self) -> TokenStream {
        match self {
            Shape::Vector(n) => {
                let n = Literal::usize_unsuffixed(*n);
                quote!([R; #n])
            }
            Shape::Matrix(r, c) => {
                let (r, c) = (Literal::usize_unsuffixed(*r), Literal::usize_unsuffixed(*c));
                quote!([[R; #c]; #r])
            }
            Shape::Tuple(s) => {
                let parts = s.iter().map(Shape::type_tokens);
                quote!((#(#parts),*))
            }
        }
    }

    fn value_tokens(&self, scalars: &mut impl Iterator<Item = TokenStream>) -> TokenStream {
        match self {
            Shape::Vector(n) => {
                let items: Vec<TokenStream> = scalars.take(*n).collect();
                quote!([#(#items),*])
            }
            Shape::Matrix(r, c) => {
                let rows: Vec<TokenStream> = (0..*r)
                    .map(|_| {
                        let items: Vec<TokenStream> = scalars.take(*c).collect();
                        quote!([#(#items),*])
                    })
                    .collect();
                quote!([#(#rows),*])
            }
            Shape::Tuple(s) => {
                let parts: Vec<TokenStream> = s.iter().map(|x| x.value_tokens(scalars)).collect();
                quote!((#(#parts),*))
            }
        }
    }
}

/// An argument: an array of symbols.
#[derive(Clone, Debug)]
pub struct Arg {
    /// The parameter name (`q`).
    pub name: String,
    /// Its elements, in order.
    pub symbols: Vec<Var>,
}

/// A function to emit.
#[derive(Clone, Debug)]
pub struct Function {
    /// The function name.
    pub name: String,
    /// Its documentation (markdown).
    pub doc: String,
    /// The arguments.
    pub args: Vec<Arg>,
    /// The result's shape.
    pub shape: Shape,
    /// The result's scalars, flattened row-major (tuple parts in order).
    pub outputs: Vec<Id>,
}

/// An emitted function.
#[derive(Clone, Debug)]
pub struct Emitted {
    /// The function's tokens.
    pub tokens: TokenStream,
    /// Its operation counts.
    pub counts: OpCounts,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Prec {
    Sum = 0,
    Product = 1,
    Unary = 2,
    Atom = 3,
}

struct Emitter<'a> {
    arena: &'a Arena,
    program: &'a Program,
    names: HashMap<Value, TokenStream>,
}

impl Emitter<'_> {
    fn literal(n: Number) -> TokenStream {
        let x = n.to_f64();
        if x == 0.0 {
            return quote!(R::ZERO);
        }
        if x == 1.0 {
            return quote!(R::ONE);
        }
        let lit = Literal::f64_unsuffixed(x.abs());
        if x < 0.0 {
            quote!(R::lit(-#lit))
        } else {
            quote!(R::lit(#lit))
        }
    }

    /// The expression of `v`, with its precedence.
    fn expr(&self, v: Value) -> (TokenStream, Prec) {
        if let Some(name) = self.names.get(&v) {
            return (name.clone(), Prec::Atom);
        }
        match self.program.op(v) {
            Op::Const(n) => (Self::literal(*n), Prec::Atom),
            Op::Input(x) => {
                let id = format_ident!("{}", self.arena.symbol_name(*x));
                (quote!(#id), Prec::Atom)
            }
            Op::Add(a, b) => {
                let a = self.operand(*a, Prec::Sum);
                let b = self.operand(*b, Prec::Product);
                (quote!(#a + #b), Prec::Sum)
            }
            Op::Sub(a, b) => {
                let a = self.operand(*a, Prec::Sum);
                let b = self.operand(*b, Prec::Product);
                (quote!(#a - #b), Prec::Sum)
            }
            Op::Mul(a, b) => {
                let a = self.operand(*a, Prec::Product);
                let b = self.operand(*b, Prec::Unary);
                (quote!(#a * #b), Prec::Product)
            }
            Op::Div(a, b) => {
                let a = self.operand(*a, Prec::Product);
                let b = self.operand(*b, Prec::Unary);
                (quote!(#a / #b), Prec::Product)
            }
            Op::Neg(a) => {
                let a = self.operand(*a, Prec::Atom);
                (quote!(-#a), Prec::Unary)
            }
            Op::Sin(a) => {
                let a = self.operand(*a, Prec::Atom);
                (quote!(#a.sin()), Prec::Atom)
            }
            Op::Cos(a) => {
                let a = self.operand(*a, Prec::Atom);
                (quote!(#a.cos()), Prec::Atom)
            }
            Op::Sqrt(a) => {
                let a = self.operand(*a, Prec::Atom);
                (quote!(#a.sqrt()), Prec::Atom)
            }
            Op::Product(_) => unreachable!("products are split before emission"),
        }
    }

    fn operand(&self, v: Value, min: Prec) -> TokenStream {
        let (t, p) = self.expr(v);
        if (p as u8) < (min as u8) {
            quote!((#t))
        } else {
            t
        }
    }
}

/// Emits one function of `arena`'s expressions.
pub fn emit_function(arena: &Arena, f: &Function) -> Emitted {
    let mut lowering = Lowering::new(arena);
    for &id in &f.outputs {
        lowering.output(id);
    }
    let program = lowering.finish();
    let schedule = program.schedule();
    let uses = program.use_counts(&schedule);

    // sin/cos pairs of the same argument become one sin_cos call
    let mut sin_of: HashMap<Value, Value> = HashMap::new();
    let mut cos_of: HashMap<Value, Value> = HashMap::new();
    for &v in &schedule {
        match program.op(v) {
            Op::Sin(a) => {
                sin_of.insert(*a, v);
            }
            Op::Cos(a) => {
                cos_of.insert(*a, v);
            }
            _ => {}
        }
    }

    let mut counts = OpCounts::default();
    let mut emitter = Emitter {
        arena,
        program: &program,
        names: HashMap::new(),
    };
    let mut statements: Vec<TokenStream> = Vec::new();
    let mut temp = 0usize;
    for &v in &schedule {
        let op = program.op(v);
        match op {
            Op::Add(..) | Op::Sub(..) => counts.add += 1,
            Op::Mul(..) => counts.mul += 1,
            Op::Div(..) => counts.div += 1,
            Op::Neg(..) => counts.neg += 1,
            Op::Sin(..) => counts.sin += 1,
            Op::Cos(..) => counts.cos += 1,
            Op::Sqrt(..) => counts.sqrt += 1,
            Op::Const(_) | Op::Input(_) | Op::Product(_) => {}
        }
        if emitter.names.contains_key(&v) {
            continue;
        }
        match op {
            Op::Const(_) | Op::Input(_) => continue,
            Op::Sin(a) | Op::Cos(a) => {
                let a = *a;
                let suffix = match program.op(a) {
                    Op::Input(x) => arena.symbol_name(*x).trim_start_matches('q').to_string(),
                    _ => {
                        temp += 1;
                        format!("_{}", temp - 1)
                    }
                };
                let arg = emitter.operand(a, Prec::Atom);
                match (sin_of.get(&a), cos_of.get(&a)) {
                    (Some(&s), Some(&c)) => {
                        let (sn, cn) = (format_ident!("s{suffix}"), format_ident!("c{suffix}"));
                        statements.push(quote!(let (#sn, #cn) = #arg.sin_cos();));
                        emitter.names.insert(s, quote!(#sn));
                        emitter.names.insert(c, quote!(#cn));
                    }
                    _ => {
                        let is_sin = matches!(op, Op::Sin(_));
                        let name = format_ident!("{}{suffix}", if is_sin { "s" } else { "c" });
                        let call = if is_sin {
                            quote!(#arg.sin())
                        } else {
                            quote!(#arg.cos())
                        };
                        statements.push(quote!(let #name = #call;));
                        emitter.names.insert(v, quote!(#name));
                    }
                }
            }
            _ if uses[v.index()] >= 2 => {
                let (e, _) = emitter.expr(v);
                let name = format_ident!("t{temp}");
                temp += 1;
                statements.push(quote!(let #name = #e;));
                emitter.names.insert(v, quote!(#name));
            }
            _ => {}
        }
    }

    // arguments, destructured; unused elements are `_`
    let used: Vec<Var> = schedule
        .iter()
        .filter_map(|&v| match program.op(v) {
            Op::Input(x) => Some(*x),
            _ => None,
        })
        .collect();
    let mut params = Vec::new();
    let mut unpack = Vec::new();
    for arg in &f.args {
        let n = Literal::usize_unsuffixed(arg.symbols.len());
        let any_used = arg.symbols.iter().any(|s| used.contains(s));
        let pname = if any_used {
            format_ident!("{}", arg.name)
        } else {
            format_ident!("_{}", arg.name)
        };
        params.push(quote!(#pname: &[R; #n]));
        if any_used {
            let pats = arg.symbols.iter().map(|s| {
                if used.contains(s) {
                    let id = format_ident!("{}", arena.symbol_name(*s));
                    quote!(#id)
                } else {
                    quote!(_)
                }
            });
            unpack.push(quote!(let [#(#pats),*] = *#pname;));
        }
    }

    let results: Vec<TokenStream> = program.outputs.iter().map(|&v| emitter.expr(v).0).collect();
    let ret_ty = f.shape.type_tokens();
    let ret = f.shape.value_tokens(&mut results.into_iter());
    let name = Ident::new(&f.name, Span::call_site());
    let doc = format!("{}\n\nOperations: {}.", f.doc, counts);
    let doc_lines = doc.lines().map(|l| format!(" {l}"));
    let tokens = quote! {
        #(#[doc = #doc_lines])*
        #[inline]
        #[must_use]
        pub fn #name<R: Real>(#(#params),*) -> #ret_ty {
            #(#unpack)*
            #(#statements)*
            #ret
        }
    };
    Emitted { tokens, counts }
}
