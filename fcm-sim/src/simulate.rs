//! The closed loop: a controller sampled with zero-order hold (or evaluated continuously)
//! on a plant integrated by RK4 or Dormand-Prince, under an external torque.
//!
//! [`simulate`] is generic over a small [`Plant`], [`Controller`] and [`Disturbance`], so
//! the same loop that runs the cannon also runs linear plants whose response is known in
//! closed form (the tests do that). [`RigidBodyPlant`] is the generated model,
//! [`PdController`] and [`SmcController`] the paper's controllers on it, and a [`ForceSet`]
//! of external forces the disturbance.

use core::ops::ControlFlow;

use fcm_runtime::control::{self, Desired, PdGains, SmcGains, SmcModel};
use fcm_runtime::model::DOF;
use fcm_runtime::{dynamics, Dynamics};

use super::force::ForceSet;
use super::integrate::{self, Dopri5Options, Dopri5Stats, IntegrateError};

/// Joint-space dynamics `qdd = f(q, qd, tau)`, `tau` including external torques.
pub trait Plant<const N: usize> {
    /// Accelerations; `None` if they are undefined (e.g. a singular mass matrix).
    fn acceleration(&self, q: &[f64; N], qd: &[f64; N], tau: &[f64; N]) -> Option<[f64; N]>;

    /// Accelerations under the commanded torque `tau` (from the controller) and the external
    /// torque `tau_ext`, apart: a plant with actuators passes only the first through them.
    /// By default [`Plant::acceleration`] of their sum.
    fn driven_acceleration(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        tau: &[f64; N],
        tau_ext: &[f64; N],
    ) -> Option<[f64; N]> {
        let total: [f64; N] = core::array::from_fn(|j| tau[j] + tau_ext[j]);
        self.acceleration(q, qd, &total)
    }

    /// Called at each control sample with the state, the commanded torque held until the
    /// next and the external torque: a plant with actuators sets their torques here (a
    /// motor's, held over the period), and may change the state. Nothing by default.
    fn sample(&self, _x: &mut [[f64; N]; 2], _tau: &[f64; N], _tau_ext: &[f64; N]) {}

    /// What the plant's actuators give at the last [`Plant::sample`] (motor torques, and
    /// which joints their gears hold against the load), if it models them; recorded with
    /// the run.
    fn actuator(&self) -> Option<([f64; N], [bool; N])> {
        None
    }
}

/// A desired joint state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setpoint<const N: usize> {
    /// Positions.
    pub q: [f64; N],
    /// Velocities.
    pub qd: [f64; N],
    /// Accelerations.
    pub qdd: [f64; N],
}

/// What a controller commands at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<const N: usize> {
    /// Joint torques.
    pub tau: [f64; N],
    /// The sliding variable, for sliding-mode controllers.
    pub s: Option<[f64; N]>,
}

/// A joint controller.
pub trait Controller<const N: usize> {
    /// The command at state `(q, qd)` for the setpoint `des`; `tau_ext` is the true external
    /// torque at this instant (a controller that claims to know the disturbance may use it).
    fn command(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        des: &Setpoint<N>,
        tau_ext: &[f64; N],
    ) -> Command<N>;
}

/// An external joint torque `tau_ext(t, q)`: a function of `t` and `q` alone (the loop
/// evaluates it once where the sample and the solver's first stage meet).
pub trait Disturbance<const N: usize> {
    /// The torque, N m.
    fn torque(&self, t: f64, q: &[f64; N]) -> [f64; N];
}

/// No external torque.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoDisturbance;

impl<const N: usize> Disturbance<N> for NoDisturbance {
    fn torque(&self, _t: f64, _q: &[f64; N]) -> [f64; N] {
        [0.0; N]
    }
}

/// The solver of the plant between control samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Classical RK4 with this many equal steps per control period.
    Rk4 {
        /// Steps per control period (at least 1).
        substeps: u32,
    },
    /// Adaptive Dormand-Prince 5(4), restarted at each control sample (the held torque
    /// jumps there, so the solution is only smooth between samples).
    Dopri5(Dopri5Options),
}

impl Integrator {
    /// `rk4` or `dopri5`.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Rk4 { .. } => "rk4",
            Integrator::Dopri5(_) => "dopri5",
        }
    }
}

/// How the controller is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sampling {
    /// Sampled at this rate (Hz), the torque held constant in between.
    ZeroOrderHold(f64),
    /// Evaluated at every evaluation of the plant's right-hand side: the continuous-time
    /// controller of the paper's Simulink model. Rows are still recorded at this rate (Hz).
    Continuous(f64),
}

