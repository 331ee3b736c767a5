//! fcm-dynamics: the symbolic rigid-body derivation of a serial chain. A
//! [`fcm_model::Chain`] in; `M(q)`, `C(q, qd)`, `G(q)`, inverse dynamics and tool
//! kinematics out, as expressions of one [`fcm_symbolic::Arena`].
//!
//! ```
//! use fcm_dynamics::{derive, DeriveOptions};
//!
//! let model = fcm_model::load_model("../models/fcm.toml".as_ref()).unwrap();
//! let d = derive(&model.chain, &DeriveOptions::default());
//! let m11 = d.evaluate(&[d.mass_matrix[1][1]], &[0.3, 0.4], &[0.0; 2], &[0.0; 2], &[0.0; 3]);
//! assert!(m11[0] > 0.0);
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod base;
mod builder;
mod derivation;
mod derivatives;
mod kinematics;
mod kinetic_energy;
mod lagrangian;
mod outputs;
mod recursive;
mod tool;

pub use base::BaseParameters;
pub use derivation::{
    derive, derive_model, try_derive, Derivation, DerivationTooLarge, DeriveOptions, Method,
    Parameters, Symbols, MAX_WORK,
};
pub use outputs::{output, Dim, Input, Output, Part, Printing, Shape, OUTPUTS};
