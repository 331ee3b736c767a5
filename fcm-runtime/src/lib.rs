//! fcm-runtime: the generated dynamics of the robot in `models/fcm.toml`, for firmware and
//! simulators, without `std` and without a heap.
//!
//! The build script runs `fcm-codegen` on the model (or on the file named by the
//! `FCM_MODEL` environment variable) and [`model`] includes the result: straight-line
//! functions generic over [`Real`] (`f32` or `f64`).
//!
//! ```
//! use fcm_runtime::model;
//!
//! let q = [0.1_f32, 0.2];
//! let qd = [0.0_f32, 0.0];
//! let m = model::mass_matrix(&q);
//! let g = model::gravity(&q);
//! let tau = model::inverse_dynamics(&q, &qd, &[0.0, 0.0]);
//! assert_eq!(tau, g);
//! assert!(m[0][0] > 0.0 && m[1][1] > 0.0);
//! ```
#![no_std]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod control;
pub mod dynamics;
pub mod integrate;
pub mod real;
pub mod trig;

pub use real::Real;

/// The generated model: constants and functions of `q`, `qd`, `qdd` and a tool force.
#[allow(clippy::all)]
pub mod model {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/fcm_model.rs"));
}

#[cfg(feature = "nalgebra")]
pub mod na;