impl Sampling {
    /// The sample (or record) rate, Hz.
    pub fn rate(&self) -> f64 {
        match *self {
            Sampling::ZeroOrderHold(r) | Sampling::Continuous(r) => r,
        }
    }
}

/// Settings of one run of [`simulate`].
#[derive(Clone, Debug, PartialEq)]
pub struct Settings<const N: usize> {
    /// Simulated time, s.
    pub duration: f64,
    /// Controller sampling.
    pub sampling: Sampling,
    /// The plant's solver.
    pub integrator: Integrator,
    /// Clamp each commanded torque to `[-limit, limit]`, N m.
    pub torque_limit: Option<[f64; N]>,
    /// Keep each joint in `[min, max]`: at every sample a joint outside is put back on the
    /// limit and its velocity zeroed (an inelastic end stop).
    pub joint_limits: Option<[[f64; 2]; N]>,
    /// The state `[q, qd]` at `t = 0`; `None`: the desired state (the paper's case).
    pub initial_state: Option<[[f64; N]; 2]>,
    /// Record every `record_every`-th sample (`k = 0, N, 2N, ...`; 0 is taken as 1); the
    /// [`Run::metrics`] still cover every sample. `fcm simulate` records at its output rate.
    pub record_every: usize,
    /// Keep at most this many recorded samples in [`Run`] (0: all; an odd number is taken as
    /// the even one below, and at least 2): once it holds this many,
    /// every other one is dropped and from then on only every other one kept
    /// ([`Run::kept_every`] doubles), so that memory stays bounded however long the run.
    /// Every recorded sample still reaches [`simulate_into`]'s sink.
    pub keep_at_most: usize,
}

/// One recorded sample, as [`simulate_into`] hands it to its sink.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const N: usize> {
    /// Time, s.
    pub t: f64,
    /// Positions.
    pub q: [f64; N],
    /// Desired positions.
    pub q_des: [f64; N],
    /// Velocities.
    pub qd: [f64; N],
    /// The commanded torque, held until the next sample.
    pub tau: [f64; N],
    /// The external torque at the sample.
    pub tau_ext: [f64; N],
    /// A sliding-mode controller's sliding variable.
    pub s: Option<[f64; N]>,
}

/// Figures of one joint over every sample of a run, recorded or not (accumulated in sample
/// order, so they equal what the full trace gives to the last bit).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointMetrics {
    /// Largest `|q_des - q|`, rad.
    pub max_abs_error: f64,
    /// Sum over the samples of `((q_des - q) in degrees)^2`, for the RMS error.
    pub sum_sq_error_deg: f64,
    /// Sum over the samples of `(q_des - q)^2`, rad^2.
    pub sum_sq_error: f64,
    /// Largest `|tau|` commanded, N m.
    pub peak_abs_torque: f64,
    /// Largest `|tau_ext|`, N m.
    pub peak_abs_external_torque: f64,
    /// Largest `|s|` of a sliding-mode controller's sliding variable (0 for others).
    pub max_abs_s: f64,
    /// Samples counted.
    pub samples: u64,
}

/// The recorded samples of one run that it kept (all of them unless
/// [`Settings::keep_at_most`] bounds them: then every [`Run::kept_every`]-th).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Run<const N: usize> {
    /// Of how many recorded samples one is kept (1: all, also 0 in [`Run::default`]; a
    /// power of 2). The last recorded sample is among the kept ones only if it is on their
    /// grid.
    pub kept_every: u64,
    /// Times, s.
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<[f64; N]>,
    /// Desired positions.
    pub q_des: Vec<[f64; N]>,
    /// Velocities.
    pub qd: Vec<[f64; N]>,
    /// Commanded torques (held until the next sample).
    pub tau: Vec<[f64; N]>,
    /// External torques at the sample.
    pub tau_ext: Vec<[f64; N]>,
    /// Sliding variables (empty unless the controller reports them).
    pub s: Vec<[f64; N]>,
    /// The actuators' torques (motor side) where the plant models them (empty otherwise).
    pub actuator: Vec<[f64; N]>,
    /// Where the plant models actuators: which joints their gears hold against the load.
    pub held: Vec<[bool; N]>,
    /// Solver counters (Dormand-Prince only).
    pub stats: Dopri5Stats,
    /// Per joint, over every sample (also those not recorded).
    pub metrics: Vec<JointMetrics>,
}

