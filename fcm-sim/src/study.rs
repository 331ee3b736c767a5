//! Studies over many runs of one experiment: a parameter sweep ([`sweep`], `fcm sweep`)
//! and a Monte Carlo study on randomly perturbed plants ([`montecarlo`], `fcm montecarlo`).
//!
//! Every run gives the same [`Figures`] (max |e|, RMS e and peak |tau| per joint, over every
//! simulated sample) or stops as unstable (the state left the finite numbers). Runs go in
//! parallel over all cores ([`parallel_map`]); the results come back in grid (or run)
//! order whatever the threads did, so the outputs are byte-identical from run to run.
//!
//! Sweep keys ([`Key`]), values in SI units:
//!
//! | key | what | unit |
//! |---|---|---|
//! | `kp`, `kd` (`kp.2` or `kp.pitch`: one joint) | PD gains | N m/rad, N m s/rad |
//! | `lambda`, `k`, `phi` (also per joint) | SMC parameters | 1/s, N m, rad/s |
//! | `control_rate` | the controller's sample rate | Hz |
//! | `exit_velocity` | the jet's exit velocity (its reaction `rho A v^2` follows) | m/s |
//! | `mass.2` (or `mass.pitch`) | a link's mass in the plant, centre of mass and inertia about it kept | kg |
//! | `nominal_scale` | the robust SMC's factor on its model's masses and inertias | 1 |
//!
//! A link's mass, and every Monte Carlo perturbation, changes the plant only: the
//! controller's model stays the nominal one. The plant is then a
//! [`ParametricPlant`] (the generated regressor with
//! other parameters).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use fcm_model::SplitMix64;
use fcm_runtime::model::{self, DOF};

use super::parametric::{LinkInertia, ParametricPlant};
use super::scenario::{ControllerKind, Scenario, MAX_STEPS};
use super::simulate::SimError;

/// The most runs one study makes.
pub const MAX_RUNS: usize = 100_000;

/// A quantity a sweep varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Key {
    /// PD `Kp` of one joint (0-based) or of all.
    Kp(Option<usize>),
    /// PD `Kd`.
    Kd(Option<usize>),
    /// SMC `lambda`.
    Lambda(Option<usize>),
    /// SMC `K`.
    K(Option<usize>),
    /// SMC `phi`.
    Phi(Option<usize>),
    /// Control rate, Hz.
    ControlRate,
    /// The jet's exit velocity, m/s.
    ExitVelocity,
    /// The plant's mass of a link (0-based), kg.
    Mass(usize),
    /// The robust SMC's model factor.
    NominalScale,
}

/// The keys [`Key::parse`] knows, for messages.
pub const KEYS: &str = "kp, kd, lambda, k, phi (each also per joint: kp.2 or kp.<joint name>), \
                        control_rate, exit_velocity, mass.<link>, nominal_scale";

impl Key {
    /// Parses `kp`, `kp.2`, `kp.pitch`, `mass.1`, ...; joints and links are 1-based or named.
    pub fn parse(text: &str) -> Result<Key, String> {
        let (head, joint) = match text.split_once('.') {
            Some((h, j)) => (h, Some(joint_index(j)?)),
            None => (text, None),
        };
        let whole = |k: Key| match joint {
            None => Ok(k),
            Some(_) => Err(format!("`{head}` is not per joint; write `{head}` alone")),
        };
        match head {
            "kp" => Ok(Key::Kp(joint)),
            "kd" => Ok(Key::Kd(joint)),
            "lambda" => Ok(Key::Lambda(joint)),
            "k" => Ok(Key::K(joint)),
            "phi" => Ok(Key::Phi(joint)),
            "control_rate" => whole(Key::ControlRate),
            "exit_velocity" => whole(Key::ExitVelocity),
            "nominal_scale" => whole(Key::NominalScale),
            "mass" => joint
                .map(Key::Mass)
                .ok_or_else(|| "`mass` needs a link: mass.1 or mass.<joint name>".to_string()),
            _ => Err(format!(
                "unknown key `{}`; known: {KEYS}",
                text.chars().take(64).collect::<String>().escape_debug()
            )),
        }
    }

