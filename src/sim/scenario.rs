//! Scenario files: the experiments `fcm simulate` runs (`models/scenarios.toml`).
//!
//! A scenario file has an optional `[defaults]` table and one `[[experiment]]` table per
//! experiment, with the same fields (all optional except an experiment's `name`). A field
//! not given takes the `[defaults]` value, else the built-in default below (the paper's
//! Section 5 set-up); command-line options override both.
//!
//! | field           | values                                   | default            |
//! |-----------------|------------------------------------------|--------------------|
//! | `name`          | identifier, names the CSV                | (required)         |
//! | `model`         | model file, relative to the scenario file| `"fcm.toml"`       |
//! | `controller`    | `"pd"`, `"smc"`, `"smc_robust"`          | `"pd"`             |
//! | `nominal_scale` | factor on masses and inertias (SMC)      | `1` (`smc`), `0.8` (`smc_robust`) |
//! | `disturbance`   | `"none"`, `"physical"`, `"paper"`        | `"none"`           |
//! | `jet_ramp`      | `"none"`, `"linear"`, `"smoothstep"`     | `"none"`           |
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
//! | `trajectory`    | per joint `{ amplitude, frequency, phase, offset }` | paper Section 5 |
//!
//! The trajectory of joint `j` is `offset + amplitude sin(2 pi frequency t + phase)`; the
//! paper's `theta1 = 0.1 sin(pi t)`, `theta2 = 0.1 cos(pi t)` is amplitude `"0.1 rad"`,
//! frequency `"0.5 Hz"`, phases `"0 deg"` and `"90 deg"`.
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
use std::path::{Path, PathBuf};

use fcm_codegen::units::{parse_quantity, Dimension};
use fcm_runtime::control::{PdGains, SmcGains};
use fcm_runtime::model::{self, DOF};

use super::integrate::Dopri5Options;
use super::jet::{DisturbanceModel, Jet, Ramp};
use super::simulate::{
    self, CannonPlant, Integrator, JetDisturbance, PdController, Sampling, Settings, SmcController,
};
use super::trace::Trace;

/// The controller of an experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ControllerKind {
    /// PD, paper Eq. 11.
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

/// The paper's Section 5 trajectory: `theta1 = 0.1 sin(pi t)`, `theta2 = 0.1 cos(pi t)`.
pub fn paper_trajectory() -> [Sinusoid; DOF] {
    let pi = core::f64::consts::PI;
    core::array::from_fn(|j| Sinusoid {
        amplitude: 0.1,
        omega: pi,
        phase: if j == 1 { pi / 2.0 } else { 0.0 },
        offset: 0.0,
    })
}

/// The setpoint of a per-joint sinusoidal trajectory at `t`.
pub fn setpoint<const N: usize>(traj: &[Sinusoid; N], t: f64) -> simulate::Setpoint<N> {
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
    /// The model file the gains and jet came from.
    pub model_path: PathBuf,
    /// Controller.
    pub controller: ControllerKind,
    /// SMC's factor on the nominal masses and inertias.
    pub nominal_scale: f64,
    /// PD gains of the model file.
    pub pd: Option<PdGains<f64>>,
    /// SMC parameters of the model file.
    pub smc: Option<SmcGains<f64>>,
    /// The jet (its model is `none` without a disturbance).
    pub jet: Jet,
    /// Loop settings.
    pub settings: Settings<DOF>,
    /// Desired trajectory.
    pub trajectory: [Sinusoid; DOF],
}

impl Scenario {
    /// Runs the experiment; `progress` gets the samples done.
    pub fn run(&self, progress: impl FnMut(u64)) -> Result<Trace, simulate::SimError> {
        let traj = self.trajectory;
        let trajectory = move |t: f64| setpoint(&traj, t);
        let disturbance = JetDisturbance(self.jet);
        let run = match self.controller {
            ControllerKind::Pd => {
                let gains = self.pd.ok_or_else(|| missing(&self.name, "pd"))?;
                simulate::simulate(
                    &CannonPlant,
                    &PdController(gains),
                    &disturbance,
                    trajectory,
                    &self.settings,
                    progress,
                )?
            }
            ControllerKind::Smc | ControllerKind::SmcRobust => {
                let gains = self.smc.ok_or_else(|| missing(&self.name, "smc"))?;
                let c = SmcController {
                    gains,
                    nominal_scale: self.nominal_scale,
                    knows_disturbance: self.controller == ControllerKind::Smc,
                };
                simulate::simulate(
                    &CannonPlant,
                    &c,
                    &disturbance,
                    trajectory,
                    &self.settings,
                    progress,
                )?
            }
        };
        Ok(Trace::from_run(
            &self.name,
            self.controller.name(),
            self.jet.model.name(),
            &model::JOINT_NAMES,
            &run,
        ))
    }

