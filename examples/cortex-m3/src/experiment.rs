//! The paper's SMC experiment with the water jet (Section 5.2, Figures 15 and 16), written
//! once, generic over [`Real`], on fcm-runtime only: no `std`, no heap, no crate attributes.
//!
//! The firmware (`src/main.rs`) runs it in `f32` on the chip; `tests/firmware.rs` includes
//! this very file (`#[path]`) and runs it on the host in `f32` and `f64`, so firmware and
//! host execute the same source.
//!
//! * Trajectory: `theta1 = 0.1 sin(pi t)`, `theta2 = 0.1 cos(pi t)` rad, starting on the
//!   desired state.
//! * Controller: the paper's SMC (Eq. 12-16) on the generated `M`, `C qd + G`, compensating
//!   the known jet torque at the sample, at [`CONTROL_HZ`] with zero-order hold.
//! * Jet (the `paper` reading, `fcm_paper::jet::paper`): the force `(+F, 0, 0)` in the base
//!   frame at link 2's centre of mass, `F` = [`JET_FORCE`], i.e.
//!   `tau_ext = com_force_torque(q, [[0, 0, 0], [F, 0, 0]])`.
//!
//! The firmware cannot read the scenario file, so the experiment's numbers are constants
//! here; `tests/firmware.rs` checks them against the paper's scenario
//! (`tests/scenarios/paper.toml`, the frozen copy of models/scenarios.toml).
//! * Plant: the generated forward dynamics under `tau + tau_ext(q)`, RK4 with [`SUBSTEPS`]
//!   steps per control period.

use fcm_runtime::control::{Desired, Smc, SmcGains};
use fcm_runtime::model::{self, DOF};
use fcm_runtime::{dynamics, integrate, Real};

/// Control rate, Hz (models/scenarios.toml: `control_rate = "10 kHz"`).
pub const CONTROL_HZ: u32 = 10_000;
/// RK4 steps of the plant per control period (models/scenarios.toml: `substeps = 1`).
pub const SUBSTEPS: u32 = 1;
/// Duration of the paper's experiments, s.
pub const DURATION_S: u32 = 10;
/// Control steps of the paper's 10 s.
pub const FULL_STEPS: u32 = DURATION_S * CONTROL_HZ;

/// Sliding-surface slopes `lambda`, 1/s: the paper's scenario `[gains.smc]` (Section 5.2,
/// "lambda = [800; 800]").
pub const LAMBDA: [f64; DOF] = [800.0, 800.0];
/// Switching gains `K`, N m (Section 5.2, "K = [500; 400]").
pub const K: [f64; DOF] = [500.0, 400.0];
/// Boundary layer `phi`, rad/s (Section 5.2, "phi = 1").
pub const PHI: [f64; DOF] = [1.0, 1.0];

/// The water jet's reaction `F = rho (pi D^2 / 4) v^2`, N, for the paper's nozzle (Section
/// 4.1: `rho = 1000 kg/m^3`, `D = 7 cm`, `v = 14 m/s`; 754.3 N): the paper's scenario
/// `[jet]`, i.e. `fcm_paper::jet::reaction_force()`, to the last bit.
pub const JET_FORCE: f64 = 754.2963961269094;

/// Trajectory amplitude, rad, and angular frequency, rad/s (0.5 Hz).
pub const AMPLITUDE: f64 = 0.1;
/// `pi` rad/s.
pub const OMEGA: f64 = core::f64::consts::PI;

/// State of the plant: `[q1, q2, qd1, qd2]`.
pub type State<R> = [R; 2 * DOF];

/// The segments of one control period, for the firmware's cost probe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Desired state `q_des(t)`, `qd_des(t)`, `qdd_des(t)` (one sin/cos pair).
    Trajectory = 0,
    /// The known jet torque at the measured `q` (`com_force_torque`).
    JetTorque = 1,
    /// The SMC law on the generated model (`mass_matrix_and_bias` + Eq. 12-16).
    Smc = 2,
    /// The plant: one control period of RK4 (4 forward dynamics + 4 jet torques per substep).
    Plant = 3,
}

/// Number of [`Phase`]s.
pub const PHASES: usize = 4;

/// Called at the end of each [`Phase`] of every control period (and with `None` at the
/// start of one); the host passes `()`, which does nothing.
pub trait Probe {
    /// `phase` just ended (`None`: a control period starts).
    #[inline(always)]
    fn mark(&mut self, _phase: Option<Phase>) {}
}

impl Probe for () {}

/// What the experiment reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary<R> {
    /// Control steps run.
    pub steps: u32,
    /// `max_k |q_i(t_k) - q_des,i(t_k)|` over the samples `k = 0 ..= steps`, rad.
    pub max_abs_error: [R; DOF],
    /// `max_k |tau_i(t_k)|` over the commanded torques, N m.
    pub peak_abs_tau: [R; DOF],
    /// The state after the last step.
    pub final_state: State<R>,
    /// `false` if `M(q)` ever failed to factor (never, for a valid model).
    pub ok: bool,
}

/// The SMC gains in `R`.
#[inline(always)]
pub fn gains<R: Real>() -> SmcGains<R, DOF> {
    SmcGains {
        lambda: LAMBDA.map(R::lit),
        k: K.map(R::lit),
        phi: PHI.map(R::lit),
    }
}

