//! Sparse multivariate polynomials over atoms, reduced modulo `sin(x)^2 + cos(x)^2 = 1`.
//!
//! An atom is any expression that is not a sum, a product or a constant: a symbol,
//! `sin(x)`, `cos(x)`, `sqrt(x)`, a reciprocal, or a subexpression kept opaque because
//! expanding it would be too large. In the reduced form no monomial contains `sin(x)`
//! squared (it becomes `1 - cos(x)^2`); that form is unique (the relations form a Gröbner
//! basis), so two polynomials are equal exactly when their reduced forms are, and like terms
//! cancel.

use std::collections::BTreeMap;

use crate::expr::Id;
use crate::number::Number;

/// A product of atoms with positive exponents, sorted by atom.
pub type Monomial = Vec<(Id, u32)>;

/// A polynomial: monomials with nonzero coefficients, in canonical (sorted) order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Poly {
    terms: BTreeMap<Monomial, Number>,
}

/// Maps a `sin(x)` atom to its `cos(x)` partner (for the reduction); `None` for other atoms.
pub type SinPartner<'a> = dyn FnMut(Id) -> Option<Id> + 'a;

impl Poly {
    /// The zero polynomial.
    pub fn zero() -> Poly {
        Poly::default()
    }

    /// A constant.
    pub fn constant(c: Number) -> Poly {
        let mut p = Poly::zero();
        p.add_term(Vec::new(), c);
        p
    }

    /// A single atom.
    pub fn atom(a: Id) -> Poly {
        let mut p = Poly::zero();
        p.add_term(vec![(a, 1)], Number::ONE);
        p
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// `true` for the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// `true` for the zero polynomial (no terms).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// The constant value, if the polynomial is constant.
    pub fn as_constant(&self) -> Option<Number> {
        match self.terms.len() {
            0 => Some(Number::ZERO),
            1 => self.terms.get(&Vec::new()).copied(),
            _ => None,
        }
    }

    /// The terms in canonical order.
    pub fn terms(&self) -> impl Iterator<Item = (&Monomial, &Number)> {
        self.terms.iter()
    }

    /// Adds `coeff * mono` (no reduction; `mono` must already be reduced).
    pub fn add_term(&mut self, mono: Monomial, coeff: Number) {
        if coeff.is_zero() {
            return;
        }
        match self.terms.entry(mono) {
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert(coeff);
            }
            std::collections::btree_map::Entry::Occupied(mut e) => {
                let s = e.get().add(coeff);
                if s.is_zero() {
                    e.remove();
                } else {
                    *e.get_mut() = s;
                }
            }
        }
    }

    /// `self += k * other`.
    pub fn add_scaled(&mut self, other: &Poly, k: Number) {
        for (m, c) in &other.terms {
            self.add_term(m.clone(), c.mul(k));
        }
    }

    /// `self * other`, reduced; `None` if the result would exceed `budget` terms.
    pub fn mul(&self, other: &Poly, budget: usize, partner: &mut SinPartner<'_>) -> Option<Poly> {
        if self.terms.len().saturating_mul(other.terms.len()) > budget.saturating_mul(64) {
            return None;
        }
        let mut out = Poly::zero();
        for (ma, ca) in &self.terms {
            for (mb, cb) in &other.terms {
                let m = mono_mul(ma, mb);
                out.add_reduced(m, ca.mul(*cb), partner);
            }
            if out.terms.len() > budget.saturating_mul(4) {
                return None;
            }
        }
        (out.terms.len() <= budget).then_some(out)
    }

    /// Adds `coeff * mono`, rewriting `sin(x)^2` as `1 - cos(x)^2` until none is left.
    pub fn add_reduced(&mut self, mono: Monomial, coeff: Number, partner: &mut SinPartner<'_>) {
        let hit = mono
            .iter()
            .position(|&(a, e)| e >= 2 && partner(a).is_some());
        let Some(i) = hit else {
            self.add_term(mono, coeff);
            return;
        };
        let (s, e) = mono[i];
        let c = partner(s).expect("checked above");
        let mut lower = mono.clone();
        if e == 2 {
            lower.remove(i);
        } else {
            lower[i].1 = e - 2;
        }
        let with_cos = mono_mul(&lower, &[(c, 2)]);
        self.add_reduced(lower, coeff, partner);
        self.add_reduced(with_cos, coeff.neg(), partner);
    }

    /// `self ^ exp`, reduced; `None` past the budget.
    pub fn pow(&self, exp: u32, budget: usize, partner: &mut SinPartner<'_>) -> Option<Poly> {
        let mut acc = Poly::constant(Number::ONE);
        for _ in 0..exp {
            acc = acc.mul(self, budget, partner)?;
        }
        Some(acc)
    }

    /// The largest monomial dividing every term (`[]` if none).
    pub fn common_monomial(&self) -> Monomial {
        let mut it = self.terms.keys();
        let Some(first) = it.next() else {
            return Vec::new();
        };
        let mut g: Monomial = first.clone();
        for m in it {
            g.retain_mut(|(a, e)| match m.iter().find(|(b, _)| b == a) {
                Some(&(_, f)) => {
                    *e = (*e).min(f);
                    true
                }
                None => false,
            });
            if g.is_empty() {
                break;
            }
        }
        g
    }

    /// `self / mono` for a monomial that divides every term.
    pub fn div_monomial(&self, mono: &Monomial) -> Poly {
        let mut out = Poly::zero();
        for (m, c) in &self.terms {
            out.add_term(mono_div(m, mono), *c);
        }
        out
    }

    /// `-self`.
    pub fn neg(&self) -> Poly {
        let mut out = Poly::zero();
        out.add_scaled(self, Number::MINUS_ONE);
        out
    }

    /// Splits into `(terms containing atom / atom, other terms)`.
    pub fn split(&self, atom: Id) -> (Poly, Poly) {
        let (mut with, mut without) = (Poly::zero(), Poly::zero());
        for (m, c) in &self.terms {
            if m.iter().any(|&(a, _)| a == atom) {
                with.add_term(mono_div(m, &vec![(atom, 1)]), *c);
            } else {
                without.add_term(m.clone(), *c);
            }
        }
        (with, without)
    }

    /// The atoms that occur, with the number of terms each occurs in.
    pub fn atom_counts(&self) -> BTreeMap<Id, usize> {
        let mut counts = BTreeMap::new();
        for m in self.terms.keys() {
            for &(a, _) in m {
                *counts.entry(a).or_insert(0) += 1;
            }
        }
        counts
    }

    /// The first term's coefficient (canonical order), if any.
    pub fn leading_coefficient(&self) -> Option<Number> {
        self.terms.values().next().copied()
    }
}

/// The product of two sorted monomials.
pub fn mono_mul(a: &[(Id, u32)], b: &[(Id, u32)]) -> Monomial {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].0.cmp(&b[j].0) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push((a[i].0, a[i].1 + b[j].1));
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

/// `a / b` for a monomial `b` dividing `a`.
fn mono_div(a: &[(Id, u32)], b: &Monomial) -> Monomial {
    let mut out = Vec::with_capacity(a.len());
    for &(x, e) in a {
        let f = b.iter().find(|(y, _)| *y == x).map_or(0, |&(_, f)| f);
        if e > f {
            out.push((x, e - f));
        }
    }
    out
}
