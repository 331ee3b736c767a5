//! Scenario files: the experiments `fcm simulate` runs (`models/scenarios.toml`).
//!
//! A scenario file describes experiments on a robot; the robot itself is the model file an
//! experiment names (`model`), which describes the robot only. Besides the experiments it
//! holds what they share: the controller gains, the fluid jet and the named sets of external
//! forces (disturbances) the experiments pick by name:
//!
//! | table                      | fields                                             |
//! |----------------------------|----------------------------------------------------|
//! | `[gains.pd]`               | `kp`, `kd`: one number per joint, not negative (PD, `tau = Kp e + Kd de`) |
//! | `[gains.smc]`              | `lambda` (positive), `k` (not negative), `phi` (positive): one number per joint (sliding mode, also `smc_robust`) |
//! | `[jet]`                    | `density` (e.g. `"1000 kg/m^3"`), `nozzle_diameter` (`"7 cm"`), `exit_velocity` (`"14 m/s"`): a fluid jet leaving the tool, whose reaction is [`momentum_flux`] |
//! | `[[disturbance.<name>]]`   | one table per force of the disturbance `<name>`, see below |
//! | `[defaults]`               | experiment fields for every experiment              |
//! | `[[experiment]]`           | one experiment                                      |
//!
//! A force of a disturbance (see [`crate::force`]) has:
//!
//! | field       | values                                                               |
//! |-------------|----------------------------------------------------------------------|
//! | `point`     | `"tool"` (the model's tool point) or `"com"` (a link's centre of mass) |
//! | `link`      | with `point = "com"`: the link, 1-based as in the model file's `[tool]` |
//! | `direction` | a unit vector in the base frame, e.g. `[1, 0, 0]`, or `"tool_axis"` / `"-tool_axis"` (turns with the robot) |
//! | `magnitude` | a force, e.g. `"754.3 N"`, or `"jet"`: the reaction of the `[jet]` table |
//!
//! An experiment's `disturbance` names one of these sets (or `"none"`); `jet_ramp` and
//! `jet_ramp_time` give every force of the set a start-up ramp. The paper's two readings
//! of its jet (`physical` and `paper`) are written this way in `models/scenarios.toml`;
//! `fcm_paper::jet` defines them in code, and the tests check the two agree.
//!
//! The experiments: an optional `[defaults]` table and one `[[experiment]]` table per
//! experiment, with the same fields (all optional except an experiment's `name`). A field
//! not given takes the `[defaults]` value, else the built-in default below (the paper's
//! Section 5 set-up); command-line options override both.
//!
//! | field           | values                                   | default            |
//! |-----------------|------------------------------------------|--------------------|
//! | `name`          | identifier, names the CSV                | (required)         |
//! | `model`         | model file, relative to the scenario file| `"fcm.toml"`       |
//! | `controller`    | `"pd"`, `"smc"`, `"smc_robust"` (gains from `[gains.pd]`, `[gains.smc]`) | `"pd"` |
//! | `nominal_scale` | factor on masses and inertias (SMC)      | `1` (`smc`), `0.8` (`smc_robust`) |
//! | `disturbance`   | `"none"` or a `[[disturbance.<name>]]` of the file | `"none"`   |
//! | `jet_ramp`      | `"none"`, `"linear"`, `"smoothstep"`: the disturbance's start-up | `"none"` |
//! | `jet_ramp_time` | time, e.g. `"0.5 s"`                     | `"0.5 s"`          |
//! | `duration`      | time                                     | `"10 s"`           |
//! | `control_rate`  | rate, e.g. `"10 kHz"`                    | `"10 kHz"`         |
//! | `control`       | `"zero_order_hold"`, `"continuous"`      | `"zero_order_hold"`|
//! | `integrator`    | `"rk4"`, `"dopri5"`                      | `"rk4"`            |
//! | `substeps`      | RK4 steps per control period             | `1`                |
//! | `rtol`, `atol`  | Dormand-Prince tolerances                | `1e-10`, `1e-12`   |
//! | `max_step`      | Dormand-Prince largest step, time        | none               |
//! | `torque_limit`  | per joint, e.g. `["50 N m", "50 N m"]`   | none               |
//! | `joint_limits`  | `true`: enforce the model's joint limits | `false`            |
//! | `trajectory`    | per joint `{ amplitude, frequency, phase, offset, terms }` | paper Section 5 |
//! | `slew`          | instead of a trajectory, for revolute joints: `{ from = [angles], to = [angles], start = "0 s", time = "3 s" }`, a rest-to-rest minimum-jerk move within the joint limits and the run, at least one control period long, held before and after (`fcm aim -o` writes one) | none |
//! | `drives`        | a drive-train file (relative to this file), or `"none"`: the motors' side of the run ([`crate::drive`]) | `"none"` |
//! | `plant`         | `"links"`: the commanded torques act on the links (the paper's plant); `"drives"`: through the drive trains, in the loop ([`crate::drive::DrivenPlant`]) | `"links"` |
//! | `output_rate`   | rate of the recorded samples (CSV rows, figures) | every sample |
//! | `output_every`  | record every N-th control sample instead | `1`              |
//! | `max_samples`   | the most samples one experiment records (CSV rows) | [`MAX_SAMPLES`] |
//! | `max_steps`     | the most integration steps it takes      | [`MAX_STEPS`]      |
//!
//! Every value is checked before anything runs, and every error names the file, line,
//! column and field (or the command-line option): gains that are not one finite number per
//! joint of the model or have the wrong sign, a jet of zero density or diameter, a force
//! direction that is not a unit vector or a link the model does not have, an experiment
//! whose controller has no gains or whose disturbance is not defined, a duration shorter
//! than one control period, a negative ramp time, a non-positive torque limit, a trajectory frequency at or
//! above half the control rate, a Dormand-Prince `rtol` below [`MIN_RTOL`], and runs that
//! would record more than `max_samples` samples or take more than `max_steps` steps are
//! refused, saying how to raise the limit.
//!
//! The trajectory of joint `j` is `offset + amplitude sin(2 pi frequency t + phase)`; the
//! paper's `theta1 = 0.1 sin(pi t)`, `theta2 = 0.1 cos(pi t)` is amplitude `"0.1 rad"`,
//! frequency `"0.5 Hz"`, phases `"0 deg"` and `"90 deg"`. `terms`, an array of
//! `{ amplitude, frequency, phase }`, adds more sinusoids to the joint's motion: a finite
//! Fourier series (`fcm excite` writes its excitation trajectories so).
//!
//! **Why 10 kHz.** The paper's Simulink model is continuous and states no rate. The fastest
//! closed-loop dynamics it implies set the slowest sampling that resolves them: PD with
//! `Kp = 90000`, `Kd = 600` on the pitch joint (`M22 = 0.0921 kg m^2`) has poles at
//! `(-Kd +- sqrt(Kd^2 - 4 M22 Kp)) / (2 M22)` = -154 and -6370 rad/s; SMC's boundary layer
//! gives `s` the rate `K2 / (phi M22)` = 4300 1/s, and its surface `lambda = 800` 1/s. At
//! 10 kHz the fastest of these moves `6370 * 0.1 ms = 0.64` of a time constant per sample,
//! below the zero-order-hold stability limit (`Kd T / M22 < 2`, i.e. 3.3 kHz) with margin,
//! and the results agree with 20 kHz and with the continuous controller
//! (`tests/simulator.rs` checks this).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use fcm_model::render_error;
use fcm_model::{ModelError, MAX_FILE_BYTES};

use fcm_model::{parse_quantity, Dimension};
use fcm_runtime::control::{PdGains, SmcGains};
use fcm_runtime::model::{self, DOF};

use super::force::{momentum_flux, Direction, ExternalForce, ForceSet, Point, Ramp};
use super::integrate::Dopri5Options;
use super::simulate::{
    self, Integrator, PdController, RigidBodyPlant, Sampling, Settings, SmcController,
};
use super::trace::{Rows, Trace};

/// The controller of an experiment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ControllerKind {
    /// PD, paper Eq. 11.
    #[default]
    Pd,
    /// Sliding mode, paper Eq. 12-16, compensating the known jet torque.
    Smc,
    /// Sliding mode that knows nothing of the jet, on a mismatched nominal model.
    SmcRobust,
}

impl ControllerKind {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Pd => "pd",
            ControllerKind::Smc => "smc",
            ControllerKind::SmcRobust => "smc_robust",
        }
    }

    /// Whether it is a sliding-mode controller.
    pub fn is_smc(self) -> bool {
        matches!(self, ControllerKind::Smc | ControllerKind::SmcRobust)
    }

    /// Parses a name of [`ControllerKind::name`].
    pub fn parse(text: &str) -> Option<ControllerKind> {
        match text {
            "pd" => Some(ControllerKind::Pd),
            "smc" => Some(ControllerKind::Smc),
            "smc_robust" => Some(ControllerKind::SmcRobust),
            _ => None,
        }
    }
}

/// One joint's desired motion, `offset + amplitude sin(omega t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// rad (m for prismatic joints).
    pub amplitude: f64,
    /// Angular frequency `omega = 2 pi f`, rad/s.
    pub omega: f64,
    /// rad.
    pub phase: f64,
    /// rad.
    pub offset: f64,
}

