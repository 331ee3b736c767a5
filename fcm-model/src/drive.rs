//! Drive trains: what sits between a motor and its joint. A [`Drive`] is a motor's rotor
//! (with the gear's input stage) behind a chain of gear stages, and the friction the joint
//! sees. Its effect on the rigid-body dynamics is the reflected rotor inertia (the
//! *armature*) `N^2 J_rotor` on the joint's diagonal entry of `M`, `N` the total ratio.
//!
//! ```
//! use fcm_model::{Drive, GearStage, Number};
//!
//! let worm = GearStage {
//!     ratio: Number::int(50),
//!     efficiency: Number::ratio(2, 5),
//!     backdrive_efficiency: Some(Number::ZERO),
//! };
//! let planetary = GearStage {
//!     ratio: Number::int(23),
//!     efficiency: Number::ratio(3, 4),
//!     backdrive_efficiency: None,
//! };
//! let drive = Drive {
//!     stages: vec![planetary, worm],
//!     rotor_inertia: Number::ratio(333, 100).mul(Number::ratio(1, 10_000_000)),
//!     ..Drive::default()
//! };
//! assert_eq!(drive.ratio(), Number::int(1150));
//! assert!(drive.self_locking());
//! // N^2 J: 1150^2 * 3.33 g cm^2 = 0.440 kg m^2
//! assert!((drive.armature().to_f64() - 0.4403925).abs() < 1e-12);
//! ```

use fcm_number::Number;

/// One gear stage, from the motor's side to the joint's.
#[derive(Clone, Debug, PartialEq)]
pub struct GearStage {
    /// Reduction `omega_in / omega_out` (> 0; 23 for 23:1).
    pub ratio: Number,
    /// Efficiency driving forward, motor to joint, in (0, 1].
    pub efficiency: Number,
    /// Efficiency when the load drives the motor, in [0, 1]; 0 for a self-locking stage
    /// (a worm whose lead angle is below its friction angle). `None`: the same as
    /// [`GearStage::efficiency`].
    pub backdrive_efficiency: Option<Number>,
}

/// The drive train of one joint. Every field but the stages is optional in a model file
/// and zero (or absent) by default.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// Gear stages, motor to joint; none for a direct drive.
    pub stages: Vec<GearStage>,
    /// Rotor inertia about its axis, motor side, with the gear's input stage: kg m^2.
    pub rotor_inertia: Number,
    /// Viscous friction at the joint: N m s/rad (revolute) or N s/m (prismatic).
    pub viscous_friction: Number,
    /// Coulomb friction at the joint: N m (revolute) or N (prismatic).
    pub coulomb_friction: Number,
    /// The joint speed below which Coulomb friction is smoothed (`v_s` of
    /// [`Drive::friction`]): rad/s or m/s, > 0.
    pub friction_smoothing: Number,
    /// The motor's ratings, motor side, if given.
    pub motor: Option<MotorRatings>,
}

/// A motor's limits, on its own shaft.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorRatings {
    /// Continuous (nominal) torque, N m.
    pub continuous_torque: Number,
    /// Peak (stall or short-time) torque, N m; at least the continuous torque.
    pub peak_torque: Number,
    /// The highest speed, rad/s (no-load speed or speed limit).
    pub max_speed: Number,
}

impl Default for Drive {
    /// A direct drive without rotor inertia or friction.
    fn default() -> Drive {
        Drive {
            stages: Vec::new(),
            rotor_inertia: Number::ZERO,
            viscous_friction: Number::ZERO,
            coulomb_friction: Number::ZERO,
            friction_smoothing: Drive::default_friction_smoothing(),
            motor: None,
        }
    }
}

impl Drive {
    /// The default [`Drive::friction_smoothing`], 0.001 rad/s (or m/s).
    pub fn default_friction_smoothing() -> Number {
        Number::ratio(1, 1000)
    }

    /// The friction torque (force) at joint speed `v`, taken from the motion:
    /// `F_v v + F_c v / sqrt(v^2 + v_s^2)`, a smooth Coulomb term that a fixed-step
    /// integrator can follow (it reaches 99.5 % of `F_c` at `10 v_s`). Dissipative:
    /// `friction(v) v >= 0`.
    pub fn friction(&self, v: f64) -> f64 {
        let vs = self.friction_smoothing.to_f64();
        self.viscous_friction.to_f64() * v
            + self.coulomb_friction.to_f64() * v / (v * v + vs * vs).sqrt()
    }

    /// `d friction / d v` at joint speed `v` ([`Drive::friction`]):
    /// `F_v + F_c v_s^2 / (v^2 + v_s^2)^(3/2)`.
    pub fn friction_derivative(&self, v: f64) -> f64 {
        let vs = self.friction_smoothing.to_f64();
        let r = v * v + vs * vs;
        self.viscous_friction.to_f64() + self.coulomb_friction.to_f64() * vs * vs / (r * r.sqrt())
    }

    /// The total reduction `N`, the product of the stages' ratios (1 without stages).
    pub fn ratio(&self) -> Number {
        self.stages.iter().fold(Number::ONE, |n, s| n.mul(s.ratio))
    }

    /// The forward efficiency, the product of the stages'.
    pub fn efficiency(&self) -> Number {
        self.stages
            .iter()
            .fold(Number::ONE, |n, s| n.mul(s.efficiency))
    }

    /// The efficiency when the load drives the motor: the product of the stages'.
    pub fn backdrive_efficiency(&self) -> Number {
        self.stages.iter().fold(Number::ONE, |n, s| {
            n.mul(s.backdrive_efficiency.unwrap_or(s.efficiency))
        })
    }

    /// `true` if some stage cannot be driven from the load's side.
    pub fn self_locking(&self) -> bool {
        self.backdrive_efficiency().is_zero()
    }

    /// The rotor inertia reflected to the joint, `N^2 J_rotor` (kg m^2, or kg for a prismatic
    /// joint whose last stage turns rotation into m of travel per rad).
    pub fn armature(&self) -> Number {
        let n = self.ratio();
        n.mul(n).mul(self.rotor_inertia)
    }
}
