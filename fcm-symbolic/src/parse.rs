//! A parser for infix expressions, for transcribed formulas (the paper's appendix) and tests.
//!
//! Grammar (whitespace is free):
//! ```text
//! sum     := product (('+' | '-') product)*
//! product := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' exponent)?
//! exponent:= integer | '-' integer | '(' '-'? integer ')'
//! primary := number | identifier | function '(' sum ')' | '(' sum ')'
//! function:= sin | cos | sqrt | s | c        (s(x) = sin(x), c(x) = cos(x), as the paper writes)
//! ```
//! Numbers are decimals (`275.56`, `1e-3`), kept exact; `-x^2` is `-(x^2)`. There is no
//! implicit multiplication: `2x` and `a (b)` are errors, so a transcription cannot silently
//! mean something else. The parser never panics; nesting is limited to [`MAX_DEPTH`].
//!
//! ```
//! use fcm_symbolic::{parse, Arena, VarKind};
//!
//! let mut a = Arena::new();
//! let e = parse(&mut a, "m2*(a1 + a2*c(q2))^2 - s(2*q2)/2", &|_| VarKind::Parameter).unwrap();
//! assert_eq!(a.symbol_count(), 4);
//! let v = a.eval(&[e], &|_| 0.5)[0];
//! assert!((v - (0.5 * (0.5 + 0.5 * 0.5f64.cos()).powi(2) - 1f64.sin() / 2.0)).abs() < 1e-15);
//! ```

use std::fmt;

use crate::expr::{Arena, Id, VarKind};
use crate::number::Number;

/// The deepest nesting of parentheses, unary signs and calls the parser accepts.
pub const MAX_DEPTH: usize = 200;

/// The largest exponent magnitude accepted after `^`.
pub const MAX_EXPONENT: i32 = 1000;

/// Why a text is not an expression: where (byte offset into the text) and what.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseError {
    /// Byte offset of the offending token (the text's length at its end).
    pub position: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "at byte {}: {}", self.position, self.message)
    }
}