impl Sinusoid {
    /// `(q, qd, qdd)` at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let (s, c) = (self.omega * t + self.phase).sin_cos();
        let a = self.amplitude;
        (
            self.offset + a * s,
            a * self.omega * c,
            -a * self.omega * self.omega * s,
        )
    }
}

/// One joint's desired motion: the sum of its sinusoids (one for the paper's trajectory,
/// a finite Fourier series for an excitation).
#[derive(Clone, Debug, PartialEq)]
pub struct Motion(pub Vec<Sinusoid>);

impl Motion {
    /// `(q, qd, qdd)` at `t`: the sums over the sinusoids, in order.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        self.0.iter().fold((0.0, 0.0, 0.0), |(q, qd, qdd), s| {
            let (a, b, c) = s.eval(t);
            (q + a, qd + b, qdd + c)
        })
    }
}

/// The paper's Section 5 trajectory: `theta1 = 0.1 sin(pi t)`, `theta2 = 0.1 cos(pi t)`.
pub fn paper_trajectory() -> [Motion; DOF] {
    let pi = core::f64::consts::PI;
    core::array::from_fn(|j| {
        Motion(vec![Sinusoid {
            amplitude: 0.1,
            omega: pi,
            phase: if j == 1 { pi / 2.0 } else { 0.0 },
            offset: 0.0,
        }])
    })
}

/// Whether `traj` is the paper's ([`paper_trajectory`]) to round-off (`"90 deg"` is
/// `pi / 2` only to the last bit).
pub fn is_paper_trajectory(traj: &[Motion]) -> bool {
    let paper = paper_trajectory();
    traj.len() == paper.len()
        && traj.iter().zip(&paper).all(|(a, b)| {
            a.0.len() == b.0.len()
                && a.0.iter().zip(&b.0).all(|(x, y)| {
                    [
                        (x.amplitude, y.amplitude),
                        (x.omega, y.omega),
                        (x.phase, y.phase),
                        (x.offset, y.offset),
                    ]
                    .iter()
                    .all(|(u, v)| (u - v).abs() <= 1e-12)
                })
        })
}

/// The setpoint of a per-joint trajectory at `t`.
pub fn setpoint<const N: usize>(traj: &[Motion; N], t: f64) -> simulate::Setpoint<N> {
    let mut sp = simulate::Setpoint {
        q: [0.0; N],
        qd: [0.0; N],
        qdd: [0.0; N],
    };
    for (j, s) in traj.iter().enumerate() {
        (sp.q[j], sp.qd[j], sp.qdd[j]) = s.eval(t);
    }
    sp
}

/// A resolved experiment, ready to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name (CSV file stem).
    pub name: String,
    /// The model file it names (checked to have the compiled-in dynamics).
    pub model_path: PathBuf,
    /// Controller.
    pub controller: ControllerKind,
    /// SMC's factor on the nominal masses and inertias.
    pub nominal_scale: f64,
    /// PD gains of the scenario file (`[gains.pd]`).
    pub pd: Option<PdGains<f64, DOF>>,
    /// SMC parameters of the scenario file (`[gains.smc]`).
    pub smc: Option<SmcGains<f64, DOF>>,
    /// The external forces (named `none` and empty without a disturbance).
    pub disturbance: ForceSet,
    /// Loop settings.
    pub settings: Settings<DOF>,
    /// Desired trajectory.
    pub trajectory: [Motion; DOF],
    /// The drive trains of a drive-train file (`drives`), for the motors' side of the run
    /// ([`crate::drive`]); `None` without one.
    pub drives: Option<Vec<fcm_model::Drive>>,
    /// `plant = "drives"`: the links are driven through [`Scenario::drives`] in the loop
    /// ([`crate::drive::DrivenPlant`]) instead of by the commanded joint torques.
    pub drive_loop: bool,
    /// A rest-to-rest move that replaces [`Scenario::trajectory`] (`slew`), if any.
    pub slew: Option<Slew>,
    /// The file's `[jet]`, if any.
    pub jet: Option<Jet>,
    /// The indices of [`Scenario::disturbance`]'s forces whose magnitude is the jet's
    /// reaction (`magnitude = "jet"`).
    pub jet_forces: Vec<usize>,
}

impl Scenario {
    /// Runs the experiment; `progress` gets the samples done.
    pub fn run(&self, progress: impl FnMut(u64)) -> Result<Trace, simulate::SimError> {
        self.run_into(progress, &mut |_| std::ops::ControlFlow::Continue(()))
    }

    /// [`Scenario::run`], handing every recorded sample to `sink` as it is taken
    /// ([`Scenario::run_on_into`]).
    pub fn run_into(
        &self,
        progress: impl FnMut(u64),
        sink: &mut dyn FnMut(&simulate::Sample<DOF>) -> std::ops::ControlFlow<()>,
    ) -> Result<Trace, simulate::SimError> {
        match (&self.drives, self.drive_loop) {
            (Some(drives), true) => {
                let joints: [crate::drive::JointDrive; DOF] =
                    core::array::from_fn(|j| crate::drive::JointDrive::new(&drives[j]));
                self.run_on_into(
                    &crate::drive::DrivenPlant::new(model::Model, joints),
                    progress,
                    sink,
                )
            }
            _ => self.run_on_into(&RigidBodyPlant(model::Model), progress, sink),
        }
    }

    /// [`Scenario::run`] on another plant (e.g. a
    /// [`ParametricPlant`](crate::parametric::ParametricPlant) with other parameters); the
    /// controller's model stays the generated one.
    pub fn run_on(
        &self,
        plant: &impl simulate::Plant<DOF>,
        progress: impl FnMut(u64),
    ) -> Result<Trace, simulate::SimError> {
        self.run_on_into(
            plant,
            progress,
            &mut |_| std::ops::ControlFlow::Continue(()),
        )
    }

    /// [`Scenario::run_on`], handing every recorded sample to `sink` as it is taken (a
    /// streamed CSV: [`crate::csv::push_sample`]); the trace keeps at most
    /// `settings.keep_at_most` of them.
    pub fn run_on_into(
        &self,
        plant: &impl simulate::Plant<DOF>,
        progress: impl FnMut(u64),
        sink: &mut dyn FnMut(&simulate::Sample<DOF>) -> std::ops::ControlFlow<()>,
    ) -> Result<Trace, simulate::SimError> {
        let traj = &self.trajectory;
        let slew = self.slew;
        let trajectory = move |t: f64| match &slew {
            Some(s) => s.setpoint(t),
            None => setpoint(traj, t),
        };
        let disturbance = &self.disturbance;
        let run = match self.controller {
            ControllerKind::Pd => {
                let gains = self.pd.ok_or_else(|| missing(&self.name, "pd"))?;
                simulate::simulate_into(
                    plant,
                    &PdController(gains),
                    disturbance,
                    trajectory,
                    &self.settings,
                    progress,
                    sink,
                )?
            }
            ControllerKind::Smc | ControllerKind::SmcRobust => {
                let gains = self.smc.ok_or_else(|| missing(&self.name, "smc"))?;
                let c = SmcController {
                    model: model::Model,
                    gains,
                    nominal_scale: self.nominal_scale,
                    knows_disturbance: self.controller == ControllerKind::Smc,
                };
                simulate::simulate_into(
                    plant,
                    &c,
                    disturbance,
                    trajectory,
                    &self.settings,
                    progress,
                    sink,
                )?
            }
        };
        let mut trace = Trace::from_run(
            &self.name,
            self.controller,
            &self.disturbance.name,
            &model::JOINT_NAMES,
            &run,
        );
        // the paper's experiments are its trajectory on the links alone
        trace.paper_trajectory =
            is_paper_trajectory(&self.trajectory) && self.slew.is_none() && !self.drive_loop;
        trace.drives = self.drives.clone();
        if self.controller.is_smc() {
            trace.boundary_layer = self.smc.map(|g| g.phi.to_vec());
        }
        if self.controller == ControllerKind::SmcRobust {
            trace.nominal_scale = Some(self.nominal_scale);
        }
        trace.motor = Rows::from_arrays(&run.actuator);
        trace.motor_held = Rows::from_arrays(&run.held);
        Ok(trace)
    }

    /// Number of control samples the run simulates (it records every
    /// `settings.record_every`-th).
    pub fn samples(&self) -> u64 {
        ((self.settings.duration * self.settings.sampling.rate()).round() as u64).saturating_add(1)
    }

    /// Number of samples the run records (`k = 0, N, 2N, ...` of [`Scenario::samples`]).
    pub fn recorded_samples(&self) -> u64 {
        (self.samples() - 1) / self.settings.record_every.max(1) as u64 + 1
    }
}

fn missing(name: &str, table: &str) -> simulate::SimError {
    simulate::SimError::Settings(format!(
        "experiment `{name}`: the scenario file has no [gains.{table}] table"
    ))
}

/// One value of a scenario file (or of the command line) and where it was written.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Setting<T> {
    /// The value.
    pub value: T,
    /// Its byte range in the scenario file; `None` for a command-line option.
    pub span: Option<Range<usize>>,
}

impl<'de, T: serde::Deserialize<'de>> serde::Deserialize<'de> for Setting<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = toml::Spanned::<T>::deserialize(d)?;
        Ok(Setting {
            span: Some(s.span()),
            value: s.into_inner(),
        })
    }
}