    /// The unit of its values.
    pub fn unit(self) -> &'static str {
        match self {
            Key::Kp(_) => "N m/rad",
            Key::Kd(_) => "N m s/rad",
            Key::Lambda(_) => "1/s",
            Key::K(_) => "N m",
            Key::Phi(_) => "rad/s",
            Key::ControlRate => "Hz",
            Key::ExitVelocity => "m/s",
            Key::Mass(_) => "kg",
            Key::NominalScale => "1",
        }
    }

    /// Whether `self` and `other` set the same quantity (`kp` and `kp.2` both set joint 2's
    /// Kp).
    pub fn overlaps(self, other: Key) -> bool {
        let family = |k: Key| match k {
            Key::Kp(j) => (0, j),
            Key::Kd(j) => (1, j),
            Key::Lambda(j) => (2, j),
            Key::K(j) => (3, j),
            Key::Phi(j) => (4, j),
            Key::ControlRate => (5, None),
            Key::ExitVelocity => (6, None),
            Key::Mass(l) => (7, Some(l)),
            Key::NominalScale => (8, None),
        };
        let ((a, i), (b, j)) = (family(self), family(other));
        a == b && (i.is_none() || j.is_none() || i == j)
    }

    /// Whether the key changes the plant (and so needs a [`ParametricPlant`]).
    pub fn changes_plant(self) -> bool {
        matches!(self, Key::Mass(_))
    }
}

fn joint_index(text: &str) -> Result<usize, String> {
    if let Ok(i) = text.parse::<usize>() {
        if (1..=DOF).contains(&i) {
            return Ok(i - 1);
        }
        return Err(format!(
            "joint {i} does not exist: the model's are 1 to {DOF}"
        ));
    }
    model::JOINT_NAMES
        .iter()
        .position(|n| *n == text)
        .ok_or_else(|| {
            format!(
                "no joint `{}`; the model's are {} (or 1 to {DOF})",
                text.chars().take(64).collect::<String>().escape_debug(),
                model::JOINT_NAMES.join(", ")
            )
        })
}

/// One axis of a sweep: a key and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// As written, e.g. `kp.2`: the CSV column's name.
    pub name: String,
    /// What it sets.
    pub key: Key,
    /// The values, in order.
    pub values: Vec<f64>,
    /// Spaced logarithmically (`:log`): plotted on a log axis.
    pub log: bool,
}

impl Axis {
    /// `name (unit)`, for axis labels.
    pub fn label(&self) -> String {
        format!("{} ({})", self.name, self.key.unit())
    }

    /// Parses `KEY=LO:HI:N` (N values from LO to HI, both included) or `KEY=LO:HI:N:log`
    /// (logarithmically spaced).
    pub fn parse(text: &str) -> Result<Axis, String> {
        let (name, range) = text
            .split_once('=')
            .ok_or_else(|| "expected KEY=LO:HI:N (or KEY=LO:HI:N:log)".to_string())?;
        let key = Key::parse(name.trim())?;
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let log = match parts.get(3) {
            None => false,
            Some(&"log") => true,
            Some(other) => {
                return Err(format!(
                    "the fourth field is `log` or nothing, got `{}`",
                    other.escape_debug()
                ))
            }
        };
        if !(3..=4).contains(&parts.len()) {
            return Err("expected KEY=LO:HI:N (or KEY=LO:HI:N:log)".into());
        }
        let number = |s: &str, what: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{what} `{}` is not a finite number", s.escape_debug()))
        };
        let (lo, hi) = (number(parts[0], "LO")?, number(parts[1], "HI")?);
        let n: usize = parts[2]
            .parse()
            .ok()
            .filter(|n| (1..=MAX_RUNS).contains(n))
            .ok_or_else(|| {
                format!(
                    "N `{}` must be a whole number from 1 to {MAX_RUNS}",
                    parts[2].escape_debug()
                )
            })?;
        if log && !(lo > 0.0 && hi > 0.0) {
            return Err(format!("a log axis needs LO and HI > 0, got {lo} and {hi}"));
        }
        if n == 1 && lo != hi {
            return Err(format!(
                "one value (N = 1) needs LO = HI, got {lo} and {hi}"
            ));
        }
        let values = (0..n)
            .map(|i| {
                if i == 0 {
                    lo
                } else if i == n - 1 {
                    hi
                } else {
                    let u = i as f64 / (n - 1) as f64;
                    if log {
                        10f64.powf(lo.log10() + u * (hi.log10() - lo.log10()))
                    } else {
                        lo + u * (hi - lo)
                    }
                }
            })
            .collect();
        Ok(Axis {
            name: name.trim().to_string(),
            key,
            values,
            log,
        })
    }
}