/// The desired state at `t`: `q_des = A (sin wt, cos wt)` and its derivatives.
#[inline(always)]
pub fn desired<R: Real>(t: R) -> Desired<R, DOF> {
    let a = R::lit(AMPLITUDE);
    let w = R::lit(OMEGA);
    let (s, c) = (w * t).sin_cos();
    let aw = a * w;
    let aww = aw * w;
    Desired {
        q: [a * s, a * c],
        qd: [aw * c, -(aw * s)],
        qdd: [-(aww * s), -(aww * c)],
    }
}

/// The paper's jet torque at `q`: `(+F, 0, 0)` (base frame) at link 2's centre of mass.
#[inline(always)]
pub fn jet_torque<R: Real>(q: &[R; DOF]) -> [R; DOF] {
    let z = R::ZERO;
    model::com_force_torque(q, &[[z, z, z], [R::lit(JET_FORCE), z, z]])
}

/// The paper's SMC law on the exact model (scale 1), prepared once before the loop.
#[inline(always)]
pub fn law<R: Real>() -> Smc<R, DOF> {
    Smc::new(&gains(), R::ONE)
}

/// One control step at `t` on the measured state `x`: the SMC torque (paper variant,
/// compensating the known jet torque), and the desired state it tracked.
#[inline(always)]
pub fn control_step<R: Real>(
    law: &Smc<R, DOF>,
    t: R,
    x: &State<R>,
    probe: &mut impl Probe,
) -> ([R; DOF], Desired<R, DOF>) {
    let q = [x[0], x[1]];
    let qd = [x[2], x[3]];
    let des = desired(t);
    probe.mark(Some(Phase::Trajectory));
    let known_external_torque = jet_torque(&q);
    probe.mark(Some(Phase::JetTorque));
    let out = law.torque(&model::Model, &q, &qd, &des, &known_external_torque);
    probe.mark(Some(Phase::Smc));
    (out.tau, des)
}

/// The plant over one control period `dt` from `(t, x)` under the held torque `tau`;
/// clears `ok` if `M(q)` fails to factor.
#[inline(always)]
pub fn plant_step<R: Real>(t: R, x: &State<R>, tau: &[R; DOF], dt: R, ok: &mut bool) -> State<R> {
    let mut rhs = |_t: R, x: &State<R>| {
        let q = [x[0], x[1]];
        let qd = [x[2], x[3]];
        let ext = jet_torque(&q);
        let applied = [tau[0] + ext[0], tau[1] + ext[1]];
        let qdd = match dynamics::forward_dynamics(&model::Model, &q, &qd, &applied) {
            Some(qdd) => qdd,
            None => {
                *ok = false;
                [R::ZERO; DOF]
            }
        };
        [qd[0], qd[1], qdd[0], qdd[1]]
    };
    let h = dt / R::lit(f64::from(SUBSTEPS));
    let mut x = *x;
    for j in 0..SUBSTEPS {
        x = integrate::rk4_step(&mut rhs, t + R::lit(f64::from(j)) * h, &x, h);
    }
    x
}

/// The state the experiment starts in: on the desired trajectory at `t = 0`.
#[inline(always)]
pub fn initial_state<R: Real>() -> State<R> {
    let d = desired(R::ZERO);
    [d.q[0], d.q[1], d.qd[0], d.qd[1]]
}

/// Runs `steps` control periods of `1 / CONTROL_HZ` from the desired state at `t = 0`.
// `!(x <= max)` deliberately records NaN too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn run<R: Real>(steps: u32, probe: &mut impl Probe) -> Summary<R> {
    let dt = R::ONE / R::lit(f64::from(CONTROL_HZ));
    let mut x = initial_state::<R>();
    let mut max_abs_error = [R::ZERO; DOF];
    let mut peak_abs_tau = [R::ZERO; DOF];
    let mut ok = true;
    let law = law::<R>();
    let track = |x: &State<R>, des: &Desired<R, DOF>, max: &mut [R; DOF]| {
        for i in 0..DOF {
            let e = (x[i] - des.q[i]).abs();
            // `!(e <= max)` also records a NaN, so a diverged run cannot look good
            if !(e <= max[i]) {
                max[i] = e;
            }
        }
    };
    for k in 0..steps {
        let t = R::lit(f64::from(k)) * dt;
        probe.mark(None);
        let (tau, des) = control_step(&law, t, &x, probe);
        // sample k: the state the controller measured, against its desired state
        track(&x, &des, &mut max_abs_error);
        x = plant_step(t, &x, &tau, dt, &mut ok);
        probe.mark(Some(Phase::Plant));
        for i in 0..DOF {
            let a = tau[i].abs();
            if !(a <= peak_abs_tau[i]) {
                peak_abs_tau[i] = a;
            }
        }
    }
    // the last sample, k = steps
    track(
        &x,
        &desired(R::lit(f64::from(steps)) * dt),
        &mut max_abs_error,
    );
    Summary {
        steps,
        max_abs_error,
        peak_abs_tau,
        final_state: x,
        ok,
    }
}