macro_rules! setting_from {
    ($($t:ty => $v:ty),*) => {$(
        impl From<$t> for Setting<$v> {
            /// A value given on the command line (no location in a file).
            fn from(value: $t) -> Self {
                Setting { value: value.into(), span: None }
            }
        }
    )*};
}
setting_from!(&str => String, String => String, f64 => f64, u32 => u32, u64 => u64, bool => bool);

type Field<T> = Option<Setting<T>>;

/// One layer of experiment settings as written (a `[defaults]` table, an `[[experiment]]`
/// table, or the command-line overrides).
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawExperiment {
    /// See the module docs for every field.
    pub name: Field<String>,
    #[allow(missing_docs)]
    pub model: Field<String>,
    #[allow(missing_docs)]
    pub controller: Field<String>,
    #[allow(missing_docs)]
    pub nominal_scale: Field<f64>,
    #[allow(missing_docs)]
    pub disturbance: Field<String>,
    #[allow(missing_docs)]
    pub jet_ramp: Field<String>,
    #[allow(missing_docs)]
    pub jet_ramp_time: Field<String>,
    #[allow(missing_docs)]
    pub duration: Field<String>,
    #[allow(missing_docs)]
    pub control_rate: Field<String>,
    #[allow(missing_docs)]
    pub control: Field<String>,
    #[allow(missing_docs)]
    pub integrator: Field<String>,
    #[allow(missing_docs)]
    pub substeps: Field<u32>,
    #[allow(missing_docs)]
    pub rtol: Field<f64>,
    #[allow(missing_docs)]
    pub atol: Field<f64>,
    #[allow(missing_docs)]
    pub max_step: Field<String>,
    #[allow(missing_docs)]
    pub torque_limit: Field<Vec<Setting<String>>>,
    #[allow(missing_docs)]
    pub joint_limits: Field<bool>,
    #[allow(missing_docs)]
    pub trajectory: Field<Vec<RawSinusoid>>,
    #[allow(missing_docs)]
    pub slew: Field<RawSlew>,
    #[allow(missing_docs)]
    pub drives: Field<String>,
    #[allow(missing_docs)]
    pub plant: Field<String>,
    #[allow(missing_docs)]
    pub output_rate: Field<String>,
    #[allow(missing_docs)]
    pub output_every: Field<u64>,
    #[allow(missing_docs)]
    pub max_samples: Field<u64>,
    #[allow(missing_docs)]
    pub max_steps: Field<u64>,
}

/// A rest-to-rest move as written: `slew = { from = [...], to = [...], start = "0 s",
/// time = "3 s" }`.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSlew {
    /// Angles per joint (default 0).
    pub from: Field<Vec<Setting<String>>>,
    /// Angles per joint.
    pub to: Field<Vec<Setting<String>>>,
    /// When the move starts (default 0 s).
    pub start: Field<String>,
    /// How long it takes.
    pub time: Field<String>,
}

/// A rest-to-rest move from `from` to `to` in `time` s from `start` s, on the minimum-jerk
/// profile `s(u) = 10 u^3 - 15 u^4 + 6 u^5` (zero velocity and acceleration at both ends),
/// held before and after.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slew {
    /// Start angles, rad (revolute joints).
    pub from: [f64; DOF],
    /// End angles.
    pub to: [f64; DOF],
    /// Start time, s.
    pub start: f64,
    /// Duration, s (positive).
    pub time: f64,
}

impl Slew {
    /// The desired state at `t`.
    pub fn setpoint(&self, t: f64) -> simulate::Setpoint<DOF> {
        let u = ((t - self.start) / self.time).clamp(0.0, 1.0);
        let (s, ds, dds) = (
            u * u * u * (10.0 + u * (-15.0 + 6.0 * u)),
            30.0 * u * u * (1.0 - u) * (1.0 - u),
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
        );
        let d: [f64; DOF] = core::array::from_fn(|j| self.to[j] - self.from[j]);
        simulate::Setpoint {
            q: core::array::from_fn(|j| self.from[j] + d[j] * s),
            qd: core::array::from_fn(|j| d[j] * ds / self.time),
            qdd: core::array::from_fn(|j| d[j] * dds / (self.time * self.time)),
        }
    }

    /// The largest joint speed on the move, per joint: `1.875 |to - from| / time`.
    pub fn peak_speed(&self) -> [f64; DOF] {
        core::array::from_fn(|j| 1.875 * (self.to[j] - self.from[j]).abs() / self.time)
    }
}

/// One joint of a trajectory as written.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSinusoid {
    /// Angle, e.g. `"0.1 rad"` (default 0).
    pub amplitude: Field<String>,
    /// Rate, e.g. `"0.5 Hz"` (default 0).
    pub frequency: Field<String>,
    /// Angle (default 0).
    pub phase: Field<String>,
    /// Angle (default 0).
    pub offset: Field<String>,
    /// More sinusoids added to this one (each without `offset` or `terms`).
    pub terms: Field<Vec<RawSinusoid>>,
}

impl RawExperiment {
    /// `self` with every field that `over` sets replaced by `over`'s. `output_rate` and
    /// `output_every` say one thing two ways: a layer that sets either replaces both.
    pub fn overridden_by(&self, over: &RawExperiment) -> RawExperiment {
        let mut below = self.clone();
        if over.output_rate.is_some() || over.output_every.is_some() {
            below.output_rate = None;
            below.output_every = None;
        }
        macro_rules! pick {
            ($($f:ident),*) => { RawExperiment { $($f: over.$f.clone().or_else(|| below.$f.clone())),* } };
        }
        pick!(
            name,
            model,
            controller,
            nominal_scale,
            disturbance,
            jet_ramp,
            jet_ramp_time,
            duration,
            control_rate,
            control,
            integrator,
            substeps,
            rtol,
            atol,
            max_step,
            torque_limit,
            joint_limits,
            trajectory,
            slew,
            drives,
            plant,
            output_rate,
            output_every,
            max_samples,
            max_steps
        )
    }
}

/// The located error of a scenario value: its span, field and message.
type ErrorAt<'a> = dyn Fn(&Option<Range<usize>>, &str, String) -> ScenarioError + 'a;

/// One sinusoid of a trajectory as written, at `field` (`trajectory[0]`, ...), for a
/// controller sampled at `rate` Hz.
fn sinusoid(
    s: &RawSinusoid,
    field: &str,
    rate: f64,
    err: &ErrorAt<'_>,
) -> Result<Sinusoid, ScenarioError> {
    let angle = |x: &Field<String>, f: &str| -> Result<f64, ScenarioError> {
        match x {
            None => Ok(0.0),
            Some(t) => parse_si(&t.value, Dimension::ANGLE, "0.1 rad")
                .map_err(|e| err(&t.span, &format!("{field}.{f}"), e)),
        }
    };
    let amplitude = angle(&s.amplitude, "amplitude")?;
    // A trajectory that leaves every joint range by orders of magnitude is a typo; its
    // accelerations would also overflow the dynamics.
    for (x, f, v) in [
        (&s.amplitude, "amplitude", amplitude),
        (&s.offset, "offset", angle(&s.offset, "offset")?),
    ] {
        if v.abs() > 1e3 {
            return Err(err(
                &x.as_ref().and_then(|t| t.span.clone()),
                &format!("{field}.{f}"),
                format!("{} rad is out of range: at most 1000 rad", g(v)),
            ));
        }
    }
    let frequency = match &s.frequency {
        None => 0.0,
        Some(t) => {
            let field = format!("{field}.frequency");
            let f = parse_hz(&t.value).map_err(|e| err(&t.span, &field, e))?;
            // The controller samples the trajectory: above half its rate the samples alias,
            // and the accelerations `A (2 pi f)^2` soon overflow.
            if f >= rate / 2.0 {
                return Err(err(
                    &t.span,
                    &field,
                    format!(
                        "{} Hz is at or above half the control rate ({} Hz): a controller \
                         sampled at {} Hz cannot follow it",
                        g(f),
                        g(rate / 2.0),
                        g(rate)
                    ),
                ));
            }
            f
        }
    };
    Ok(Sinusoid {
        amplitude,
        omega: 2.0 * core::f64::consts::PI * frequency,
        phase: angle(&s.phase, "phase")?,
        offset: angle(&s.offset, "offset")?,
    })
}

/// A scenario file as written.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenarioFile {
    /// Values for every experiment.
    #[serde(default)]
    pub defaults: Option<Setting<RawExperiment>>,
    /// The experiments, in order.
    #[serde(default)]
    pub experiment: Vec<Setting<RawExperiment>>,
    /// Controller gains (`[gains.pd]`, `[gains.smc]`).
    #[serde(default)]
    pub gains: Option<RawGains>,
    /// The fluid jet at the tool (`[jet]`).
    #[serde(default)]
    pub jet: Option<Setting<RawJet>>,
    /// Named sets of external forces (`[[disturbance.<name>]]`, one table per force).
    #[serde(default)]
    pub disturbance: BTreeMap<String, Vec<Setting<RawForce>>>,
}

/// The `[gains]` tables as written.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGains {
    /// `[gains.pd]`.
    pub pd: Option<Setting<RawPdGains>>,
    /// `[gains.smc]`.
    pub smc: Option<Setting<RawSmcGains>>,
}

/// One gain per joint, each where it was written.
pub type RawGainList = Setting<Vec<Setting<f64>>>;