    /// Number of control samples (rows) the run records.
    pub fn samples(&self) -> u64 {
        (self.settings.duration * self.settings.sampling.rate()).round() as u64 + 1
    }
}

fn missing(name: &str, table: &str) -> simulate::SimError {
    simulate::SimError::Settings(format!(
        "experiment `{name}`: the model file has no [control.{table}] gains"
    ))
}

/// One layer of experiment settings as written (a `[defaults]` table, an `[[experiment]]`
/// table, or the command-line overrides).
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawExperiment {
    /// See the module docs for every field.
    pub name: Option<String>,
    #[allow(missing_docs)]
    pub model: Option<String>,
    #[allow(missing_docs)]
    pub controller: Option<String>,
    #[allow(missing_docs)]
    pub nominal_scale: Option<f64>,
    #[allow(missing_docs)]
    pub disturbance: Option<String>,
    #[allow(missing_docs)]
    pub jet_ramp: Option<String>,
    #[allow(missing_docs)]
    pub jet_ramp_time: Option<String>,
    #[allow(missing_docs)]
    pub duration: Option<String>,
    #[allow(missing_docs)]
    pub control_rate: Option<String>,
    #[allow(missing_docs)]
    pub control: Option<String>,
    #[allow(missing_docs)]
    pub integrator: Option<String>,
    #[allow(missing_docs)]
    pub substeps: Option<u32>,
    #[allow(missing_docs)]
    pub rtol: Option<f64>,
    #[allow(missing_docs)]
    pub atol: Option<f64>,
    #[allow(missing_docs)]
    pub max_step: Option<String>,
    #[allow(missing_docs)]
    pub torque_limit: Option<Vec<String>>,
    #[allow(missing_docs)]
    pub joint_limits: Option<bool>,
    #[allow(missing_docs)]
    pub trajectory: Option<Vec<RawSinusoid>>,
}

/// One joint of a trajectory as written.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSinusoid {
    /// Angle, e.g. `"0.1 rad"` (default 0).
    pub amplitude: Option<String>,
    /// Rate, e.g. `"0.5 Hz"` (default 0).
    pub frequency: Option<String>,
    /// Angle (default 0).
    pub phase: Option<String>,
    /// Angle (default 0).
    pub offset: Option<String>,
}

impl RawExperiment {
    /// `self` with every field that `over` sets replaced by `over`'s.
    pub fn overridden_by(&self, over: &RawExperiment) -> RawExperiment {
        macro_rules! pick {
            ($($f:ident),*) => { RawExperiment { $($f: over.$f.clone().or_else(|| self.$f.clone())),* } };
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
            trajectory
        )
    }
}

/// A scenario file as written.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenarioFile {
    /// Values for every experiment.
    #[serde(default)]
    pub defaults: RawExperiment,
    /// The experiments, in order.
    #[serde(default)]
    pub experiment: Vec<RawExperiment>,
}

/// A problem in a scenario file (or on the command line), with its location.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenarioError(pub String);

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ScenarioError {}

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
    if !(v.is_finite() && v >= 0.0) {
        return Err(format!(
            "a frequency must be finite and not negative, got \"{text}\""
        ));
    }
    Ok(v * scale)
}

/// Parses a quantity of `dimension` (e.g. `"10 s"`, `"0.1 ms"`, `"90 deg"`) to SI.
pub fn parse_si(text: &str, dimension: Dimension, example: &str) -> Result<f64, String> {
    let q = parse_quantity(text).map_err(|e| format!("{e} in \"{text}\" (e.g. \"{example}\")"))?;
    if q.dimension != dimension {
        return Err(format!(
            "\"{text}\" is not a {} (e.g. \"{example}\")",
            dimension
                .name()
                .unwrap_or("quantity of the expected dimension")
        ));
    }
    Ok(q.to_si_f64())
}

/// What a scenario resolves against: the model files it names, loaded once.
#[derive(Debug, Default)]
pub struct ModelCache(BTreeMap<PathBuf, fcm_codegen::model::Model>);

impl ModelCache {
    fn get(&mut self, path: &Path) -> Result<&fcm_codegen::model::Model, String> {
        if !self.0.contains_key(path) {
            let m = fcm_codegen::model::load_model(path).map_err(|e| e.to_string())?;
            for w in &m.warnings {
                eprintln!("{w}");
            }
            self.0.insert(path.to_path_buf(), m);
        }
        Ok(&self.0[path])
    }
}

fn array<const N: usize>(v: &[f64], what: &str) -> Result<[f64; N], String> {
    v.try_into()
        .map_err(|_| format!("{what} has {} values for {N} joints", v.len()))
}