/// The points of the grid spanned by `axes`, the first axis varying slowest.
pub fn grid(axes: &[Axis]) -> Result<Vec<Vec<f64>>, String> {
    let total = axes
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
        .filter(|&n| n <= MAX_RUNS)
        .ok_or_else(|| format!("the grid has more than {MAX_RUNS} points"))?;
    let mut out = Vec::with_capacity(total);
    for index in 0..total {
        let mut rest = index;
        let mut point = vec![0.0; axes.len()];
        for (a, axis) in axes.iter().enumerate().rev() {
            point[a] = axis.values[rest % axis.values.len()];
            rest /= axis.values.len();
        }
        out.push(point);
    }
    Ok(out)
}

/// What one run gives: per joint, over every simulated sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// `max |q_des - q|`, rad.
    pub max_abs_error: [f64; DOF],
    /// RMS of `q_des - q`, rad.
    pub rms_error: [f64; DOF],
    /// `max |tau|`, N m.
    pub peak_abs_torque: [f64; DOF],
}

/// One run's outcome: its figures, or why it stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Ran to the end.
    Done(Figures),
    /// The state left the finite numbers (the closed loop is unstable there), at this time, s.
    Unstable(f64),
}

/// Maps `f` over `items` on `threads` threads (at least 1); results in the items' order.
pub fn parallel_map<T: Sync, U: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(usize, &T) -> U + Sync,
) -> Vec<U> {
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, U)>> = Mutex::new(Vec::with_capacity(items.len()));
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, items.len().max(1)) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let u = f(i, item);
                done.lock().unwrap_or_else(|e| e.into_inner()).push((i, u));
            });
        }
    });
    let mut done = done.into_inner().unwrap_or_else(|e| e.into_inner());
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, u)| u).collect()
}

/// The number of threads studies use: the machine's cores.
pub fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs `scenario` on `plant` (the generated model itself for `None`), recording nothing
/// but the figures.
pub fn run_once(scenario: &Scenario, plant: Option<&ParametricPlant>) -> Result<Outcome, String> {
    let mut s = scenario.clone();
    s.settings.record_every = usize::MAX;
    let result = match plant {
        None => s.run(|_| {}),
        Some(p) => {
            if s.drive_loop {
                return Err(drive_loop_refusal(&s));
            }
            s.run_on(p, |_| {})
        }
    };
    match result {
        Ok(t) => Ok(Outcome::Done(Figures {
            max_abs_error: core::array::from_fn(|j| t.max_abs_error(j)),
            rms_error: core::array::from_fn(|j| t.rms_error(j)),
            peak_abs_torque: core::array::from_fn(|j| t.peak_abs_torque(j)),
        })),
        Err(SimError::Diverged(t) | SimError::Dynamics(t)) => Ok(Outcome::Unstable(t)),
        Err(SimError::Integrate(crate::integrate::IntegrateError::NotFinite(t))) => {
            Ok(Outcome::Unstable(t))
        }
        Err(e) => Err(format!("experiment `{}`: {e}", s.name)),
    }
}

/// Why a changed plant is not run through the drive trains.
pub fn drive_loop_refusal(s: &Scenario) -> String {
    format!(
        "experiment `{}` runs the drive trains in the loop (plant = \"drives\"); a changed \
         plant is studied on the links alone",
        s.name
    )
}

/// The most integration steps one study takes over all its runs (about an hour of CPU).
pub const MAX_TOTAL_STEPS: f64 = 1e10;