/// `[gains.pd]` as written: `tau = Kp e + Kd de` (paper Eq. 11).
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPdGains {
    /// Proportional gains, N m/rad, not negative.
    pub kp: RawGainList,
    /// Derivative gains, N m s/rad, not negative.
    pub kd: RawGainList,
}

/// `[gains.smc]` as written (paper Eq. 12-16).
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSmcGains {
    /// Sliding-surface slopes, 1/s, positive.
    pub lambda: RawGainList,
    /// Switching gains, N m, not negative.
    pub k: RawGainList,
    /// Boundary-layer thicknesses, rad/s, positive.
    pub phi: RawGainList,
}

/// `[jet]` as written: quantities with units.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJet {
    /// Density of the fluid, e.g. `"1000 kg/m^3"`.
    pub density: Setting<String>,
    /// Diameter of the round nozzle outlet, e.g. `"7 cm"`.
    pub nozzle_diameter: Setting<String>,
    /// Exit velocity of the fluid, e.g. `"14 m/s"`.
    pub exit_velocity: Setting<String>,
}

/// One force of a `[[disturbance.<name>]]` as written.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawForce {
    /// `"tool"` or `"com"`.
    pub point: Field<String>,
    /// The link of `point = "com"`, 1-based.
    pub link: Field<i64>,
    /// A unit vector in the base frame, or `"tool_axis"` / `"-tool_axis"`.
    pub direction: Field<RawDirection>,
    /// A force such as `"754.3 N"`, or `"jet"`.
    pub magnitude: Field<String>,
}

/// A force direction as written.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(untagged)]
pub enum RawDirection {
    /// `"tool_axis"`, `"+tool_axis"` or `"-tool_axis"`.
    Named(String),
    /// A vector in the base frame.
    Vector(Vec<f64>),
}

/// What the experiments of a scenario file share, resolved: the gains and the named
/// disturbances (their forces without a ramp; each experiment gives them its own).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shared {
    /// `[gains.pd]`.
    pub pd: Option<PdGains<f64, DOF>>,
    /// `[gains.smc]`.
    pub smc: Option<SmcGains<f64, DOF>>,
    /// The reaction of `[jet]`, N ([`momentum_flux`]).
    pub jet_force: Option<f64>,
    /// `[jet]` itself, in SI units.
    pub jet: Option<Jet>,
    /// The `[[disturbance.<name>]]` sets by name.
    pub disturbances: BTreeMap<String, Vec<ExternalForce>>,
    /// Per set, the indices of its forces whose magnitude is `"jet"`.
    pub jet_forces: BTreeMap<String, Vec<usize>>,
}

/// A fluid jet leaving the tool (`[jet]`), SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// Density, kg/m^3.
    pub density: f64,
    /// Nozzle diameter, m.
    pub nozzle_diameter: f64,
    /// Exit velocity, m/s.
    pub exit_velocity: f64,
}

impl Jet {
    /// Its reaction, N ([`momentum_flux`]).
    pub fn force(&self) -> f64 {
        momentum_flux(self.density, self.nozzle_diameter, self.exit_velocity)
    }
}

/// Where a gain table or force was written, for located errors.
struct FileOrigin<'a> {
    file: &'a str,
    text: &'a str,
}

impl FileOrigin<'_> {
    fn error(&self, span: &Option<Range<usize>>, field: &str, message: String) -> ScenarioError {
        ScenarioError(Box::new(ModelError::at(
            self.file,
            self.text,
            span.clone().unwrap_or(0..0),
            field,
            message,
        )))
    }

    /// One finite gain per joint, each satisfying `ok` (`rule` says how in messages).
    fn gains(
        &self,
        list: &RawGainList,
        field: &str,
        ok: fn(f64) -> bool,
        rule: &str,
    ) -> Result<[f64; DOF], ScenarioError> {
        if list.value.len() != DOF {
            return Err(self.error(
                &list.span,
                field,
                format!(
                    "has {} gains; the model has {DOF} joints ({}), one gain each",
                    list.value.len(),
                    model::JOINT_NAMES.join(", ")
                ),
            ));
        }
        let mut out = [0.0; DOF];
        for (j, x) in list.value.iter().enumerate() {
            if !(x.value.is_finite() && ok(x.value)) {
                return Err(self.error(
                    &x.span,
                    &format!("{field}[{j}]"),
                    format!(
                        "the gain of joint {} must be {rule}, got {}",
                        j + 1,
                        x.value
                    ),
                ));
            }
            out[j] = x.value;
        }
        Ok(out)
    }

    /// A quantity of `dimension`, positive (or not negative with `allow_zero`).
    fn quantity(
        &self,
        x: &Setting<String>,
        field: &str,
        dimension: Dimension,
        example: &str,
        allow_zero: bool,
    ) -> Result<f64, ScenarioError> {
        let v =
            parse_si(&x.value, dimension, example).map_err(|e| self.error(&x.span, field, e))?;
        if v < 0.0 || (!allow_zero && v == 0.0) {
            let rule = if allow_zero {
                "not negative"
            } else {
                "positive"
            };
            return Err(self.error(
                &x.span,
                field,
                format!("must be {rule}, got \"{}\"", x.value),
            ));
        }
        Ok(v)
    }

    fn force(
        &self,
        raw: &Setting<RawForce>,
        field: &str,
        jet_force: Option<f64>,
    ) -> Result<ExternalForce, ScenarioError> {
        let f = &raw.value;
        let missing = |key: &str, what: &str| {
            self.error(&raw.span, field, format!("missing field `{key}`: {what}"))
        };
        let point_setting = f
            .point
            .as_ref()
            .ok_or_else(|| missing("point", "where the force acts, \"tool\" or \"com\""))?;
        let point = match point_setting.value.as_str() {
            "tool" => {
                if let Some(l) = &f.link {
                    return Err(self.error(
                        &l.span,
                        &format!("{field}.link"),
                        "a force at the tool needs no link (the model's [tool] names it)".into(),
                    ));
                }
                Point::Tool
            }
            "com" => {
                let l = f.link.as_ref().ok_or_else(|| {
                    missing(
                        "link",
                        "the link whose centre of mass the force acts at (1-based)",
                    )
                })?;
                if !(1..=DOF as i64).contains(&l.value) {
                    return Err(self.error(
                        &l.span,
                        &format!("{field}.link"),
                        format!(
                            "link {} does not exist: the model has links 1 to {DOF} (1-based)",
                            l.value
                        ),
                    ));
                }
                Point::CentreOfMass(l.value as usize - 1)
            }
            other => {
                return Err(self.error(
                    &point_setting.span,
                    &format!("{field}.point"),
                    format!(
                        "unknown point \"{}\"; expected tool or com",
                        other.escape_default()
                    ),
                ))
            }
        };
        let d = f.direction.as_ref().ok_or_else(|| {
            missing(
                "direction",
                "a unit vector in the base frame such as [1, 0, 0], or \"tool_axis\" / \"-tool_axis\"",
            )
        })?;
        let dfield = format!("{field}.direction");
        let direction = match &d.value {
            RawDirection::Named(n) => match n.as_str() {
                "tool_axis" | "+tool_axis" => Direction::ToolAxis(1.0),
                "-tool_axis" => Direction::ToolAxis(-1.0),
                other => {
                    return Err(self.error(
                        &d.span,
                        &dfield,
                        format!(
                            "unknown direction \"{}\"; expected a unit vector such as \
                             [1, 0, 0], tool_axis or -tool_axis",
                            other.escape_default()
                        ),
                    ))
                }
            },
            RawDirection::Vector(v) => {
                let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                if v.len() != 3 || !norm.is_finite() || (norm - 1.0).abs() > 1e-9 {
                    return Err(self.error(
                        &d.span,
                        &dfield,
                        if v.len() != 3 {
                            format!("a direction has 3 components (x, y, z), got {}", v.len())
                        } else {
                            format!(
                                "the direction must be a finite unit vector in the base frame; \
                                 its length is {norm}"
                            )
                        },
                    ));
                }
                Direction::Fixed([v[0], v[1], v[2]])
            }
        };
        let m = f.magnitude.as_ref().ok_or_else(|| {
            missing(
                "magnitude",
                "a force such as \"754.3 N\", or \"jet\" (the reaction of [jet])",
            )
        })?;
        let mfield = format!("{field}.magnitude");
        let magnitude = if m.value == "jet" {
            jet_force.ok_or_else(|| {
                self.error(
                    &m.span,
                    &mfield,
                    "\"jet\" is the reaction of the file's [jet] table, and the file has none\n\
                     help: add [jet] with density, nozzle_diameter and exit_velocity, or give \
                     the force in N"
                        .into(),
                )
            })?
        } else {
            let v = parse_si(&m.value, Dimension::FORCE, "754.3 N")
                .map_err(|e| self.error(&m.span, &mfield, e))?;
            if !(0.0..=1e9).contains(&v) {
                return Err(self.error(
                    &m.span,
                    &mfield,
                    format!(
                        "a magnitude is not negative and at most 1e9 N (the direction gives \
                         the sign), got {} N",
                        g(v)
                    ),
                ));
            }
            v
        };
        Ok(ExternalForce {
            point,
            direction,
            magnitude,
            ramp: Ramp::None,
        })
    }
}

