//! fcm-symbolic: a small computer-algebra core and the rigid-body derivation of serial chains.
//!
//! ```
//! use fcm_symbolic::{Arena, Simplifier, VarKind};
//!
//! let mut a = Arena::new();
//! let q = a.named("q", VarKind::Position);
//! let (s, c) = (a.sin(q), a.cos(q));
//! let s2 = a.mul(s, s);
//! let c2 = a.mul(c, c);
//! let e = a.add(s2, c2);
//! let one = Simplifier::new().simplify(&mut a, e);
//! assert_eq!(a.display(one).to_string(), "1");
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod chain;
pub mod expr;
pub mod number;
pub mod parse;
pub mod poly;
pub mod rigid_body;
pub mod simplify;
pub mod trig;

pub use chain::{Angle, Chain, Convention, Joint, JointKind, Link, Tool};
pub use expr::{Arena, Id, Node, Var, VarKind};
pub use number::{Number, Rational};
pub use poly::Poly;
pub use rigid_body::{
    derive, try_derive, Derivation, DerivationTooLarge, DeriveOptions, Method, Parameters, MAX_WORK,
};
pub use simplify::Simplifier;
