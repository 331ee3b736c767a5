//! fcm-symbolic: a small computer-algebra core and the rigid-body derivation of serial chains.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod chain;
pub mod number;

pub use chain::{Angle, Chain, Convention, Joint, JointKind, Link, Tool};
pub use number::{Number, Rational};