/// Refuses a study of `runs` runs of `scenario` (as changed) over [`MAX_TOTAL_STEPS`].
pub fn check_budget(scenario: &Scenario, runs: usize) -> Result<(), String> {
    let substeps = match scenario.settings.integrator {
        crate::simulate::Integrator::Rk4 { substeps } => f64::from(substeps.max(1)),
        crate::simulate::Integrator::Dopri5(_) => 1.0,
    };
    let steps =
        runs as f64 * scenario.settings.duration * scenario.settings.sampling.rate() * substeps;
    if steps > MAX_TOTAL_STEPS {
        return Err(format!(
            "{runs} runs of `{}` take about {steps:.2e} integration steps; a study takes at \
             most {MAX_TOTAL_STEPS:e} (about an hour of CPU): fewer runs or points, or a \
             shorter --duration",
            scenario.name
        ));
    }
    Ok(())
}

/// Sets `key` to `value` in `scenario` (and, for plant keys, in `plant`).
pub fn apply(
    scenario: &mut Scenario,
    plant: &mut ParametricPlant,
    name: &str,
    key: Key,
    value: f64,
) -> Result<(), String> {
    let bad = |what: &str| Err(format!("{name} = {value}: {what}"));
    if !value.is_finite() {
        return bad("not a finite number");
    }
    let is_pd = scenario.controller == ControllerKind::Pd;
    let set = |a: &mut [f64; DOF], j: Option<usize>| match j {
        Some(j) => a[j] = value,
        None => a.fill(value),
    };
    match key {
        Key::Kp(j) | Key::Kd(j) => {
            let Some(g) = scenario.pd.as_mut().filter(|_| is_pd) else {
                return bad(&format!(
                    "experiment `{}` has no PD controller",
                    scenario.name
                ));
            };
            if value < 0.0 {
                return bad("a gain is not negative");
            }
            set(
                if matches!(key, Key::Kp(_)) {
                    &mut g.kp
                } else {
                    &mut g.kd
                },
                j,
            );
        }
        Key::Lambda(j) | Key::K(j) | Key::Phi(j) => {
            let Some(g) = scenario.smc.as_mut().filter(|_| !is_pd) else {
                return bad(&format!(
                    "experiment `{}` has no sliding-mode controller",
                    scenario.name
                ));
            };
            match key {
                Key::K(_) if value < 0.0 => return bad("K is not negative"),
                Key::Lambda(_) | Key::Phi(_) if value <= 0.0 => {
                    return bad("lambda and phi are positive")
                }
                _ => {}
            }
            set(
                match key {
                    Key::Lambda(_) => &mut g.lambda,
                    Key::K(_) => &mut g.k,
                    _ => &mut g.phi,
                },
                j,
            );
        }
        Key::ControlRate => {
            if value <= 0.0 {
                return bad("a rate is positive");
            }
            let duration = scenario.settings.duration;
            if duration * value < 1.0 {
                return bad(&format!(
                    "a control period (1/{value} s) is longer than the run ({duration} s)"
                ));
            }
            let substeps = match scenario.settings.integrator {
                crate::simulate::Integrator::Rk4 { substeps } => f64::from(substeps.max(1)),
                crate::simulate::Integrator::Dopri5(_) => 1.0,
            };
            let steps = duration * value * substeps;
            if steps > MAX_STEPS as f64 {
                return bad(&format!(
                    "{steps} integration steps in {duration} s; at most {MAX_STEPS}"
                ));
            }
            let top = scenario
                .trajectory
                .iter()
                .flat_map(|m| m.0.iter())
                .map(|s| s.omega / (2.0 * core::f64::consts::PI))
                .fold(0.0, f64::max);
            if top >= value / 2.0 {
                return bad(&format!(
                    "the trajectory has a {top} Hz term, at or above half this rate: the \
                     controller's samples would alias it"
                ));
            }
            scenario.settings.sampling = match scenario.settings.sampling {
                crate::simulate::Sampling::ZeroOrderHold(_) => {
                    crate::simulate::Sampling::ZeroOrderHold(value)
                }
                crate::simulate::Sampling::Continuous(_) => {
                    crate::simulate::Sampling::Continuous(value)
                }
            };
        }
        Key::ExitVelocity => {
            let Some(jet) = scenario
                .jet
                .as_mut()
                .filter(|_| !scenario.jet_forces.is_empty())
            else {
                return bad(&format!(
                    "experiment `{}` has no jet (a force with magnitude = \"jet\")",
                    scenario.name
                ));
            };
            if value < 0.0 {
                return bad("a speed is not negative");
            }
            jet.exit_velocity = value;
            let f = jet.force();
            if f > 1e9 {
                return bad(&format!("the jet's reaction is {f} N; at most 1e9 N"));
            }
            for &i in &scenario.jet_forces {
                scenario.disturbance.forces[i].magnitude = f;
            }
        }
        Key::Mass(k) => {
            if value <= 0.0 {
                return bad("a mass is positive");
            }
            let mut link = plant.link(k);
            link.mass = value;
            plant.set_link(k, &link);
        }
        Key::NominalScale => {
            if scenario.controller != ControllerKind::SmcRobust {
                return bad(&format!(
                    "experiment `{}` is not a robust SMC (its model is the plant's)",
                    scenario.name
                ));
            }
            if !(value > 0.0 && value <= 100.0) {
                return bad("the factor is positive and at most 100");
            }
            scenario.nominal_scale = value;
        }
    }
    Ok(())
}

