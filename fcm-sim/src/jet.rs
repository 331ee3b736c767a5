//! The water jet's reaction on the cannon (paper Section 4.1, Eq. 7): its magnitude over
//! time and the two ways it can enter the joint torques.
//!
//! The magnitude is `F = rho (pi D^2 / 4) v^2` (754.3 N for the paper's nozzle; the paper's
//! Eq. 6 carries an extra factor `v`), optionally ramped up from zero at start-up. It enters
//! the dynamics as `tau_ext = J(q)^T f` (Eq. 7: `M qdd + C qd + G = tau + J^T f`), with `J`
//! the linear Jacobian of the point where the force `f` (base frame) acts.

use fcm_runtime::model::{self, DOF};

/// Which force the jet exerts, and where.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceModel {
    /// No jet.
    None,
    /// The physical reaction: `f = -F a(q)` at the nozzle tip, with `a(q)` the unit nozzle
    /// axis (the jet's direction), `tau_ext = J_tip(q)^T f` ([`model::tool_force_torque`]).
    ///
    /// For the paper's geometry this torque is **zero** at every `q`: the nozzle axis is the
    /// line of link 2 itself (frame 2's `x` axis, which passes through joint 2), so the line
    /// of action of `f` passes through the pitch axis and has no moment about it; and that
    /// line lies in the vertical plane through the yaw axis `z0` (the plane of link 2 at
    /// yaw `q1`), and a force whose line of action is coplanar with an axis has no moment
    /// about it either. The reaction only loads the bearings. A nozzle offset from the joint
    /// axes (a tool point off the link line, or an axis not along it) would give torques.
    Physical,
    /// The force the paper's appendix implies: `f = (+F, 0, 0)` in the base frame, fixed in
    /// direction, applied at link 2's centre of mass (`a2 - L2/2 = 137.78` mm from joint 2),
    /// `tau_ext = Jv_2(q)^T f` ([`model::com_force_torque`]).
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
    Paper,
}

impl DisturbanceModel {
    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DisturbanceModel::None => "none",
            DisturbanceModel::Physical => "physical",
            DisturbanceModel::Paper => "paper",
        }
    }

    /// Parses a name of [`DisturbanceModel::name`].
    pub fn parse(text: &str) -> Option<DisturbanceModel> {
        match text {
            "none" => Some(DisturbanceModel::None),
            "physical" => Some(DisturbanceModel::Physical),
            "paper" => Some(DisturbanceModel::Paper),
            _ => None,
        }
    }
}

/// How the pump brings the jet to full flow.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Ramp {
    /// Full force from `t = 0` (the paper's case).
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

/// The jet: its full reaction force, ramp and disturbance model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// Full reaction force `F`, N.
    pub force: f64,
    /// Start-up ramp.
    pub ramp: Ramp,
    /// How the force enters the joints.
    pub model: DisturbanceModel,
}

impl Jet {
    /// The paper's jet ([`model::JET_REACTION_FORCE`], no ramp) under `model`.
    pub fn paper(model: DisturbanceModel) -> Jet {
        Jet {
            force: model::JET_REACTION_FORCE,
            ramp: Ramp::None,
            model,
        }
    }

    /// The force magnitude at time `t`, N.
    pub fn magnitude(&self, t: f64) -> f64 {
        self.force * self.ramp.factor(t)
    }

    /// The external joint torques `tau_ext` at `(t, q)`, N m.
    #[inline]
    pub fn torque(&self, t: f64, q: &[f64; DOF]) -> [f64; DOF] {
        match self.model {
            DisturbanceModel::None => [0.0; DOF],
            DisturbanceModel::Physical => {
                let f = self.magnitude(t);
                let a = model::tool_axis(q);
                model::tool_force_torque(q, &[-f * a[0], -f * a[1], -f * a[2]])
            }
            DisturbanceModel::Paper => {
                let mut forces = [[0.0; 3]; DOF];
                forces[DOF - 1][0] = self.magnitude(t);
                model::com_force_torque(q, &forces)
            }
        }
    }
}