/// Resolves one experiment: built-in defaults, then `raw` (already layered), against the
/// model files under `base` (the scenario file's folder). `at` names the place in messages.
pub fn resolve(
    raw: &RawExperiment,
    base: &Path,
    models: &mut ModelCache,
    at: &str,
) -> Result<Scenario, ScenarioError> {
    let err = |field: &str, msg: String| ScenarioError(format!("{at}, field `{field}`: {msg}"));
    let name = raw
        .name
        .clone()
        .ok_or_else(|| err("name", "missing; every experiment needs a name".into()))?;
    let ok_name = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !ok_name {
        return Err(err(
            "name",
            format!("\"{name}\" must be letters, digits, `_` or `-` (it names a file)"),
        ));
    }
    let at = format!("{at} (`{name}`)");
    let err = |field: &str, msg: String| ScenarioError(format!("{at}, field `{field}`: {msg}"));

    let model_path = base.join(raw.model.as_deref().unwrap_or("fcm.toml"));
    let model = models.get(&model_path).map_err(|e| err("model", e))?;
    if model.chain.name != model::MODEL_NAME || model.chain.dof() != DOF {
        return Err(err(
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

    let controller = match raw.controller.as_deref() {
        None => ControllerKind::Pd,
        Some(c) => ControllerKind::parse(c).ok_or_else(|| {
            err(
                "controller",
                format!("unknown controller \"{c}\"; expected pd, smc or smc_robust"),
            )
        })?,
    };
    let nominal_scale = raw.nominal_scale.unwrap_or(match controller {
        ControllerKind::SmcRobust => 0.8,
        _ => 1.0,
    });
    if !(nominal_scale.is_finite() && nominal_scale > 0.0) {
        return Err(err(
            "nominal_scale",
            format!("must be positive, got {nominal_scale}"),
        ));
    }
    let control = model.control.as_ref();
    let pd = match control.and_then(|c| c.pd.as_ref()) {
        Some(g) => Some(PdGains {
            kp: array(&g.kp, "kp").map_err(|e| err("model", e))?,
            kd: array(&g.kd, "kd").map_err(|e| err("model", e))?,
        }),
        None => None,
    };
    let smc = match control.and_then(|c| c.smc.as_ref()) {
        Some(g) => Some(SmcGains {
            lambda: array(&g.lambda, "lambda").map_err(|e| err("model", e))?,
            k: array(&g.k, "k").map_err(|e| err("model", e))?,
            phi: array(&g.phi, "phi").map_err(|e| err("model", e))?,
        }),
        None => None,
    };
    let (needs, has) = match controller {
        ControllerKind::Pd => ("pd", pd.is_some()),
        _ => ("smc", smc.is_some()),
    };
    if !has {
        return Err(err(
            "controller",
            format!(
                "{} has no [control.{needs}] table for controller \"{}\"",
                model_path.display(),
                controller.name()
            ),
        ));
    }

    let disturbance = match raw.disturbance.as_deref() {
        None => DisturbanceModel::None,
        Some(d) => DisturbanceModel::parse(d).ok_or_else(|| {
            err(
                "disturbance",
                format!("unknown disturbance \"{d}\"; expected none, physical or paper"),
            )
        })?,
    };
    let force = match (&model.jet, disturbance) {
        (_, DisturbanceModel::None) => 0.0,
        (Some(j), _) => j.reaction_force(),
        (None, _) => {
            return Err(err(
                "disturbance",
                format!("{} has no [jet] table", model_path.display()),
            ))
        }
    };
    let ramp_time = match raw.jet_ramp_time.as_deref() {
        None => 0.5,
        Some(t) => parse_si(t, Dimension::TIME, "0.5 s").map_err(|e| err("jet_ramp_time", e))?,
    };
    let ramp = match raw.jet_ramp.as_deref() {
        None | Some("none") => Ramp::None,
        Some("linear") => Ramp::Linear { time: ramp_time },
        Some("smoothstep") => Ramp::Smoothstep { time: ramp_time },
        Some(r) => {
            return Err(err(
                "jet_ramp",
                format!("unknown ramp \"{r}\"; expected none, linear or smoothstep"),
            ))
        }
    };

    let duration = match raw.duration.as_deref() {
        None => 10.0,
        Some(t) => parse_si(t, Dimension::TIME, "10 s").map_err(|e| err("duration", e))?,
    };
    if duration < 0.0 {
        return Err(err("duration", "must not be negative".into()));
    }
    let rate = match raw.control_rate.as_deref() {
        None => 10_000.0,
        Some(r) => parse_rate(r).map_err(|e| err("control_rate", e))?,
    };
    let sampling = match raw.control.as_deref() {
        None | Some("zero_order_hold") => Sampling::ZeroOrderHold(rate),
        Some("continuous") => Sampling::Continuous(rate),
        Some(c) => {
            return Err(err(
                "control",
                format!("unknown sampling \"{c}\"; expected zero_order_hold or continuous"),
            ))
        }
    };
    let integrator = match raw.integrator.as_deref() {
        None | Some("rk4") => {
            let substeps = raw.substeps.unwrap_or(1);
            if substeps == 0 {
                return Err(err("substeps", "must be at least 1".into()));
            }
            Integrator::Rk4 { substeps }
        }
        Some("dopri5") => {
            let mut o = Dopri5Options {
                rtol: raw.rtol.unwrap_or(1e-10),
                atol: raw.atol.unwrap_or(1e-12),
                ..Dopri5Options::default()
            };
            if !(o.rtol > 0.0 && o.atol > 0.0) {
                return Err(err("rtol", "rtol and atol must be positive".into()));
            }
            if let Some(m) = raw.max_step.as_deref() {
                o.max_step =
                    parse_si(m, Dimension::TIME, "0.1 ms").map_err(|e| err("max_step", e))?;
            }
            Integrator::Dopri5(o)
        }
        Some(i) => {
            return Err(err(
                "integrator",
                format!("unknown integrator \"{i}\"; expected rk4 or dopri5"),
            ))
        }
    };
    let torque_limit = match &raw.torque_limit {
        None => None,
        Some(v) => {
            let vals: Vec<f64> = v
                .iter()
                .map(|t| parse_si(t, Dimension::TORQUE, "50 N m"))
                .collect::<Result<_, _>>()
                .map_err(|e| err("torque_limit", e))?;
            Some(array(&vals, "torque_limit").map_err(|e| err("torque_limit", e))?)
        }
    };
    let joint_limits = raw
        .joint_limits
        .unwrap_or(false)
        .then_some(model::JOINT_LIMITS);
    let trajectory = match &raw.trajectory {
        None => paper_trajectory(),
        Some(v) => {
            if v.len() != DOF {
                return Err(err(
                    "trajectory",
                    format!("has {} joints; the model has {DOF}", v.len()),
                ));
            }
            let mut out = paper_trajectory();
            for (j, s) in v.iter().enumerate() {
                let angle = |x: &Option<String>, f: &str| -> Result<f64, ScenarioError> {
                    match x {
                        None => Ok(0.0),
                        Some(t) => parse_si(t, Dimension::ANGLE, "0.1 rad")
                            .map_err(|e| err(&format!("trajectory[{j}].{f}"), e)),
                    }
                };
                let frequency = match &s.frequency {
                    None => 0.0,
                    Some(t) => {
                        parse_hz(t).map_err(|e| err(&format!("trajectory[{j}].frequency"), e))?
                    }
                };
                out[j] = Sinusoid {
                    amplitude: angle(&s.amplitude, "amplitude")?,
                    omega: 2.0 * core::f64::consts::PI * frequency,
                    phase: angle(&s.phase, "phase")?,
                    offset: angle(&s.offset, "offset")?,
                };
            }
            out
        }
    };
    Ok(Scenario {
        name,
        model_path,
        controller,
        nominal_scale,
        pd,
        smc,
        jet: Jet {
            force,
            ramp,
            model: disturbance,
        },
        settings: Settings {
            duration,
            sampling,
            integrator,
            torque_limit,
            joint_limits,
            initial_state: None,
        },
        trajectory,
    })
}

/// Reads a scenario file and resolves its experiments, each layered as built-in defaults,
/// `[defaults]`, the experiment's table, then `overrides`.
pub fn load_scenarios(
    path: &Path,
    overrides: &RawExperiment,
) -> Result<Vec<Scenario>, ScenarioError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ScenarioError(format!("{file}: cannot read the scenario file: {e}")))?;
    let raw: RawScenarioFile =
        toml::from_str(&text).map_err(|e| ScenarioError(format!("{file}: {e}")))?;
    if raw.defaults.name.is_some() {
        return Err(ScenarioError(format!(
            "{file}: [defaults], field `name`: a name belongs to one experiment"
        )));
    }
    if raw.experiment.is_empty() {
        return Err(ScenarioError(format!("{file}: no [[experiment]] tables")));
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let mut models = ModelCache::default();
    let mut out: Vec<Scenario> = Vec::new();
    for (i, e) in raw.experiment.iter().enumerate() {
        let layered = raw.defaults.overridden_by(e).overridden_by(overrides);
        let s = resolve(
            &layered,
            base,
            &mut models,
            &format!("{file}: experiment[{i}]"),
        )?;
        if out.iter().any(|o| o.name == s.name) {
            return Err(ScenarioError(format!(
                "{file}: experiment[{i}], field `name`: \"{}\" is used twice",
                s.name
            )));
        }
        out.push(s);
    }
    Ok(out)
}
