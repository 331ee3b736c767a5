//! External forces on the robot: a force at a point of a link, its direction fixed in the
//! base frame or along the tool axis (which turns with the robot), its magnitude in N with
//! an optional start-up [`Ramp`].
//!
//! A force `f` (base frame) at a point `p(q)` enters the dynamics as the joint torque
//! `tau_ext = J_p(q)^T f` (`M qdd + C qd + G = tau + tau_ext`), with `J_p` the linear
//! Jacobian of the point: the generated [`model::tool_force_torque`] at the tool point and
//! [`model::com_force_torque`] at a link's centre of mass. A [`ForceSet`] (a scenario's
//! `disturbance`) is a named set of such forces, summed.
//!
//! Scenario files write forces in `[[disturbance.<name>]]` tables (see
//! [`crate::scenario`]); the magnitude is a force (`"754.3 N"`) or `"jet"`, the reaction
//! of a fluid jet leaving the tool, [`momentum_flux`] of the file's `[jet]` table. That
//! one kind of magnitude is general physics (the momentum the fluid carries away per second,
//! `rho A v^2`), so it lives here; which force a particular paper's jet exerts, and where,
//! is that paper's reading and lives with it (`fcm_paper::jet` for the cannon).

use fcm_runtime::model::{self, DOF};

/// Where a force acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Point {
    /// The model's tool point (`[tool]` of the model file).
    Tool,
    /// The centre of mass of a link, by 0-based index (`link = 1` in a file is index 0).
    CentreOfMass(usize),
}

/// The direction of a force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Direction {
    /// A unit vector fixed in the base frame.
    Fixed([f64; 3]),
    /// `sign` (`+1` or `-1`) times the unit tool axis `a(q)` in the base frame
    /// ([`model::tool_axis`]): the direction turns with the robot.
    ToolAxis(f64),
}

/// How a force builds up at start-up.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Ramp {
    /// Full force from `t = 0`.
    #[default]
    None,
    /// `F t / T` for `t < T`.
    Linear {
        /// Ramp time `T`, s.
        time: f64,
    },
    /// `F (3 u^2 - 2 u^3)`, `u = t / T`, for `t < T`: no jump in the force's rate.
    Smoothstep {
        /// Ramp time `T`, s.
        time: f64,
    },
}

impl Ramp {
    /// The factor in `[0, 1]` on the force at time `t`.
    pub fn factor(&self, t: f64) -> f64 {
        let (time, smooth) = match *self {
            Ramp::None => return 1.0,
            Ramp::Linear { time } => (time, false),
            Ramp::Smoothstep { time } => (time, true),
        };
        if time <= 0.0 || t >= time {
            return 1.0;
        }
        let u = (t / time).max(0.0);
        if smooth {
            u * u * (3.0 - 2.0 * u)
        } else {
            u
        }
    }
}

/// The reaction of a fluid jet, `rho (pi D^2 / 4) v^2` in N: the momentum per second that
/// water of density `rho` (kg/m^3) leaving a round nozzle of diameter `D` (m) at velocity
/// `v` (m/s) carries away. It pushes the nozzle against the jet's direction.
pub fn momentum_flux(density: f64, diameter: f64, velocity: f64) -> f64 {
    density * core::f64::consts::PI * diameter * diameter / 4.0 * velocity * velocity
}

/// One external force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExternalForce {
    /// Where it acts.
    pub point: Point,
    /// Its direction.
    pub direction: Direction,
    /// Its full magnitude, N (not negative).
    pub magnitude: f64,
    /// Its start-up ramp.
    pub ramp: Ramp,
}

impl ExternalForce {
    /// The magnitude at time `t`, N.
    #[inline]
    pub fn magnitude_at(&self, t: f64) -> f64 {
        self.magnitude * self.ramp.factor(t)
    }

    /// The joint torques `J_p(q)^T f` at `(t, q)`, N m.
    #[inline]
    pub fn torque(&self, t: f64, q: &[f64; DOF]) -> [f64; DOF] {
        let f = self.magnitude_at(t);
        // sign is +-1, so sign * a is exact and f * (sign * a) equals (sign * f) * a
        let d = match self.direction {
            Direction::Fixed(d) => d,
            Direction::ToolAxis(sign) => model::tool_axis(q).map(|a| sign * a),
        };
        self.at_point(q, d.map(|d| f * d))
    }

    #[inline]
    fn at_point(&self, q: &[f64; DOF], f: [f64; 3]) -> [f64; DOF] {
        match self.point {
            Point::Tool => model::tool_force_torque(q, &f),
            Point::CentreOfMass(link) => {
                let mut forces = [[0.0; 3]; DOF];
                forces[link] = f;
                model::com_force_torque(q, &forces)
            }
        }
    }
}

/// A named set of external forces (a scenario's `disturbance`), summed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ForceSet {
    /// Its name in the scenario file (`none` for no force).
    pub name: String,
    /// The forces.
    pub forces: Vec<ExternalForce>,
}

impl ForceSet {
    /// No force, named `none`.
    pub fn none() -> ForceSet {
        ForceSet {
            name: "none".into(),
            forces: Vec::new(),
        }
    }

    /// The summed joint torques at `(t, q)`, N m (zero without forces).
    #[inline]
    pub fn torque(&self, t: f64, q: &[f64; DOF]) -> [f64; DOF] {
        let mut forces = self.forces.iter();
        let Some(first) = forces.next() else {
            return [0.0; DOF];
        };
        let mut tau = first.torque(t, q);
        for f in forces {
            let t = f.torque(t, q);
            for j in 0..DOF {
                tau[j] += t[j];
            }
        }
        tau
    }
}