/// Runs `scenario` at every point of the grid of `axes`; the outcomes in grid order
/// ([`grid`]).
pub fn sweep(
    scenario: &Scenario,
    axes: &[Axis],
    threads: usize,
) -> Result<Vec<(Vec<f64>, Outcome)>, String> {
    let plant_changes = axes.iter().any(|a| a.key.changes_plant());
    if plant_changes && scenario.drive_loop {
        return Err(drive_loop_refusal(scenario));
    }
    let runs = grid(axes)?.len();
    // the budget at the grid's largest rate (a control_rate axis changes it)
    let mut widest = scenario.clone();
    if let Some(a) = axes.iter().find(|a| a.key == Key::ControlRate) {
        let top = a.values.iter().copied().fold(0.0, f64::max);
        let mut plant = ParametricPlant::nominal();
        apply(&mut widest, &mut plant, &a.name, a.key, top)?;
    }
    check_budget(&widest, runs)?;
    sweep_with(
        &(scenario.clone(), ParametricPlant::nominal()),
        axes,
        threads,
        |(s, p), axis, v| apply(s, p, &axis.name, axis.key, v),
        |(s, p)| run_once(s, plant_changes.then_some(p)),
    )
}

/// The sweep of any case `base`: for each grid point, a copy of `base` with each axis's
/// value set by `apply` (every point is set, and so checked, before any runs), then `run`
/// on [`parallel_map`]; the results in grid order.
pub fn sweep_with<S: Clone + Sync, T: Send>(
    base: &S,
    axes: &[Axis],
    threads: usize,
    apply: impl Fn(&mut S, &Axis, f64) -> Result<(), String>,
    run: impl Fn(&S) -> Result<T, String> + Sync,
) -> Result<Vec<(Vec<f64>, T)>, String> {
    let points = grid(axes)?;
    let mut cases = Vec::with_capacity(points.len());
    for p in &points {
        let mut case = base.clone();
        for (axis, &v) in axes.iter().zip(p) {
            apply(&mut case, axis, v)?;
        }
        cases.push(case);
    }
    let results = parallel_map(&cases, threads, |_, case| run(case));
    points
        .into_iter()
        .zip(results)
        .map(|(p, r)| {
            let at = || {
                axes.iter()
                    .zip(&p)
                    .map(|(a, v)| format!("{} = {v}", a.name))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            match r {
                Ok(r) => Ok((p, r)),
                Err(e) => Err(format!("at {}: {e}", at())),
            }
        })
        .collect()
}

/// The relative (or, for the centre of mass, absolute) half-widths of a Monte Carlo
/// study's uniform perturbations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Uncertainty {
    /// Each link's mass times `1 + u`, `u` uniform in `[-masses, masses]`.
    pub masses: f64,
    /// Each link's inertia about its centre of mass times `1 + u`, `u` in `[-inertias, inertias]`
    /// (one factor per link: the tensor stays positive definite).
    pub inertias: f64,
    /// Each coordinate of each link's centre of mass plus `u`, m, `u` in `[-com, com]`.
    pub com: f64,
}