/// Why a simulation stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// The plant's accelerations were undefined.
    Dynamics(f64),
    /// The solver failed.
    Integrate(IntegrateError),
    /// The state diverged.
    Diverged(f64),
    /// Bad settings.
    Settings(String),
    /// The sink of [`simulate_into`] stopped the run at this time (e.g. its file could not
    /// be written).
    Stopped(f64),
}

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimError::Dynamics(t) => write!(
                f,
                "the plant's dynamics are undefined at t = {t} s (singular mass matrix or non-finite state)"
            ),
            SimError::Integrate(e) => e.fmt(f),
            SimError::Diverged(t) => write!(
                f,
                "the state is not finite at t = {t} s (is the closed loop unstable at this control rate?)"
            ),
            SimError::Settings(m) => f.write_str(m),
            SimError::Stopped(t) => write!(f, "the run was stopped at t = {t} s"),
        }
    }
}

impl std::error::Error for SimError {}

impl From<IntegrateError> for SimError {
    fn from(e: IntegrateError) -> Self {
        SimError::Integrate(e)
    }
}

impl<const N: usize> Run<N> {
    /// Keeps every other kept sample (the first, the third, ...) and from then on every
    /// other one: the kept samples stay on a regular grid of twice the spacing.
    fn decimate(&mut self) {
        fn keep_even<T>(v: &mut Vec<T>) {
            let mut i = 0;
            v.retain(|_| {
                i += 1;
                i % 2 == 1
            });
        }
        keep_even(&mut self.t);
        keep_even(&mut self.q);
        keep_even(&mut self.q_des);
        keep_even(&mut self.qd);
        keep_even(&mut self.tau);
        keep_even(&mut self.tau_ext);
        keep_even(&mut self.s);
        keep_even(&mut self.actuator);
        keep_even(&mut self.held);
        self.kept_every *= 2;
    }
}

fn clamp_torque<const N: usize>(tau: &mut [f64; N], limit: &Option<[f64; N]>) {
    if let Some(l) = limit {
        for (t, l) in tau.iter_mut().zip(l) {
            *t = t.clamp(-*l, *l);
        }
    }
}

/// Runs the closed loop from the desired state (or `settings.initial_state`) at `t = 0` for `settings.duration`.
///
/// Row `k` is taken at `t_k = k / rate`: the state, the setpoint, the torque commanded from
/// that state (and held over `[t_k, t_k+1)`), the external torque at that state. The plant
/// sees `tau_held + tau_ext(t, q)`, the disturbance evaluated continuously. `progress` is
/// called with the number of samples done, every 1024 samples and at the end.
pub fn simulate<const N: usize, P, C, D, T>(
    plant: &P,
    controller: &C,
    disturbance: &D,
    trajectory: T,
    settings: &Settings<N>,
    progress: impl FnMut(u64),
) -> Result<Run<N>, SimError>
where
    P: Plant<N>,
    C: Controller<N>,
    D: Disturbance<N>,
    T: Fn(f64) -> Setpoint<N>,
{
    simulate_into(
        plant,
        controller,
        disturbance,
        trajectory,
        settings,
        progress,
        |_| ControlFlow::Continue(()),
    )
}

