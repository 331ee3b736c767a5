//! The water jet's reaction on the cannon (paper Section 4.1, Eq. 7): its magnitude and the
//! two ways it can enter the joint torques, as external forces of fcm-sim
//! ([`fcm_sim::force`]).
//!
//! The magnitude is `F = rho (pi D^2 / 4) v^2` ([`reaction_force`], 754.3 N for the paper's
//! nozzle; the paper's Eq. 6 carries an extra factor `v`, see `fcm errata`), optionally
//! ramped up from zero at start-up. It enters the dynamics as `tau_ext = J(q)^T f` (Eq. 7:
//! `M qdd + C qd + G = tau + J^T f`), with `J` the linear Jacobian of the point where the
//! force `f` (base frame) acts.
//!
//! fcm-sim knows only general forces (a point of a link, a direction fixed or along the tool
//! axis, a magnitude), and of jets only the general physics of [`fcm_sim::force::momentum_flux`]
//! (a scenario file's `magnitude = "jet"`); which force the paper's jet exerts, and where, is
//! the paper's reading and is defined here: [`physical`] and [`paper`]. The scenario file
//! `models/scenarios.toml` writes the same two as `[[disturbance.physical]]` and
//! `[[disturbance.paper]]` (a scenario file cannot call Rust), and `tests/simulator.rs`
//! checks that they resolve to exactly these.
//!
//! ```
//! let f = fcm_paper::jet::reaction_force();
//! assert!((f - 754.3).abs() < 0.05);
//! let tau = fcm_paper::jet::paper(f).torque(0.0, &[0.3; fcm_runtime::model::DOF]);
//! assert!(tau.iter().any(|&t| t != 0.0));
//! ```

use fcm_runtime::model::DOF;
use fcm_sim::force::{momentum_flux, Direction, ExternalForce, Point, Ramp};

/// Water density `rho`, kg/m^3 (Section 4.1).
pub const DENSITY: f64 = 1000.0;
/// Nozzle diameter `D`, m (Section 4.1: 7 cm).
pub const NOZZLE_DIAMETER: f64 = 0.07;
/// Exit velocity `v_out`, m/s (Section 4.1).
pub const EXIT_VELOCITY: f64 = 14.0;

/// The jet's reaction `F = rho (pi D^2 / 4) v^2` for the paper's nozzle, N (754.3 N; the
/// paper's Eq. 6 prints `rho A v^3`, whose value it does not use).
pub fn reaction_force() -> f64 {
    momentum_flux(DENSITY, NOZZLE_DIAMETER, EXIT_VELOCITY)
}

/// The physical reaction: `f = -F a(q)` at the nozzle tip, with `a(q)` the unit nozzle
/// axis (the jet's direction), `tau_ext = J_tip(q)^T f` (the generated `tool_force_torque`).
///
/// For the paper's geometry this torque is **zero** at every `q`: the nozzle axis is the
/// line of link 2 itself (frame 2's `x` axis, which passes through joint 2), so the line
/// of action of `f` passes through the pitch axis and has no moment about it; and that
/// line lies in the vertical plane through the yaw axis `z0` (the plane of link 2 at
/// yaw `q1`), and a force whose line of action is coplanar with an axis has no moment
/// about it either. The reaction only loads the bearings. A nozzle offset from the joint
/// axes (a tool point off the link line, or an axis not along it) would give torques.
pub fn physical(force: f64) -> ExternalForce {
    ExternalForce {
        point: Point::Tool,
        direction: Direction::ToolAxis(-1.0),
        magnitude: force,
        ramp: Ramp::None,
    }
}

/// The force the paper's appendix implies: `f = (+F, 0, 0)` in the base frame, fixed in
/// direction, applied at link 2's centre of mass (`a2 - L2/2 = 137.78` mm from joint 2),
/// `tau_ext = Jv_2(q)^T f` (the generated `com_force_torque`).
///
/// The appendix's `tau1` contains `+F s1 (a1 - L2/2 c2 + a2 c2)` and its `tau2` contains
/// `-1/2 F c1 s2 (L2 - 2 a2)`. Those are the torques the actuators must supply, i.e. the
/// left-hand side of Eq. 7 moved across: `-J^T f`. With `p_c2 = ((a1 + l c2) c1,
/// (a1 + l c2) s1, d1 + l s2)`, `l = a2 - L2/2`, `Jv_2^T (F, 0, 0) = (-F s1 (a1 + l c2),
/// -F l c1 s2)`, whose negative is exactly the two appendix terms
/// (`l = a2 - L2/2`, so `-1/2 (L2 - 2 a2) = l`). `tests/simulator.rs` checks this
/// numerically. Unlike the physical reaction, this force does not turn with the nozzle
/// and does not act on the nozzle's axis, so it loads both joints (up to about 18 N m on
/// the yaw joint and 10 N m on the pitch joint for the paper's trajectory).
///
/// "Link 2" is the last link of the compiled-in model (the cannon has two).
pub fn paper(force: f64) -> ExternalForce {
    ExternalForce {
        point: Point::CentreOfMass(DOF - 1),
        direction: Direction::Fixed([1.0, 0.0, 0.0]),
        magnitude: force,
        ramp: Ramp::None,
    }
}
