//! fcm-reference: numeric rigid-body dynamics of serial chains on nalgebra, in `f64`.
//!
//! This crate is the test oracle (and benchmark baseline) for fcm's symbolic compiler. It reads
//! only the plain data of a [`Chain`](fcm_model::Chain), converts it to `f64` once
//! ([`RefModel::new`]), and shares no algorithm with the symbolic path. As in Pinocchio, the
//! model is constant data and the algorithms are free functions named after what they compute:
//!
//! - [`forward_kinematics`], [`tool_position`], [`tool_axis`], [`tool_jacobian`];
//! - [`rnea`] (inverse dynamics), [`gravity`], [`forward_dynamics`];
//! - [`regressor`] and [`standard_parameters`] (`tau + friction = Y pi`);
//! - [`crba`] and, by a second independent route, [`mass_matrix_jacobians`];
//! - [`mass_matrix_derivatives`] (exact, by dual numbers) and the Christoffel
//!   [`coriolis_matrix`];
//! - [`kinetic_energy`], [`potential_energy`].
//!
//! Conventions: standard D-H is `Rz(theta) Tz(d) Tx(a) Rx(alpha)` with joint `i` about
//! `z_{i-1}`; modified D-H is `Rx(alpha) Tx(a) Rz(theta) Tz(d)` with joint `i` about `z_i`;
//! link `i`'s inertial data is in frame `i` (after its joint's transform). The equations of
//! motion are `M(q) qdd + C(q, qd) qd + G(q) = tau`, with `G = dP/dq` and
//! `P = -sum_i m_i g . p_ci`.
//!
//! # Example
//! A single pendulum: a point mass of 2 kg at 0.5 m along `x_1`, swinging about the
//! horizontal `z_0` under gravity along `-y`.
//! ```
//! use fcm_model::{Angle, Chain, Convention, Joint, JointKind, Link, Tool};
//! use fcm_model::Number;
//! use fcm_reference::{crba, gravity, rnea, RefModel};
//!
//! let zero = Number::ZERO;
//! let chain = Chain {
//!     name: "pendulum".into(),
//!     convention: Convention::Standard,
//!     joints: vec![Joint {
//!         name: "j1".into(),
//!         kind: JointKind::Revolute,
//!         a: Number::int(0),
//!         alpha: Angle::ZERO,
//!         d: zero,
//!         theta: Angle::ZERO,
//!         limits: [-3.0, 3.0],
//!         origin: fcm_model::Origin::IDENTITY,
//!         axis: Joint::Z,
//!     }],
//!     links: vec![Link {
//!         name: "bob".into(),
//!         mass: Number::int(2),
//!         com: [Number::ratio(1, 2), zero, zero],
//!         inertia: [[zero; 3]; 3],
//!     }],
//!     gravity: [zero, Number::parse_decimal("-9.81").unwrap(), zero],
//!     tool: Tool { link: 0, point: [zero; 3], axis: [Number::ONE, zero, zero] },
//!     drives: Vec::new(),
//! };
//! let model = RefModel::new(&chain);
//! let q = [0.3];
//! // M = m l^2, G = m g l cos(q)
//! assert!((crba(&model, &q)[(0, 0)] - 0.5).abs() < 1e-15);
//! assert!((gravity(&model, &q)[0] - 2.0 * 9.81 * 0.5 * 0.3f64.cos()).abs() < 1e-12);
//! let tau = rnea(&model, &q, &[1.0], &[2.0]);
//! assert!((tau[0] - (0.5 * 2.0 + 2.0 * 9.81 * 0.5 * 0.3f64.cos())).abs() < 1e-12);
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod derivatives;
mod jacobian_form;
mod kinematics;
mod model;
mod spatial;

pub use derivatives::{
    inverse_dynamics_derivatives, inverse_dynamics_lagrangian, tool_jacobian_dot_qd,
};
pub use jacobian_form::{coriolis_matrix, mass_matrix_derivatives, mass_matrix_jacobians};
pub use kinematics::{
    com_force_torque, forward_kinematics, point_jacobian, potential_energy, tool_axis,
    tool_jacobian, tool_position,
};
pub use model::{RefJoint, RefLink, RefModel, RefTool};
pub use spatial::{
    crba, forward_dynamics, gravity, joint_friction, kinetic_energy, regressor, rnea,
    standard_parameters,
};