impl Uncertainty {
    /// Parses `masses=±20%,inertias=±20%,com=±5mm` (`+-` for `±`; any subset; a length with
    /// its unit for `com`).
    pub fn parse(text: &str) -> Result<Uncertainty, String> {
        let mut u = Uncertainty::default();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| format!("`{}`: expected KEY=±VALUE", item.escape_debug()))?;
            let v = value
                .trim()
                .trim_start_matches('±')
                .trim_start_matches("+-")
                .trim();
            let fraction = |v: &str| -> Result<f64, String> {
                let x = v
                    .strip_suffix('%')
                    .and_then(|n| n.trim().parse::<f64>().ok())
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        format!(
                            "{key} = `{}`: expected a percentage such as ±20%",
                            v.escape_debug()
                        )
                    })?;
                if !(0.0..100.0).contains(&x) {
                    return Err(format!(
                        "{key} = {x}%: at least 0 and below 100 % (a mass or inertia stays positive)"
                    ));
                }
                Ok(x / 100.0)
            };
            match key.trim() {
                "masses" => u.masses = fraction(v)?,
                "inertias" => u.inertias = fraction(v)?,
                "com" => {
                    let q = fcm_model::parse_quantity(v)
                        .ok()
                        .filter(|q| q.dimension == fcm_model::Dimension::LENGTH)
                        .map(|q| q.to_si_f64())
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            format!(
                                "com = `{}`: expected a length such as ±5mm",
                                v.escape_debug()
                            )
                        })?;
                    if !(0.0..=1.0).contains(&q) {
                        return Err(format!("com = {q} m: from 0 to 1 m"));
                    }
                    u.com = q;
                }
                other => {
                    return Err(format!(
                        "unknown uncertainty `{}`; known: masses, inertias, com",
                        other.escape_debug()
                    ))
                }
            }
        }
        Ok(u)
    }
}

/// One perturbed plant of a Monte Carlo study: the factors and shifts drawn, per link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    /// Mass factors `1 + u`.
    pub mass: [f64; DOF],
    /// Inertia factors `1 + u`.
    pub inertia: [f64; DOF],
    /// Centre-of-mass shifts, m, link frame.
    pub com: [[f64; 3]; DOF],
}

impl Draw {
    /// Run `run`'s draw from `seed`: its own stream, so that a run's plant does not depend on
    /// the other runs or on the order the threads take them in.
    pub fn new(u: &Uncertainty, seed: u64, run: u64) -> Draw {
        let mut rng =
            SplitMix64::new(seed ^ run.wrapping_add(1).wrapping_mul(0xD1B5_4A32_D192_ED03));
        let mut d = Draw {
            mass: [1.0; DOF],
            inertia: [1.0; DOF],
            com: [[0.0; 3]; DOF],
        };
        for k in 0..DOF {
            d.mass[k] = 1.0 + u.masses * rng.uniform(-1.0, 1.0);
            d.inertia[k] = 1.0 + u.inertias * rng.uniform(-1.0, 1.0);
            for c in &mut d.com[k] {
                *c = u.com * rng.uniform(-1.0, 1.0);
            }
        }
        d
    }

    /// The nominal plant perturbed by this draw (a link without mass keeps its parameters).
    pub fn plant(&self) -> ParametricPlant {
        let mut p = ParametricPlant::nominal();
        for k in 0..DOF {
            let l = p.link(k);
            if l.mass <= 0.0 {
                continue;
            }
            let moved = LinkInertia {
                mass: l.mass * self.mass[k],
                com: core::array::from_fn(|i| l.com[i] + self.com[k][i]),
                inertia: l.inertia.map(|r| r.map(|x| x * self.inertia[k])),
            };
            p.set_link(k, &moved);
        }
        p
    }
}