/// Resolves the tables the experiments of a file share (gains, jet, disturbances).
fn shared(raw: &RawScenarioFile, file: &str, text: &str) -> Result<Shared, ScenarioError> {
    let o = FileOrigin { file, text };
    let nonneg: fn(f64) -> bool = |x| x >= 0.0;
    let positive: fn(f64) -> bool = |x| x > 0.0;
    let gains = raw.gains.as_ref();
    let pd = match gains.and_then(|g| g.pd.as_ref()) {
        None => None,
        Some(p) => Some(PdGains {
            kp: o.gains(
                &p.value.kp,
                "gains.pd.kp",
                nonneg,
                "finite and not negative",
            )?,
            kd: o.gains(
                &p.value.kd,
                "gains.pd.kd",
                nonneg,
                "finite and not negative",
            )?,
        }),
    };
    let smc = match gains.and_then(|g| g.smc.as_ref()) {
        None => None,
        Some(p) => Some(SmcGains {
            lambda: o.gains(
                &p.value.lambda,
                "gains.smc.lambda",
                positive,
                "finite and positive",
            )?,
            k: o.gains(&p.value.k, "gains.smc.k", nonneg, "finite and not negative")?,
            phi: o.gains(
                &p.value.phi,
                "gains.smc.phi",
                positive,
                "finite and positive",
            )?,
        }),
    };
    let jet = match &raw.jet {
        None => None,
        Some(j) => {
            let j = &j.value;
            let density = o.quantity(
                &j.density,
                "jet.density",
                Dimension::DENSITY,
                "1000 kg/m^3",
                false,
            )?;
            let d = o.quantity(
                &j.nozzle_diameter,
                "jet.nozzle_diameter",
                Dimension::LENGTH,
                "7 cm",
                false,
            )?;
            let v = o.quantity(
                &j.exit_velocity,
                "jet.exit_velocity",
                Dimension::VELOCITY,
                "14 m/s",
                true,
            )?;
            let jet = Jet {
                density,
                nozzle_diameter: d,
                exit_velocity: v,
            };
            let f = jet.force();
            if !(f.is_finite() && f <= 1e9) {
                return Err(o.error(
                    &j.density.span,
                    "jet",
                    format!(
                        "the jet's reaction rho pi D^2 / 4 v^2 is {} N: at most 1e9 N",
                        g(f)
                    ),
                ));
            }
            Some(jet)
        }
    };
    let jet_force = jet.as_ref().map(Jet::force);
    let mut disturbances = BTreeMap::new();
    let mut jet_forces = BTreeMap::new();
    for (name, forces) in &raw.disturbance {
        let first = forces.first().and_then(|f| f.span.clone());
        let field = format!("disturbance.{name}");
        if name == "none" || !fcm_model::is_valid_name(name) {
            let shown: String = name
                .chars()
                .take(64)
                .flat_map(char::escape_default)
                .collect();
            return Err(o.error(
                &first,
                &field,
                if name == "none" {
                    "`none` is the disturbance without forces and cannot be redefined".into()
                } else {
                    format!(
                        "\"{shown}\" must be ASCII letters, digits, `_`, `-` or `.`, starting \
                         with a letter or `_`, at most 64 characters"
                    )
                },
            ));
        }
        let mut set = Vec::with_capacity(forces.len());
        for (i, f) in forces.iter().enumerate() {
            set.push(o.force(f, &format!("{field}[{i}]"), jet_force)?);
        }
        let jets = forces
            .iter()
            .enumerate()
            .filter(|(_, f)| f.value.magnitude.as_ref().is_some_and(|m| m.value == "jet"))
            .map(|(i, _)| i)
            .collect();
        disturbances.insert(name.clone(), set);
        jet_forces.insert(name.clone(), jets);
    }
    Ok(Shared {
        pd,
        smc,
        jet_force,
        jet,
        disturbances,
        jet_forces,
    })
}

/// A problem in a scenario file, on the command line, or in a model file an experiment
/// names; located like a model file's errors and rendered the same way.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenarioError(pub Box<ModelError>);

impl std::fmt::Display for ScenarioError {
    /// Rendered like a compiler diagnostic (several lines).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(render_error(&self.0).trim_end())
    }
}

impl std::error::Error for ScenarioError {}

/// The default limit on the samples one experiment records (the CSV rows, about 300 bytes
/// each for two joints): 10,000,000, about 3 GB of CSV, 2 h 46 min recorded at the 1 kHz
/// output rate of `fcm simulate` (a run at 10 kHz stops at 5,000 s by [`MAX_STEPS`] first). The CSV is streamed to the disk as the run goes and the run
/// keeps at most [`KEEP_AT_MOST`] of them in memory (for the figures), so memory does not
/// grow with it; the summary's metrics cover every simulated sample. `max_samples`
/// raises it.
pub const MAX_SAMPLES: u64 = 10_000_000;

/// The most recorded samples a run keeps in memory for its figures and summary
/// ([`Settings::keep_at_most`]): beyond it, every other one is dropped, as often as needed
/// (then the summary says so). 100,000 samples of two joints are about 10 MB; a 10 s run
/// at 1 kHz records 10,001.
pub const KEEP_AT_MOST: usize = 100_000;

/// The default limit on the integration steps of one experiment (samples times RK4
/// substeps, or Dormand-Prince steps, accepted and rejected): about a minute of CPU.
/// `max_steps` raises it.
pub const MAX_STEPS: u64 = 50_000_000;

/// The smallest relative tolerance Dormand-Prince is given: below about 100 ulp of `f64`
/// the error estimate is rounding noise and the step size collapses.
pub const MIN_RTOL: f64 = 1e-14;

/// Parses a rate such as `"10 kHz"`, `"500 Hz"` or `"1 MHz"`, in Hz (positive).
pub fn parse_rate(text: &str) -> Result<f64, String> {
    let v = parse_hz(text)?;
    if v <= 0.0 {
        return Err(format!("a rate must be positive, got \"{text}\""));
    }
    Ok(v)
}

/// Parses a frequency in Hz, kHz or MHz (zero allowed).
fn parse_hz(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| c.is_ascii_alphabetic() && c != 'e' && c != 'E')
        .unwrap_or(t.len());
    let (num, unit) = (t[..split].trim(), t[split..].trim());
    let scale = match unit {
        "Hz" => 1.0,
        "kHz" => 1e3,
        "MHz" => 1e6,
        _ => {
            return Err(format!(
                "expected a rate such as \"10 kHz\" (units Hz, kHz, MHz), got \"{text}\""
            ))
        }
    };
    let v: f64 = num
        .parse()
        .map_err(|_| format!("malformed number in \"{text}\""))?;
    let v = v * scale;
    if !(v.is_finite() && v >= 0.0) {
        return Err(format!(
            "a frequency must be finite and not negative, got \"{text}\""
        ));
    }
    Ok(v)
}

/// Parses a quantity of `dimension` (e.g. `"10 s"`, `"0.1 ms"`, `"90 deg"`) to SI.
pub fn parse_si(text: &str, dimension: Dimension, example: &str) -> Result<f64, String> {
    let q = parse_quantity(text).map_err(|e| format!("{e} in \"{text}\" (e.g. \"{example}\")"))?;
    if q.dimension != dimension {
        let name = dimension
            .name()
            .unwrap_or("quantity of the expected dimension");
        let article = if name.starts_with(['a', 'e', 'i', 'o', 'u']) {
            "an"
        } else {
            "a"
        };
        return Err(format!(
            "\"{text}\" is not {article} {name} (e.g. \"{example}\")"
        ));
    }
    Ok(q.to_si_f64())
}

/// What a scenario resolves against: the model files it names, loaded once.
#[derive(Debug, Default)]
pub struct ModelCache(BTreeMap<PathBuf, fcm_model::Model>);

impl ModelCache {
    fn get(&mut self, path: &Path) -> Result<&fcm_model::Model, Box<ModelError>> {
        if !self.0.contains_key(path) {
            let m = fcm_model::load_model(path).map_err(Box::new)?;
            for w in &m.warnings {
                eprint!("{}", fcm_model::render_warning(w));
            }
            self.0.insert(path.to_path_buf(), m);
        }
        Ok(&self.0[path])
    }
}

/// Whether model `m` has other dynamics than the compiled-in model: M, C qd and G of a
/// run-time derivation of it against the generated code at a few states, within 1e-12
/// relative. `Some(what differs)` if so.
fn differs_from_compiled_in(m: &fcm_model::Model) -> Option<String> {
    let d = match fcm_dynamics::derive_model(m, &fcm_dynamics::DeriveOptions::default()) {
        Ok(d) => d,
        Err(e) => return Some(e.message.lines().next().unwrap_or("").to_string()),
    };
    let states: [[f64; DOF]; 3] = core::array::from_fn(|k| {
        core::array::from_fn(|j| 0.37 * (k as f64 + 1.0) - 0.61 * j as f64)
    });
    for q in states {
        let qd: [f64; DOF] = core::array::from_fn(|j| 0.5 - 0.3 * j as f64);
        let zeros = [0.0; DOF];
        let f = [0.0; 3];
        let pairs: [(&str, Vec<f64>, Vec<f64>); 3] = [
            (
                "M",
                d.mass_matrix
                    .iter()
                    .flat_map(|row| d.evaluate(row, &q, &qd, &zeros, &f))
                    .collect(),
                model::mass_matrix(&q).iter().flatten().copied().collect(),
            ),
            (
                "C qd",
                d.evaluate(&d.coriolis_torque, &q, &qd, &zeros, &f),
                model::coriolis_torque(&q, &qd).to_vec(),
            ),
            (
                "G",
                d.evaluate(&d.gravity, &q, &qd, &zeros, &f),
                model::gravity(&q).to_vec(),
            ),
        ];
        for (name, file, built) in pairs {
            let scale = built
                .iter()
                .chain(&file)
                .fold(1.0f64, |a, x| a.max(x.abs()));
            if let Some(k) = (0..file.len()).find(|&k| (file[k] - built[k]).abs() > 1e-12 * scale) {
                return Some(format!(
                    "{name} at q = {q:?}: {} from the file, {} compiled in",
                    file[k], built[k]
                ));
            }
        }
    }
    None
}