/// [`simulate`], handing every recorded sample to `sink` as it is taken (e.g. to stream
/// it to a file), whether or not the [`Run`] keeps it. A sink that returns
/// `ControlFlow::Break` stops the run: [`SimError::Stopped`].
pub fn simulate_into<const N: usize, P, C, D, T>(
    plant: &P,
    controller: &C,
    disturbance: &D,
    trajectory: T,
    settings: &Settings<N>,
    mut progress: impl FnMut(u64),
    mut sink: impl FnMut(&Sample<N>) -> ControlFlow<()>,
) -> Result<Run<N>, SimError>
where
    P: Plant<N>,
    C: Controller<N>,
    D: Disturbance<N>,
    T: Fn(f64) -> Setpoint<N>,
{
    let rate = settings.sampling.rate();
    if !(rate > 0.0 && rate.is_finite()) {
        return Err(SimError::Settings(format!(
            "control rate must be positive, got {rate} Hz"
        )));
    }
    if !(settings.duration >= 0.0 && settings.duration.is_finite()) {
        return Err(SimError::Settings(format!(
            "duration must be non-negative, got {} s",
            settings.duration
        )));
    }
    let n = (settings.duration * rate).round() as u64;
    let every = settings.record_every.max(1) as u64;
    // even, so that the sample being kept when the run decimates is on the new grid
    let keep_at_most = match settings.keep_at_most {
        0 => usize::MAX,
        k => (k & !1).max(2),
    };
    let cap = ((n / every) as usize).saturating_add(1).min(keep_at_most);
    let mut run = Run {
        kept_every: 1,
        t: Vec::with_capacity(cap),
        q: Vec::with_capacity(cap),
        q_des: Vec::with_capacity(cap),
        qd: Vec::with_capacity(cap),
        tau: Vec::with_capacity(cap),
        tau_ext: Vec::with_capacity(cap),
        s: Vec::new(),
        actuator: Vec::new(),
        held: Vec::new(),
        stats: Dopri5Stats::default(),
        metrics: vec![JointMetrics::default(); N],
    };
    let start = trajectory(0.0);
    let mut x: [[f64; N]; 2] = settings.initial_state.unwrap_or([start.q, start.qd]);
    let continuous = matches!(settings.sampling, Sampling::Continuous(_));
    let mut h_next = 0.0;
    // countdowns to the next recorded and the next kept sample (no division per sample)
    let (mut to_record, mut to_keep) = (0u64, 0u64);
    for k in 0..=n {
        let t = k as f64 / rate;
        if let Some(limits) = &settings.joint_limits {
            for j in 0..N {
                let [lo, hi] = limits[j];
                if x[0][j] < lo || x[0][j] > hi {
                    x[0][j] = x[0][j].clamp(lo, hi);
                    x[1][j] = 0.0;
                }
            }
        }
        let des = trajectory(t);
        let tau_ext = disturbance.torque(t, &x[0]);
        let q_ext = x[0];
        let cmd = controller.command(&x[0], &x[1], &des, &tau_ext);
        let mut tau = cmd.tau;
        clamp_torque(&mut tau, &settings.torque_limit);
        plant.sample(&mut x, &tau, &tau_ext);
        for (j, m) in run.metrics.iter_mut().enumerate() {
            let e = des.q[j] - x[0][j];
            let e_deg = e.to_degrees();
            m.max_abs_error = m.max_abs_error.max(e.abs());
            m.sum_sq_error += e * e;
            m.sum_sq_error_deg += e_deg * e_deg;
            m.peak_abs_torque = m.peak_abs_torque.max(tau[j].abs());
            m.peak_abs_external_torque = m.peak_abs_external_torque.max(tau_ext[j].abs());
            if let Some(s) = &cmd.s {
                m.max_abs_s = m.max_abs_s.max(s[j].abs());
            }
            m.samples += 1;
        }
        if to_record == 0 {
            to_record = every;
            let sample = Sample {
                t,
                q: x[0],
                q_des: des.q,
                qd: x[1],
                tau,
                tau_ext,
                s: cmd.s,
            };
            if sink(&sample).is_break() {
                return Err(SimError::Stopped(t));
            }
            if to_keep == 0 {
                if run.t.len() == keep_at_most {
                    run.decimate();
                }
                to_keep = run.kept_every;
                run.t.push(t);
                run.q.push(x[0]);
                run.q_des.push(des.q);
                run.qd.push(x[1]);
                run.tau.push(tau);
                run.tau_ext.push(tau_ext);
                if let Some(s) = cmd.s {
                    run.s.push(s);
                }
                if let Some((torque, held)) = plant.actuator() {
                    run.actuator.push(torque);
                    run.held.push(held);
                }
            }
            to_keep -= 1;
        }
        to_record -= 1;
        if k % 1024 == 1023 {
            progress(k + 1);
        }
        if k == n {
            break;
        }
        let t1 = (k + 1) as f64 / rate;
        let mut rhs = ClosedLoop {
            plant,
            controller,
            disturbance,
            trajectory: &trajectory,
            settings,
            continuous,
            tau,
            at_sample: (t, q_ext, tau_ext),
            failed: false,
        };
        x = match settings.integrator {
            Integrator::Rk4 { substeps } => integrate::rk4(&mut rhs, t, x, t1, substeps),
            Integrator::Dopri5(o) => {
                integrate::dopri5(&mut rhs, t, x, t1, &o, &mut h_next, &mut run.stats)?
            }
        };
        if rhs.failed {
            return Err(SimError::Dynamics(t));
        }
        if !x.as_flattened().iter().all(|v| v.is_finite()) {
            return Err(SimError::Diverged(t1));
        }
    }
    progress(n + 1);
    Ok(run)
}