/// Runs `scenario` on `runs` plants perturbed by `u` (draws from `seed`), the controller's
/// model nominal; the draws and outcomes in run order.
pub fn montecarlo(
    scenario: &Scenario,
    u: &Uncertainty,
    runs: usize,
    seed: u64,
    threads: usize,
) -> Result<Vec<(Draw, Outcome)>, String> {
    if !(1..=MAX_RUNS).contains(&runs) {
        return Err(format!("--runs {runs}: from 1 to {MAX_RUNS}"));
    }
    if scenario.drive_loop {
        return Err(drive_loop_refusal(scenario));
    }
    check_budget(scenario, runs)?;
    let draws: Vec<Draw> = (0..runs as u64).map(|r| Draw::new(u, seed, r)).collect();
    let outcomes = parallel_map(&draws, threads, |_, d| run_once(scenario, Some(&d.plant())));
    draws
        .into_iter()
        .zip(outcomes)
        .map(|(d, o)| o.map(|o| (d, o)))
        .collect()
}

/// The `p`-th percentile (0 to 100) of `values` by the nearest-rank method (the smallest
/// value with at least `p` % of the values at or below it); NaN for none.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    // p n / 100 rather than (p / 100) n: 7 % of 100 values is rank 7 exactly
    let rank = (p * v.len() as f64 / 100.0).ceil().max(1.0) as usize;
    v[rank.min(v.len()) - 1]
}

/// The CSV columns of a run's figures, per joint, with units.
pub fn figure_columns() -> Vec<String> {
    let mut out = Vec::new();
    for name in model::JOINT_NAMES {
        out.push(format!("max_abs_e_{name}_rad"));
        out.push(format!("rms_e_{name}_rad"));
        out.push(format!("peak_abs_tau_{name}_Nm"));
    }
    out.push("unstable_at_s".into());
    out
}

/// A run's cells for [`figure_columns`]: empty figures and the time for an unstable run.
pub fn figure_cells(o: &Outcome) -> Vec<String> {
    let mut out = Vec::new();
    match o {
        Outcome::Done(f) => {
            for j in 0..DOF {
                out.push(format!("{:e}", f.max_abs_error[j]));
                out.push(format!("{:e}", f.rms_error[j]));
                out.push(format!("{:e}", f.peak_abs_torque[j]));
            }
            out.push(String::new());
        }
        Outcome::Unstable(t) => {
            out.extend((0..3 * DOF).map(|_| String::new()));
            out.push(format!("{t:e}"));
        }
    }
    out
}

/// The sweep's CSV: one row per grid point.
pub fn sweep_csv(axes: &[Axis], rows: &[(Vec<f64>, Outcome)]) -> String {
    let mut header: Vec<String> = axes.iter().map(|a| a.name.clone()).collect();
    header.extend(figure_columns());
    let mut out = header.join(",") + "\n";
    for (p, o) in rows {
        let mut cells: Vec<String> = p.iter().map(|v| format!("{v:e}")).collect();
        cells.extend(figure_cells(o));
        out += &(cells.join(",") + "\n");
    }
    out
}