use fcm_model::format_short as g;

fn text(x: &Field<String>) -> Option<&str> {
    x.as_ref().map(|s| s.value.as_str())
}

fn array<const N: usize>(v: &[f64], what: &str) -> Result<[f64; N], String> {
    v.try_into()
        .map_err(|_| format!("{what} has {} values for {N} joints", v.len()))
}

/// Where the settings of one experiment were written, for located errors.
#[derive(Clone, Debug)]
pub struct Origin<'a> {
    /// The scenario file as named in messages.
    pub file: &'a str,
    /// Its text.
    pub text: &'a str,
    /// The experiment's index in the file.
    pub index: usize,
    /// The byte range of the experiment's table header (`[[experiment]]`).
    pub table: Range<usize>,
    /// The byte range of the table's contents: from its header to the next table's.
    pub region: Range<usize>,
}

impl Origin<'_> {
    /// An error about `field` of this experiment, at `span` (`None`: the command line).
    fn error(&self, span: Option<&Range<usize>>, field: &str, message: String) -> ScenarioError {
        let e = match span {
            None => ModelError {
                file: "the command line".to_string(),
                line: 0,
                column: 0,
                span: None,
                field: match field {
                    "control" => "--continuous".to_string(),
                    "output_every" => "--every".to_string(),
                    f => format!("--{}", f.replace('_', "-")),
                },
                message,
                source_text: None,
            },
            Some(span) => {
                let inherited = !(self.region.start <= span.start && span.end <= self.region.end);
                let (path, message) = if inherited {
                    (
                        format!("defaults.{field}"),
                        format!(
                            "{message}\nhelp: set in [defaults], for experiment[{}]",
                            self.index
                        ),
                    )
                } else {
                    (format!("experiment[{}].{field}", self.index), message)
                };
                ModelError::at(self.file, self.text, span.clone(), &path, message)
            }
        };
        ScenarioError(Box::new(e))
    }
}

