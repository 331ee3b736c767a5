//! fcm-runtime: generated robot dynamics for firmware and simulators, without `std` and
//! without a heap. The [`Dynamics`] trait every generated model implements, the
//! [`Real`] scalar (`f32` or `f64`), and controllers ([`control`]), forward dynamics
//! ([`dynamics`]) and an integrator ([`integrate`]) generic over both.
//!
//! The build script compiles the cannon of `models/fcm.toml` (or the file named by the
//! `FCM_MODEL` environment variable) into [`model`]:
//!
//! ```
//! use fcm_runtime::model;
//!
//! let q = [0.1_f32; model::DOF];
//! let qd = [0.0_f32; model::DOF];
//! let m = model::mass_matrix(&q);
//! let g = model::gravity(&q);
//! let tau = model::inverse_dynamics(&q, &qd, &[0.0; model::DOF]);
//! assert_eq!(tau, g);
//! assert!((0..model::DOF).all(|i| m[i][i] > 0.0));
//! ```
//!
//! # Your own robots
//! A crate compiles its own models in its build script, prost-build style, one module per
//! call, and includes each with [`include_model!`]:
//!
//! ```text
//! // build.rs (build-dependency: fcm-codegen)
//! fn main() {
//!     if let Err(e) = fcm_codegen::Config::new().model("models/arm.toml").module("arm").compile() {
//!         eprint!("{}", fcm_codegen::render_compile_error(&e));
//!         std::process::exit(1);
//!     }
//! }
//! ```
//! ```text
//! // src/lib.rs (dependency: fcm-runtime)
//! pub mod arm {
//!     fcm_runtime::include_model!("arm");
//! }
//! // arm::mass_matrix(&q), or generically through arm::Model: fcm_runtime::Dynamics<3>
//! ```
#![no_std]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

// `std`: the standard library's square root ([`Real`])
#[cfg(feature = "std")]
extern crate std;

// Generated code names this crate `fcm_runtime`, here as in its users.
extern crate self as fcm_runtime;

pub mod control;
pub mod dynamics;
pub mod integrate;
mod model_trait;
pub mod real;
pub mod trig;

pub use model_trait::{Dynamics, JointKind};
pub use real::Real;

/// Includes the module that `fcm_codegen::Config::module(name)` generated into `OUT_DIR`:
/// its constants, its functions and `pub struct Model`, which implements [`Dynamics`].
/// Use it inside a module of its own: `pub mod arm { fcm_runtime::include_model!("arm"); }`.
///
/// The generated items are not linted (clippy would, for example, take a joint limit of
/// 90 degrees for an approximation of `FRAC_PI_2`): they are generated, not written.
#[macro_export]
macro_rules! include_model {
    ($name:literal) => {
        #[allow(
            clippy::all,
            clippy::pedantic,
            clippy::nursery,
            missing_docs,
            dead_code
        )]
        mod __fcm_generated {
            include!(concat!(env!("OUT_DIR"), "/", $name, ".rs"));
        }
        pub use __fcm_generated::*;
    };
}

/// The generated model of `models/fcm.toml` (or `$FCM_MODEL`): constants and functions of
/// `q`, `qd`, `qdd` and external forces, and [`model::Model`], its [`Dynamics`].
pub mod model {
    include_model!("fcm_model");
}

#[cfg(feature = "nalgebra")]
pub mod na;