impl std::error::Error for ParseError {}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Tok<'a> {
    Num(&'a str),
    Ident(&'a str),
    Op(char),
    Open,
    Close,
    End,
}

fn describe(t: Tok<'_>) -> String {
    match t {
        Tok::Num(n) => format!("number `{n}`"),
        Tok::Ident(s) => format!("identifier `{s}`"),
        Tok::Op(c) => format!("`{c}`"),
        Tok::Open => "`(`".into(),
        Tok::Close => "`)`".into(),
        Tok::End => "end of input".into(),
    }
}

fn tokenize(text: &str) -> Result<Vec<(Tok<'_>, usize)>, ParseError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        let start = i;
        if b.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if b.is_ascii_digit() || (b == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            if i < bytes.len() && bytes[i] == b'.' {
                i += 1;
                while i < bytes.len() && bytes[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
                let mut j = i + 1;
                if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                    j += 1;
                }
                if j < bytes.len() && bytes[j].is_ascii_digit() {
                    while j < bytes.len() && bytes[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            out.push((Tok::Num(&text[start..i]), start));
            continue;
        }
        if b.is_ascii_alphabetic() || b == b'_' {
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            out.push((Tok::Ident(&text[start..i]), start));
            continue;
        }
        let tok = match b {
            b'+' | b'-' | b'*' | b'/' | b'^' => Tok::Op(b as char),
            b'(' => Tok::Open,
            b')' => Tok::Close,
            _ => {
                let ch = text[start..].chars().next().unwrap_or('?');
                return Err(ParseError {
                    position: start,
                    message: format!("unexpected character `{ch}`"),
                });
            }
        };
        out.push((tok, start));
        i += 1;
    }
    out.push((Tok::End, text.len()));
    Ok(out)
}

struct Parser<'a, 'k> {
    toks: Vec<(Tok<'a>, usize)>,
    at: usize,
    depth: usize,
    kind_of: &'k dyn Fn(&str) -> VarKind,
}

impl<'a> Parser<'a, '_> {
    fn peek(&self) -> (Tok<'a>, usize) {
        // the token list always ends with End, and `at` never passes it
        self.toks[self.at.min(self.toks.len() - 1)]
    }

    fn bump(&mut self) -> (Tok<'a>, usize) {
        let t = self.peek();
        if t.0 != Tok::End {
            self.at += 1;
        }
        t
    }

    fn error<T>(&self, position: usize, message: String) -> Result<T, ParseError> {
        Err(ParseError { position, message })
    }

    fn enter(&mut self, position: usize) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return self.error(position, format!("nested deeper than {MAX_DEPTH} levels"));
        }
        Ok(())
    }

    fn sum(&mut self, ar: &mut Arena) -> Result<Id, ParseError> {
        let mut acc = self.product(ar)?;
        loop {
            match self.peek().0 {
                Tok::Op('+') => {
                    self.bump();
                    let r = self.product(ar)?;
                    acc = ar.add(acc, r);
                }
                Tok::Op('-') => {
                    self.bump();
                    let r = self.product(ar)?;
                    acc = ar.sub(acc, r);
                }
                _ => return Ok(acc),
            }
        }
    }

    fn product(&mut self, ar: &mut Arena) -> Result<Id, ParseError> {
        let mut acc = self.unary(ar)?;
        loop {
            match self.peek().0 {
                Tok::Op('*') => {
                    self.bump();
                    let r = self.unary(ar)?;
                    acc = ar.mul(acc, r);
                }
                Tok::Op('/') => {
                    let (_, p) = self.bump();
                    let r = self.unary(ar)?;
                    if ar.is_zero(r) {
                        return self.error(p, "division by zero".into());
                    }
                    acc = ar.div(acc, r);
                }
                _ => return Ok(acc),
            }
        }
    }

    fn unary(&mut self, ar: &mut Arena) -> Result<Id, ParseError> {
        let (t, p) = self.peek();
        match t {
            Tok::Op('-') | Tok::Op('+') => {
                self.bump();
                self.enter(p)?;
                let x = self.unary(ar)?;
                self.depth -= 1;
                Ok(if t == Tok::Op('-') { ar.neg(x) } else { x })
            }
            _ => self.power(ar),
        }
    }

    fn power(&mut self, ar: &mut Arena) -> Result<Id, ParseError> {
        let base = self.primary(ar)?;
        if self.peek().0 != Tok::Op('^') {
            return Ok(base);
        }
        self.bump();
        let e = self.exponent()?;
        if ar.is_zero(base) && e < 0 {
            return self.error(self.peek().1, "zero to a negative power".into());
        }
        Ok(ar.pow(base, e))
    }

    fn exponent(&mut self) -> Result<i32, ParseError> {
        let paren = self.peek().0 == Tok::Open;
        if paren {
            self.bump();
        }
        let neg = match self.peek().0 {
            Tok::Op('-') => {
                self.bump();
                true
            }
            Tok::Op('+') => {
                self.bump();
                false
            }
            _ => false,
        };
        let (t, p) = self.bump();
        let Tok::Num(text) = t else {
            return self.error(
                p,
                format!("expected an integer exponent, found {}", describe(t)),
            );
        };
        let value = text.parse::<i32>().ok().filter(|v| v.abs() <= MAX_EXPONENT);
        let Some(v) = value else {
            return self.error(
                p,
                format!("exponent `{text}` is not an integer of magnitude at most {MAX_EXPONENT}"),
            );
        };
        if paren {
            let (t, p) = self.bump();
            if t != Tok::Close {
                return self.error(p, format!("expected `)`, found {}", describe(t)));
            }
        }
        Ok(if neg { -v } else { v })
    }

    fn primary(&mut self, ar: &mut Arena) -> Result<Id, ParseError> {
        let (t, p) = self.bump();
        match t {
            Tok::Num(text) => match Number::parse_decimal(text) {
                Some(n) => Ok(ar.num(n)),
                None => self.error(p, format!("`{text}` is not a number")),
            },
            Tok::Ident(name) => {
                if self.peek().0 != Tok::Open {
                    let kind = (self.kind_of)(name);
                    return Ok(ar.named(name, kind));
                }
                let f: fn(&mut Arena, Id) -> Id = match name {
                    "sin" | "s" => Arena::sin,
                    "cos" | "c" => Arena::cos,
                    "sqrt" => Arena::sqrt,
                    _ => {
                        return self.error(
                            p,
                            format!(
                                "unknown function `{name}` (functions: sin, cos, s, c, sqrt; \
                                 write `{name}*(...)` for a product)"
                            ),
                        )
                    }
                };
                let x = self.group(ar)?;
                Ok(f(ar, x))
            }
            Tok::Open => {
                self.at -= 1;
                self.group(ar)
            }
            other => self.error(p, format!("expected an operand, found {}", describe(other))),
        }
    }

    /// `'(' sum ')'`.
    fn group(&mut self, ar: &mut Arena) -> Result<Id, ParseError> {
        let (t, p) = self.bump();
        if t != Tok::Open {
            return self.error(p, format!("expected `(`, found {}", describe(t)));
        }
        self.enter(p)?;
        let x = self.sum(ar)?;
        self.depth -= 1;
        let (t, q) = self.bump();
        if t != Tok::Close {
            return self.error(
                q,
                format!(
                    "expected `)` to close the `(` at byte {p}, found {}",
                    describe(t)
                ),
            );
        }
        Ok(x)
    }
}

/// Parses `text` into `arena`; new symbols get the kind `kind_of(name)`.
pub fn parse(
    arena: &mut Arena,
    text: &str,
    kind_of: &dyn Fn(&str) -> VarKind,
) -> Result<Id, ParseError> {
    let toks = tokenize(text)?;
    let mut p = Parser {
        toks,
        at: 0,
        depth: 0,
        kind_of,
    };
    if p.peek().0 == Tok::End {
        return p.error(0, "empty expression".into());
    }
    let x = p.sum(arena)?;
    let (t, pos) = p.peek();
    if t != Tok::End {
        let hint = match t {
            Tok::Open | Tok::Ident(_) | Tok::Num(_) => {
                " (there is no implicit multiplication: write `*`)"
            }
            Tok::Close => " (unbalanced parenthesis)",
            _ => "",
        };
        return p.error(
            pos,
            format!("expected an operator, found {}{hint}", describe(t)),
        );
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simplify::Simplifier;

    fn kind(name: &str) -> VarKind {
        if name.starts_with("qd") {
            VarKind::Rate
        } else if name.starts_with('q') {
            VarKind::Position
        } else {
            VarKind::Parameter
        }
    }

    fn value(text: &str, vars: &[(&str, f64)]) -> f64 {
        let mut a = Arena::new();
        let e = parse(&mut a, text, &kind).unwrap_or_else(|e| panic!("{text}: {e}"));
        let lookup: Vec<(crate::expr::Var, f64)> = vars
            .iter()
            .filter_map(|&(n, v)| a.lookup_symbol(n).map(|s| (s, v)))
            .collect();
        a.eval(&[e], &|v| {
            lookup
                .iter()
                .find(|(w, _)| *w == v)
                .map_or(f64::NAN, |p| p.1)
        })[0]
    }

    #[test]
    fn precedence_and_associativity() {
        let close = |t: &str, want: f64| {
            let got = value(t, &[("x", 2.0), ("y", 3.0)]);
            assert!((got - want).abs() < 1e-12, "{t}: {got} != {want}");
        };
        close("1 + 2*3", 7.0);
        close("(1 + 2)*3", 9.0);
        close("8/4/2", 1.0);
        close("8 - 4 - 2", 2.0);
        close("-x^2", -4.0);
        close("(-x)^2", 4.0);
        close("2*-x", -4.0);
        close("x - -y", 5.0);
        close("x^-1", 0.5);
        close("x^(-2)", 0.25);
        close("+x", 2.0);
        close("1.5e1 + .5", 15.5);
        close("s(x)^2 + c(x)^2", 1.0);
        close("sin(x) - s(x) + cos(y) - c(y)", 0.0);
        close("sqrt(x*8)", 4.0);
        assert_eq!(value("x_1*y2", &[("x_1", 1.5), ("y2", 2.0)]), 3.0);
    }

    #[test]
    fn numbers_are_exact() {
        let mut a = Arena::new();
        let e = parse(&mut a, "0.1 + 0.2 - 0.3", &kind).unwrap();
        assert!(a.is_zero(e));
        let e = parse(&mut a, "275.56/2", &kind).unwrap();
        assert_eq!(a.as_num(e), Some(Number::ratio(6889, 50)));
    }

    #[test]
    fn same_expression_same_polynomial() {
        let mut a = Arena::new();
        let x = parse(&mut a, "(a1 + a2*c(q2))^2", &kind).unwrap();
        let y = parse(
            &mut a,
            "a1^2 + 2*a1*a2*cos(q2) + a2^2 - a2^2*sin(q2)^2",
            &kind,
        )
        .unwrap();
        let mut s = Simplifier::new();
        assert_eq!(s.polynomial(&mut a, x), s.polynomial(&mut a, y));
        let v = a.lookup_symbol("q2").unwrap();
        assert_eq!(a.symbol_kind(v), VarKind::Position);
    }

    #[test]
    fn errors_say_where() {
        let err = |t: &str| {
            let mut a = Arena::new();
            parse(&mut a, t, &kind).expect_err(t)
        };
        assert_eq!(err("").position, 0);
        assert_eq!(err("1 +").position, 3);
        assert_eq!(err("(1 + 2").position, 6);
        assert!(err("(1 + 2").message.contains("byte 0"));
        assert_eq!(err("1 + 2)").position, 5);
        assert_eq!(err("2 x").position, 2);
        assert!(err("2 x").message.contains("implicit"));
        assert_eq!(err("f(x)").position, 0);
        assert_eq!(err("x^y").position, 2);
        assert_eq!(err("x^1.5").position, 2);
        assert_eq!(err("x^99999999999").position, 2);
        assert_eq!(err("1 / 0").position, 2);
        assert_eq!(err("0^-1").position, 4);
        assert_eq!(err("a # b").position, 2);
        assert_eq!(err("a é").position, 2);
        assert_eq!(err("sin x").position, 4);
        let deep = "(".repeat(MAX_DEPTH + 1) + "x" + &")".repeat(MAX_DEPTH + 1);
        assert!(err(&deep).message.contains("nested"));
        let minus = "-".repeat(10_000) + "x";
        assert!(err(&minus).message.contains("nested"));
    }

    #[test]
    fn never_panics_on_garbage() {
        let alphabet: Vec<char> = "0123456789.eE+-*/^() sincoqrtx_é\u{0}".chars().collect();
        let mut rng = fcm_number::SplitMix64::new(0x9E37_79B9_7F4A_7C15);
        for _ in 0..20_000 {
            let mut s = String::new();
            let len = (rng.next_u64() >> 59) as usize;
            for _ in 0..len {
                s.push(alphabet[(rng.next_u64() >> 33) as usize % alphabet.len()]);
            }
            let mut a = Arena::new();
            if let Err(e) = parse(&mut a, &s, &kind) {
                assert!(e.position <= s.len(), "{s:?}: {e}");
            }
        }
    }
}