/// Resolves one experiment: built-in defaults, then `raw` (already layered), against the
/// model files under `base` (the scenario file's folder) and the tables the file's
/// experiments share; `origin` locates its values.
pub fn resolve(
    raw: &RawExperiment,
    base: &Path,
    models: &mut ModelCache,
    shared: &Shared,
    origin: &Origin<'_>,
) -> Result<Scenario, ScenarioError> {
    let table = Some(origin.table.clone());
    let err = |s: &Option<Range<usize>>, field: &str, msg: String| -> ScenarioError {
        origin.error(s.as_ref(), field, msg)
    };
    // Where a value was set: its span in the file, `None` on the command line, and the
    // experiment's header when it was not set at all (a built-in default).
    let at = |x: &Field<String>| match x {
        Some(s) => s.span.clone(),
        None => table.clone(),
    };

    let Some(name_setting) = raw.name.as_ref() else {
        return Err(err(
            &table,
            "name",
            "missing; every experiment needs a name".into(),
        ));
    };
    let name = name_setting.value.clone();
    if !fcm_model::is_valid_name(&name) {
        let shown: String = name
            .chars()
            .take(64)
            .flat_map(char::escape_default)
            .collect();
        return Err(err(
            &name_setting.span,
            "name",
            format!(
                "\"{shown}\" must be ASCII letters, digits, `_`, `-` or `.`, starting with a \
                 letter or `_`, at most 64 characters (it names the output files)"
            ),
        ));
    }

    let model_rel = text(&raw.model).unwrap_or("fcm.toml");
    let model_path = base.join(model_rel);
    let model = models.get(&model_path).map_err(|e| {
        if e.line == 0 {
            // The file could not be read: say so where the scenario names it.
            err(&at(&raw.model), "model", e.message.clone())
        } else {
            ScenarioError(e)
        }
    })?;
    if model.chain.name != model::MODEL_NAME || model.chain.dof() != DOF {
        return Err(err(
            &at(&raw.model),
            "model",
            format!(
                "the simulator runs the compiled-in model \"{}\" ({DOF} joints); {} is \"{}\" ({} joints)",
                model::MODEL_NAME,
                model_path.display(),
                model.chain.name,
                model.chain.dof()
            ),
        ));
    }
    if let Some(why) = differs_from_compiled_in(model) {
        return Err(err(
            &at(&raw.model),
            "model",
            format!(
                "{} describes other dynamics than the model compiled into this binary ({why}): \
                 the simulator integrates the compiled-in model\nhelp: rebuild with this model (`cargo run --release \
                 -- simulate` rebuilds after an edit of models/fcm.toml; for another file, \
                 FCM_MODEL=<absolute path> cargo run --release -- simulate)",
                model_path.display()
            ),
        ));
    }

    // drive trains in the model file itself are in the compiled-in dynamics already
    let model_has_drives = model
        .chain
        .drives
        .iter()
        .any(|d| *d != fcm_model::Drive::default());
    let drives = match text(&raw.drives) {
        None | Some("none") => None,
        Some(file) => {
            let path = base.join(file);
            let chain = model.chain.clone();
            Some(fcm_model::load_drives(&path, &chain).map_err(|e| {
                if e.line == 0 {
                    err(&at(&raw.drives), "drives", e.message.clone())
                } else {
                    ScenarioError(Box::new(e))
                }
            })?)
        }
    };

    let controller = match &raw.controller {
        None => ControllerKind::Pd,
        Some(c) => ControllerKind::parse(&c.value).ok_or_else(|| {
            err(
                &c.span,
                "controller",
                format!(
                    "unknown controller \"{}\"; expected pd, smc or smc_robust",
                    c.value.escape_default()
                ),
            )
        })?,
    };
    let nominal_scale = raw.nominal_scale.as_ref().map_or(
        match controller {
            ControllerKind::SmcRobust => 0.8,
            _ => 1.0,
        },
        |s| s.value,
    );
    if !(nominal_scale.is_finite() && nominal_scale > 0.0 && nominal_scale <= 100.0) {
        return Err(err(
            &raw.nominal_scale
                .as_ref()
                .map_or(table.clone(), |s| s.span.clone()),
            "nominal_scale",
            format!(
                "must be positive and at most 100 (a factor on the true masses and inertias), \
                 got {}",
                g(nominal_scale)
            ),
        ));
    }
    let (needs, has) = match controller {
        ControllerKind::Pd => ("pd", shared.pd.is_some()),
        _ => ("smc", shared.smc.is_some()),
    };
    if !has {
        return Err(err(
            &at(&raw.controller).or(table.clone()),
            "controller",
            format!(
                "controller \"{}\" needs gains, and the scenario file has no [gains.{needs}] \
                 table\nhelp: add it, one number per joint: {}",
                controller.name(),
                if needs == "pd" {
                    "`[gains.pd]` with `kp = [...]` and `kd = [...]`"
                } else {
                    "`[gains.smc]` with `lambda = [...]`, `k = [...]` and `phi = [...]`"
                }
            ),
        ));
    }

    let disturbance = match &raw.disturbance {
        None => None,
        Some(d) if d.value == "none" => None,
        Some(d) => match shared.disturbances.get_key_value(&d.value) {
            Some((name, forces)) => Some((name.clone(), forces)),
            None => {
                let defined: Vec<&str> = shared.disturbances.keys().map(String::as_str).collect();
                let mut names = vec!["none"];
                names.extend(&defined);
                let last = names.pop().unwrap_or("none");
                let expected = if names.is_empty() {
                    last.to_string()
                } else {
                    format!("{} or {last}", names.join(", "))
                };
                return Err(err(
                    &d.span,
                    "disturbance",
                    format!(
                        "unknown disturbance \"{}\"; expected {expected}",
                        d.value.escape_default(),
                    ) + if defined.is_empty() {
                        "\nhelp: a disturbance is a set of external forces defined in the \
                         scenario file, one `[[disturbance.<name>]]` table per force"
                    } else {
                        " (the file's [[disturbance.<name>]] tables)"
                    },
                ));
            }
        },
    };
    let ramp_time = match &raw.jet_ramp_time {
        None => 0.5,
        Some(t) => {
            let v = parse_si(&t.value, Dimension::TIME, "0.5 s")
                .map_err(|e| err(&t.span, "jet_ramp_time", e))?;
            if v <= 0.0 {
                return Err(err(
                    &t.span,
                    "jet_ramp_time",
                    format!("must be positive, got {v} s"),
                ));
            }
            v
        }
    };
    let ramp = match text(&raw.jet_ramp) {
        None | Some("none") => Ramp::None,
        Some("linear") => Ramp::Linear { time: ramp_time },
        Some("smoothstep") => Ramp::Smoothstep { time: ramp_time },
        Some(r) => {
            return Err(err(
                &at(&raw.jet_ramp),
                "jet_ramp",
                format!(
                    "unknown ramp \"{}\"; expected none, linear or smoothstep",
                    r.escape_default()
                ),
            ))
        }
    };

    let duration = match &raw.duration {
        None => 10.0,
        Some(t) => {
            parse_si(&t.value, Dimension::TIME, "10 s").map_err(|e| err(&t.span, "duration", e))?
        }
    };
    if duration <= 0.0 {
        return Err(err(
            &at(&raw.duration),
            "duration",
            format!("must be positive, got {duration} s"),
        ));
    }
    let rate = match &raw.control_rate {
        None => 10_000.0,
        Some(r) => parse_rate(&r.value).map_err(|e| err(&r.span, "control_rate", e))?,
    };
    if duration * rate < 1.0 {
        return Err(err(
            &at(&raw.duration).or(at(&raw.control_rate)),
            if at(&raw.duration).is_some() || at(&raw.control_rate).is_none() {
                "duration"
            } else {
                "control_rate"
            },
            format!(
                "a duration of {} s is shorter than one control period (1 / {} Hz = {} s): \
                 the run would record a single sample",
                g(duration),
                g(rate),
                g(1.0 / rate)
            ),
        ));
    }
    let samples = (duration * rate).round() + 1.0;
    let record_every = match (&raw.output_every, &raw.output_rate) {
        (Some(e), _) => {
            if e.value == 0 {
                return Err(err(&e.span, "output_every", "must be at least 1".into()));
            }
            e.value
        }
        (None, Some(r)) => {
            let out = parse_rate(&r.value).map_err(|e| err(&r.span, "output_rate", e))?;
            (rate / out).round().max(1.0) as u64
        }
        (None, None) => 1,
    };
    let recorded = ((samples - 1.0) / record_every as f64).floor() + 1.0;
    let max_samples = raw.max_samples.as_ref().map_or(MAX_SAMPLES, |s| s.value);
    if recorded > max_samples as f64 {
        // Point at the one that is further from the default (10 s, 10 kHz).
        let blame_duration = raw.control_rate.is_none()
            || (raw.duration.is_some() && duration / 10.0 >= rate / 10_000.0);
        // (an output setting written in the file is blamed by name in the help)
        let (span, field) = if blame_duration {
            (at(&raw.duration), "duration")
        } else {
            (at(&raw.control_rate), "control_rate")
        };
        return Err(err(
            &span,
            field,
            format!(
                "{} s at {} Hz, recording every {}, is {} samples; at most {max_samples} are \
                 recorded (CSV rows, about 300 bytes each for two joints)\nhelp: shorten the \
                 run, lower output_rate (`--output-rate`), or raise the limit with \
                 `max_samples = N` (N >= {})",
                g(duration),
                g(rate),
                if record_every == 1 {
                    "sample".to_string()
                } else {
                    crate::summary::ordinal(record_every)
                },
                g(recorded),
                g(recorded)
            ),
        ));
    }
    let sampling = match text(&raw.control) {
        None | Some("zero_order_hold") => Sampling::ZeroOrderHold(rate),
        Some("continuous") => Sampling::Continuous(rate),
        Some(c) => {
            return Err(err(
                &at(&raw.control),
                "control",
                format!(
                    "unknown sampling \"{}\"; expected zero_order_hold or continuous",
                    c.escape_default()
                ),
            ))
        }
    };
    let drive_loop = match text(&raw.plant) {
        None | Some("links") => false,
        Some("drives") => {
            if drives.is_none() {
                return Err(err(
                    &at(&raw.plant),
                    "plant",
                    "plant = \"drives\" needs the drive trains: name a drive-train file as \
                     `drives`"
                        .to_string(),
                ));
            }
            if model_has_drives {
                return Err(err(
                    &at(&raw.plant),
                    "plant",
                    "plant = \"drives\" adds the drive-train file's rotor inertia and friction \
                     to the links, but the model file has drive trains of its own, already in the \
                     compiled-in dynamics: they would count twice (give them in one place)"
                        .to_string(),
                ));
            }
            true
        }
        Some(p) => {
            return Err(err(
                &at(&raw.plant),
                "plant",
                format!(
                    "unknown plant \"{}\"; expected links or drives",
                    p.escape_default()
                ),
            ))
        }
    };
    let max_steps = raw.max_steps.as_ref().map_or(MAX_STEPS, |s| s.value);
    let integrator = match text(&raw.integrator) {
        None | Some("rk4") => {
            let substeps = raw.substeps.as_ref().map_or(1, |s| s.value);
            let span = raw
                .substeps
                .as_ref()
                .map_or(table.clone(), |s| s.span.clone());
            if substeps == 0 {
                return Err(err(&span, "substeps", "must be at least 1".into()));
            }
            let steps = (samples - 1.0) * f64::from(substeps);
            if steps > max_steps as f64 {
                return Err(err(
                    &span.or(at(&raw.duration)),
                    "substeps",
                    format!(
                        "{substeps} RK4 substeps for each of {} control periods is {} steps; \
                         at most {max_steps} are taken (about a minute of CPU)\nhelp: lower \
                         substeps or the duration, or raise the limit with `max_steps = N` \
                         (N >= {})",
                        g(samples - 1.0),
                        g(steps),
                        g(steps)
                    ),
                ));
            }
            Integrator::Rk4 { substeps }
        }
        Some("dopri5") => {
            let mut o = Dopri5Options {
                rtol: raw.rtol.as_ref().map_or(1e-10, |s| s.value),
                atol: raw.atol.as_ref().map_or(1e-12, |s| s.value),
                max_steps,
                ..Dopri5Options::default()
            };
            let rspan = raw.rtol.as_ref().map_or(table.clone(), |s| s.span.clone());
            let aspan = raw.atol.as_ref().map_or(table.clone(), |s| s.span.clone());
            if !(o.rtol.is_finite() && o.rtol >= MIN_RTOL) {
                return Err(err(
                    &rspan,
                    "rtol",
                    format!(
                        "rtol = {:e} is below what f64 arithmetic can resolve; it must be at \
                         least {MIN_RTOL:e}",
                        o.rtol
                    ),
                ));
            }
            if !(o.atol.is_finite() && o.atol > 0.0) {
                return Err(err(
                    &aspan,
                    "atol",
                    format!("atol must be positive, got {}", g(o.atol)),
                ));
            }
            // At least one step per control period, and per max_step.
            let periods = samples - 1.0;
            if periods > max_steps as f64 {
                return Err(err(
                    &at(&raw.duration),
                    "duration",
                    format!(
                        "{} control periods need at least as many Dormand-Prince steps; at \
                         most {max_steps} are taken (about a minute of CPU)\nhelp: shorten the \
                         run, or raise the limit with `max_steps = N` (N >= {})",
                        g(periods),
                        g(periods)
                    ),
                ));
            }
            if let Some(m) = &raw.max_step {
                o.max_step = parse_si(&m.value, Dimension::TIME, "0.1 ms")
                    .map_err(|e| err(&m.span, "max_step", e))?;
                let steps = (duration / o.max_step).ceil();
                if o.max_step > 0.0 && steps > max_steps as f64 {
                    return Err(err(
                        &m.span,
                        "max_step",
                        format!(
                            "a largest step of {} s over {} s is at least {} steps; at most \
                             {max_steps} are taken\nhelp: raise max_step, or the limit with \
                             `max_steps = N` (N >= {})",
                            g(o.max_step),
                            g(duration),
                            g(steps),
                            g(steps)
                        ),
                    ));
                }
                if o.max_step <= 0.0 {
                    return Err(err(
                        &m.span,
                        "max_step",
                        format!("must be positive, got {} s", g(o.max_step)),
                    ));
                }
            }
            Integrator::Dopri5(o)
        }
        Some(i) => {
            return Err(err(
                &at(&raw.integrator),
                "integrator",
                format!(
                    "unknown integrator \"{}\"; expected rk4 or dopri5",
                    i.escape_default()
                ),
            ))
        }
    };
    let torque_limit = match &raw.torque_limit {
        None => None,
        Some(v) => {
            let mut vals = Vec::with_capacity(v.value.len());
            for (j, t) in v.value.iter().enumerate() {
                let field = format!("torque_limit[{j}]");
                let x = parse_si(&t.value, Dimension::TORQUE, "50 N m")
                    .map_err(|e| err(&t.span, &field, e))?;
                if x.is_nan() || x <= 0.0 {
                    return Err(err(
                        &t.span,
                        &field,
                        format!(
                            "a torque limit is a magnitude |tau| <= limit and must be positive, \
                             got {x} N m"
                        ),
                    ));
                }
                vals.push(x);
            }
            Some(array(&vals, "torque_limit").map_err(|e| err(&v.span, "torque_limit", e))?)
        }
    };
    let joint_limits = raw
        .joint_limits
        .as_ref()
        .is_some_and(|s| s.value)
        .then_some(model::JOINT_LIMITS);
    let trajectory = match &raw.trajectory {
        None => paper_trajectory(),
        Some(v) => {
            if v.value.len() != DOF {
                return Err(err(
                    &v.span,
                    "trajectory",
                    format!("has {} joints; the model has {DOF}", v.value.len()),
                ));
            }
            let mut out = paper_trajectory();
            for (j, s) in v.value.iter().enumerate() {
                let mut terms = vec![sinusoid(s, &format!("trajectory[{j}]"), rate, &err)?];
                for (k, t) in s.terms.iter().flat_map(|t| t.value.iter()).enumerate() {
                    let field = format!("trajectory[{j}].terms[{k}]");
                    let nested = [
                        t.offset.as_ref().map(|x| (x.span.clone(), "offset")),
                        t.terms.as_ref().map(|x| (x.span.clone(), "terms")),
                    ];
                    if let Some((span, f)) = nested.into_iter().flatten().next() {
                        return Err(err(
                            &span,
                            &format!("{field}.{f}"),
                            format!("a term has no `{f}` of its own (give it on the joint)"),
                        ));
                    }
                    terms.push(sinusoid(t, &field, rate, &err)?);
                }
                out[j] = Motion(terms);
            }
            out
        }
    };
    let slew = match &raw.slew {
        None => None,
        Some(sl) => {
            if raw.trajectory.is_some() {
                return Err(err(
                    &sl.span,
                    "slew",
                    "an experiment has a trajectory or a slew, not both".into(),
                ));
            }
            let v = &sl.value;
            let angles =
                |x: &Field<Vec<Setting<String>>>, f: &str| -> Result<[f64; DOF], ScenarioError> {
                    let Some(list) = x else {
                        return Ok([0.0; DOF]);
                    };
                    if list.value.len() != DOF {
                        return Err(err(
                            &list.span,
                            &format!("slew.{f}"),
                            format!("has {} joints; the model has {DOF}", list.value.len()),
                        ));
                    }
                    let mut out = [0.0; DOF];
                    for (j, a) in list.value.iter().enumerate() {
                        let field = format!("slew.{f}[{j}]");
                        let x = parse_si(&a.value, Dimension::ANGLE, "20 deg")
                            .map_err(|e| err(&a.span, &field, e))?;
                        let [lo, hi] = model::JOINT_LIMITS[j];
                        if !(lo..=hi).contains(&x) {
                            return Err(err(
                                &a.span,
                                &field,
                                format!(
                                    "{:.4} rad ({:.2} deg) is outside joint {} ({})'s \
                                     limits [{:.4}, {:.4}] rad ([{:.2}, {:.2}] deg)",
                                    x,
                                    x.to_degrees(),
                                    j + 1,
                                    model::JOINT_NAMES[j],
                                    lo,
                                    hi,
                                    lo.to_degrees(),
                                    hi.to_degrees()
                                ),
                            ));
                        }
                        out[j] = x;
                    }
                    Ok(out)
                };
            if v.to.is_none() {
                return Err(err(
                    &sl.span,
                    "slew.to",
                    "missing field `to`: the angles to move to".into(),
                ));
            }
            let seconds =
                |x: &Field<String>, f: &str, default: Option<f64>| -> Result<f64, ScenarioError> {
                    match x {
                        None => default.ok_or_else(|| {
                            err(
                                &sl.span,
                                &format!("slew.{f}"),
                                format!("missing field `{f}`: a time, e.g. \"3 s\""),
                            )
                        }),
                        Some(t) => {
                            let s = parse_si(&t.value, Dimension::TIME, "3 s")
                                .map_err(|e| err(&t.span, &format!("slew.{f}"), e))?;
                            if !(0.0..=1e6).contains(&s) {
                                return Err(err(
                                    &t.span,
                                    &format!("slew.{f}"),
                                    format!("{} s: from 0 to 1e6 s", g(s)),
                                ));
                            }
                            Ok(s)
                        }
                    }
                };
            let (from, to) = (angles(&v.from, "from")?, angles(&v.to, "to")?);
            let time = seconds(&v.time, "time", None)?;
            if time <= 0.0 {
                return Err(err(
                    &at(&v.time).or(sl.span.clone()),
                    "slew.time",
                    "a move takes a positive time".into(),
                ));
            }
            if time * rate < 1.0 {
                return Err(err(
                    &at(&v.time).or(sl.span.clone()),
                    "slew.time",
                    format!(
                        "{} s is shorter than one control period (1/{} s): a sampled controller \
                         cannot follow it",
                        g(time),
                        g(rate)
                    ),
                ));
            }
            let start = seconds(&v.start, "start", Some(0.0))?;
            if start + time > duration {
                return Err(err(
                    &at(&v.start).or(at(&v.time)).or(sl.span.clone()),
                    "slew",
                    format!(
                        "the move ends at {} s, after the run's {} s",
                        g(start + time),
                        g(duration)
                    ),
                ));
            }
            Some(Slew {
                from,
                to,
                start,
                time,
            })
        }
    };
    let jet_forces = disturbance
        .as_ref()
        .and_then(|(name, _)| shared.jet_forces.get(name))
        .cloned()
        .unwrap_or_default();
    let disturbance = match disturbance {
        None => ForceSet::none(),
        Some((name, forces)) => ForceSet {
            name,
            forces: forces
                .iter()
                .map(|f| ExternalForce { ramp, ..*f })
                .collect(),
        },
    };
    Ok(Scenario {
        name,
        model_path,
        controller,
        nominal_scale,
        pd: shared.pd,
        smc: shared.smc,
        disturbance,
        settings: Settings {
            duration,
            sampling,
            integrator,
            torque_limit,
            joint_limits,
            initial_state: None,
            record_every: record_every.try_into().unwrap_or(usize::MAX),
            keep_at_most: KEEP_AT_MOST,
        },
        trajectory,
        drives,
        drive_loop,
        slew,
        jet: shared.jet,
        jet_forces,
    })
}