/// The closed loop's `x' = f(t, x)` between two samples, as a named type whose `eval` is
/// `inline(always)` (a closure cannot be): the integrator's stages are then one straight
/// run of code, without the state's round trip through memory at every call.
struct ClosedLoop<'a, const N: usize, P, C, D, T> {
    plant: &'a P,
    controller: &'a C,
    disturbance: &'a D,
    trajectory: &'a T,
    settings: &'a Settings<N>,
    continuous: bool,
    /// The torque held over the period (zero-order hold).
    tau: [f64; N],
    /// `(t, q, tau_ext(t, q))` of the sample: the solver's first stage is at the same time
    /// and, unless the plant's `sample` moved it, the same `q`.
    at_sample: (f64, [f64; N], [f64; N]),
    /// Set once the plant's accelerations were undefined.
    failed: bool,
}

impl<const N: usize, P, C, D, T> integrate::RightHandSide<f64, [[f64; N]; 2]>
    for ClosedLoop<'_, N, P, C, D, T>
where
    P: Plant<N>,
    C: Controller<N>,
    D: Disturbance<N>,
    T: Fn(f64) -> Setpoint<N>,
{
    #[inline(always)]
    fn eval(&mut self, ts: f64, xs: &[[f64; N]; 2]) -> [[f64; N]; 2] {
        let (t0, q0, ext0) = &self.at_sample;
        let ext = if ts.to_bits() == t0.to_bits()
            && xs[0]
                .iter()
                .zip(q0)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        {
            *ext0
        } else {
            self.disturbance.torque(ts, &xs[0])
        };
        let u = if self.continuous {
            let mut u = self
                .controller
                .command(&xs[0], &xs[1], &(self.trajectory)(ts), &ext)
                .tau;
            clamp_torque(&mut u, &self.settings.torque_limit);
            u
        } else {
            self.tau
        };
        match self.plant.driven_acceleration(&xs[0], &xs[1], &u, &ext) {
            Some(a) => [xs[1], a],
            None => {
                self.failed = true;
                [[f64::NAN; N]; 2]
            }
        }
    }
}

/// A generated model ([`Dynamics`]) as a plant: the forward dynamics of its rigid-body
/// equations.
#[derive(Clone, Copy, Debug, Default)]
pub struct RigidBodyPlant<D>(pub D);

impl<const N: usize, D: Dynamics<N>> Plant<N> for RigidBodyPlant<D> {
    #[inline]
    fn acceleration(&self, q: &[f64; N], qd: &[f64; N], tau: &[f64; N]) -> Option<[f64; N]> {
        dynamics::forward_dynamics(&self.0, q, qd, tau)
    }
}

/// PD control (paper Eq. 11).
#[derive(Clone, Copy, Debug)]
pub struct PdController<const N: usize>(pub PdGains<f64, N>);

impl<const N: usize> Controller<N> for PdController<N> {
    #[inline]
    fn command(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        des: &Setpoint<N>,
        _tau_ext: &[f64; N],
    ) -> Command<N> {
        Command {
            tau: control::pd(&self.0, q, qd, &des.q, &des.qd),
            s: None,
        }
    }
}

/// Sliding-mode control (paper Eq. 12-16) on the nominal model `D`.
#[derive(Clone, Copy, Debug)]
pub struct SmcController<D, const N: usize> {
    /// The controller's model.
    pub model: D,
    /// `lambda`, `K`, `phi`.
    pub gains: SmcGains<f64, N>,
    /// Factor on the nominal masses and inertias (1: the true model).
    pub nominal_scale: f64,
    /// `true`: the paper's variant, which compensates the true external torque at the sample
    /// (`- J^T F` of Eq. 15); `false`: the robust variant, which knows nothing of the jet.
    pub knows_disturbance: bool,
}

impl<const N: usize, D: Dynamics<N>> Controller<N> for SmcController<D, N> {
    #[inline]
    fn command(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        des: &Setpoint<N>,
        tau_ext: &[f64; N],
    ) -> Command<N> {
        // Eq. 7 puts the jet on the right-hand side (tau + J^T F), so cancelling it is
        // tau = ... - J^T F: the runtime's law subtracts `known_external_torque`.
        let nominal = SmcModel {
            scale: self.nominal_scale,
            known_external_torque: if self.knows_disturbance {
                *tau_ext
            } else {
                [0.0; N]
            },
        };
        let desired = Desired {
            q: des.q,
            qd: des.qd,
            qdd: des.qdd,
        };
        let out = control::smc(&self.model, &self.gains, &nominal, q, qd, &desired);
        Command {
            tau: out.tau,
            s: Some(out.s),
        }
    }
}

/// External forces as the disturbance: their summed joint torques.
impl Disturbance<DOF> for ForceSet {
    #[inline]
    fn torque(&self, t: f64, q: &[f64; DOF]) -> [f64; DOF] {
        ForceSet::torque(self, t, q)
    }
}