/// The Monte Carlo study's CSV: one row per run, its draw and its figures.
pub fn montecarlo_csv(rows: &[(Draw, Outcome)]) -> String {
    let mut header = vec!["run".to_string()];
    for k in 1..=DOF {
        header.push(format!("mass_factor_{k}"));
        header.push(format!("inertia_factor_{k}"));
        for axis in ["x", "y", "z"] {
            header.push(format!("com_shift_{k}_{axis}_m"));
        }
    }
    header.extend(figure_columns());
    let mut out = header.join(",") + "\n";
    for (r, (d, o)) in rows.iter().enumerate() {
        let mut cells = vec![r.to_string()];
        for k in 0..DOF {
            cells.push(format!("{:e}", d.mass[k]));
            cells.push(format!("{:e}", d.inertia[k]));
            cells.extend(d.com[k].iter().map(|c| format!("{c:e}")));
        }
        cells.extend(figure_cells(o));
        out += &(cells.join(",") + "\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_with_exact_ends() {
        let a = Axis::parse("phi=1e-4:1:5:log").unwrap();
        assert_eq!(a.values.len(), 5);
        assert_eq!(a.values[0], 1e-4);
        assert_eq!(a.values[4], 1.0);
        assert!((a.values[1] - 1e-3).abs() < 1e-18);
        let b = Axis::parse("kp.2=0:10:3").unwrap();
        assert_eq!(b.key, Key::Kp(Some(1)));
        assert_eq!(b.values, vec![0.0, 5.0, 10.0]);
        for bad in [
            "kp",
            "kp=1:2",
            "kp=1:2:0",
            "kp=a:2:3",
            "kp=1:2:3:lin",
            "phi=0:1:3:log",
            "kp.9=1:2:2",
            "mass=1:2:2",
            "speed=1:2:2",
            "kp=1:2:1",
            "kp=nan:1:2",
        ] {
            assert!(Axis::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn overlapping_keys_are_found() {
        let k = |t: &str| Key::parse(t).unwrap();
        assert!(k("kp").overlaps(k("kp.2")));
        assert!(k("kp.pitch").overlaps(k("kp.2")));
        assert!(!k("kp.1").overlaps(k("kp.2")));
        assert!(!k("kp").overlaps(k("kd")));
        assert!(k("mass.1").overlaps(k("mass.1")) && !k("mass.1").overlaps(k("mass.2")));
    }

    #[test]
    fn grid_varies_the_last_axis_fastest() {
        let a = Axis::parse("kp=1:2:2").unwrap();
        let b = Axis::parse("kd=3:5:3").unwrap();
        let g = grid(&[a, b]).unwrap();
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], vec![1.0, 3.0]);
        assert_eq!(g[1], vec![1.0, 4.0]);
        assert_eq!(g[5], vec![2.0, 5.0]);
    }

    #[test]
    fn parallel_map_keeps_the_order() {
        let items: Vec<u64> = (0..1000).collect();
        let out = parallel_map(&items, 4, |i, x| (i as u64) * 2 + x);
        assert_eq!(out, (0..1000).map(|x| 3 * x).collect::<Vec<_>>());
    }

    #[test]
    fn uncertainty_parses_and_refuses() {
        let u = Uncertainty::parse("masses=±20%,inertias=+-10%,com=±5mm").unwrap();
        assert_eq!(u.masses, 0.2);
        assert_eq!(u.inertias, 0.1);
        assert!((u.com - 0.005).abs() < 1e-18);
        for bad in ["masses=120%", "masses=20", "com=5 kg", "speed=1%", "masses"] {
            assert!(Uncertainty::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn draws_are_reproducible_and_within_bounds() {
        let u = Uncertainty {
            masses: 0.2,
            inertias: 0.2,
            com: 0.005,
        };
        assert_eq!(Draw::new(&u, 7, 3), Draw::new(&u, 7, 3));
        assert_ne!(Draw::new(&u, 7, 3), Draw::new(&u, 8, 3));
        for r in 0..500 {
            let d = Draw::new(&u, 1, r);
            for k in 0..DOF {
                assert!((0.8..=1.2).contains(&d.mass[k]));
                assert!((0.8..=1.2).contains(&d.inertia[k]));
                assert!(d.com[k].iter().all(|c| c.abs() <= 0.005));
            }
        }
        let none = Draw::new(&Uncertainty::default(), 1, 0).plant();
        for (a, b) in none.pi.iter().zip(&ParametricPlant::nominal().pi) {
            assert!((a - b).abs() <= 1e-15 * b.abs().max(1.0), "{a} {b}");
        }
    }

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 5.0);
        assert_eq!(percentile(&v, 95.0), 10.0);
        assert_eq!(percentile(&v, 0.0), 1.0);
        let hundred: Vec<f64> = (1..=100).map(f64::from).collect();
        for p in 1..=100 {
            assert_eq!(percentile(&hundred, f64::from(p)), f64::from(p));
        }
        assert_eq!(percentile(&v, 100.0), 10.0);
        assert!(percentile(&[], 50.0).is_nan());
    }
}