/// Reads a scenario file and resolves its experiments, each layered as built-in defaults,
/// `[defaults]`, the experiment's table, then `overrides`.
pub fn load_scenarios(
    path: &Path,
    overrides: &RawExperiment,
) -> Result<Vec<Scenario>, ScenarioError> {
    let file = path.display().to_string();
    let text = fcm_model::read_source(path, "scenario file", MAX_FILE_BYTES)
        .map_err(|e| ScenarioError(Box::new(e)))?;
    let located = |span: Range<usize>, field: &str, message: String| {
        ScenarioError(Box::new(ModelError::at(&file, &text, span, field, message)))
    };
    let raw: RawScenarioFile = toml::from_str(&text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let mut message = e.message().trim().to_string();
        if message.starts_with("unknown field `control`") {
            // the old model-file tables, moved here under another name
            message.push_str(
                "\nhelp: in a scenario file the controller gains are `[gains.pd]` (kp, kd) and \
                 `[gains.smc]` (lambda, k, phi)",
            );
        }
        located(span, "", message)
    })?;
    let defaults = raw.defaults.clone().map(|d| d.value).unwrap_or_default();
    if let Some(n) = &defaults.name {
        return Err(located(
            n.span.clone().unwrap_or(0..0),
            "defaults.name",
            "a name belongs to one experiment, not to [defaults]".into(),
        ));
    }
    if raw.experiment.is_empty() {
        return Err(ScenarioError(Box::new(ModelError {
            file: file.clone(),
            line: 0,
            column: 0,
            span: None,
            field: String::new(),
            message: "no [[experiment]] tables: nothing to simulate".into(),
            source_text: None,
        })));
    }
    let shared = shared(&raw, &file, &text)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut models = ModelCache::default();
    let mut out: Vec<Scenario> = Vec::new();
    // Table spans cover their headers only: a table's values lie between its header and
    // the next one.
    let gains = raw.gains.as_ref();
    let mut headers: Vec<usize> = raw
        .experiment
        .iter()
        .chain(&raw.defaults)
        .filter_map(|t| t.span.as_ref().map(|s| s.start))
        .chain(
            raw.jet
                .iter()
                .filter_map(|t| t.span.as_ref().map(|s| s.start)),
        )
        .chain(
            gains
                .and_then(|g| g.pd.as_ref())
                .and_then(|t| t.span.as_ref().map(|s| s.start)),
        )
        .chain(
            gains
                .and_then(|g| g.smc.as_ref())
                .and_then(|t| t.span.as_ref().map(|s| s.start)),
        )
        .chain(
            raw.disturbance
                .values()
                .flatten()
                .filter_map(|t| t.span.as_ref().map(|s| s.start)),
        )
        .collect();
    headers.sort_unstable();
    for (i, e) in raw.experiment.iter().enumerate() {
        let layered = defaults.overridden_by(&e.value).overridden_by(overrides);
        let table = e.span.clone().unwrap_or(0..0);
        let end = headers
            .iter()
            .copied()
            .find(|&h| h > table.start)
            .unwrap_or(text.len());
        let origin = Origin {
            file: &file,
            text: &text,
            index: i,
            region: table.start..end,
            table,
        };
        let s = resolve(&layered, base, &mut models, &shared, &origin)?;
        if let Some(j) = out.iter().position(|o| o.name == s.name) {
            let span = layered.name.as_ref().and_then(|n| n.span.clone());
            return Err(origin.error(
                span.as_ref(),
                "name",
                format!("\"{}\" is used twice (also by experiment[{j}])", s.name),
            ));
        }
        out.push(s);
    }
    Ok(out)
}
