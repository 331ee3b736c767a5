//! The simulator: the paper's experiments on the generated model (`fcm simulate`).
//!
//! [`scenario`] reads the experiments of `models/scenarios.toml` (PD and SMC, without and
//! with the water jet, and a robust SMC), [`simulate`] runs each closed loop (controller
//! sampled with zero-order hold, plant integrated by [`integrate`]'s RK4 or Dormand-Prince,
//! the jet of [`jet`] as the disturbance), and [`run`] writes one CSV per experiment
//! ([`csv`]), the figures ([`plot`]) and the summary table ([`summary`]).
//!
//! ```no_run
//! use fcm::sim::scenario::{load_scenarios, RawExperiment};
//!
//! let scenarios = load_scenarios("models/scenarios.toml".as_ref(), &RawExperiment::default()).unwrap();
//! let trace = scenarios[0].run(|_| {}).unwrap();
//! println!("{}: max |e1| = {} rad", trace.experiment, trace.max_abs_error(0));
//! ```

pub mod csv;
pub mod integrate;
pub mod jet;
pub mod plot;
pub mod scenario;
pub mod simulate;
pub mod summary;
pub mod trace;

use std::io::IsTerminal;
use std::path::PathBuf;

use crate::cli::Failure;
use scenario::{load_scenarios, RawExperiment, Scenario};
use trace::Trace;

/// The most samples `fcm simulate` records over all the experiments it runs (each one is
/// also bounded by its `max_samples`): the traces are held until the figures are drawn.
pub const MAX_TOTAL_SAMPLES: u64 = 4_000_000;

/// Arguments of `fcm simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// The scenario file.
    #[arg(long, default_value = "models/scenarios.toml")]
    pub scenarios: PathBuf,
    /// Run only this experiment (repeatable; default: all of the scenario file).
    #[arg(long = "experiment", value_name = "NAME")]
    pub experiments: Vec<String>,
    /// Override every experiment's controller: pd, smc, smc_robust.
    #[arg(long)]
    pub controller: Option<String>,
    /// Override the disturbance model: none, physical, paper.
    #[arg(long)]
    pub disturbance: Option<String>,
    /// Override the integrator: rk4, dopri5.
    #[arg(long)]
    pub integrator: Option<String>,
    /// Override the control rate, e.g. "20 kHz".
    #[arg(long)]
    pub control_rate: Option<String>,
    /// Evaluate the controller continuously instead of with zero-order hold (rows are still
    /// recorded at the control rate).
    #[arg(long)]
    pub continuous: bool,
    /// Override the simulated time, e.g. "2 s".
    #[arg(long)]
    pub duration: Option<String>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Record (and write to the CSVs) every N-th control sample (default: from
    /// --output-rate).
    #[arg(long, value_name = "N", conflicts_with = "output_rate")]
    pub every: Option<u64>,
    /// Rate of the recorded samples: CSV rows and figures (the summary's metrics always
    /// cover every sample). Default: the scenario's `output_rate` (1 kHz in
    /// models/scenarios.toml), else every sample.
    #[arg(long)]
    pub output_rate: Option<String>,
}

impl SimulateArgs {
    fn overrides(&self) -> RawExperiment {
        let cli = |v: &Option<String>| v.clone().map(Into::into);
        RawExperiment {
            controller: cli(&self.controller),
            disturbance: cli(&self.disturbance),
            integrator: cli(&self.integrator),
            control_rate: cli(&self.control_rate),
            duration: cli(&self.duration),
            control: self.continuous.then(|| "continuous".into()),
            output_every: self.every.map(Into::into),
            output_rate: cli(&self.output_rate),
            ..RawExperiment::default()
        }
    }
}

/// Runs the selected experiments, on one thread each; the traces in scenario order.
pub fn run_all(scenarios: &[Scenario], show_progress: bool) -> Result<Vec<Trace>, Failure> {
    let total: u64 = scenarios
        .iter()
        .map(Scenario::samples)
        .fold(0, u64::saturating_add);
    let bar = if show_progress {
        let b = indicatif::ProgressBar::new(total);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "simulating {bar:40} {percent:>3}% {elapsed_precise} ({eta} left)",
        ) {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    // One thread per experiment, at most as many at once as there are cores.
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut results: Vec<Result<Trace, Failure>> = Vec::with_capacity(scenarios.len());
    for batch in scenarios.chunks(cores.max(1)) {
        results.extend(std::thread::scope(|scope| {
            let handles: Vec<_> = batch
                .iter()
                .map(|s| {
                    let bar = bar.clone();
                    scope.spawn(move || {
                        let mut done = 0;
                        s.run(|k| {
                            bar.inc(k - done);
                            done = k;
                        })
                        .map_err(|e| Failure(format!("experiment `{}`: {e}", s.name)))
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err(Failure("a simulation thread panicked".into())))
                })
                .collect::<Vec<_>>()
        }));
    }
    bar.finish_and_clear();
    results.into_iter().collect()
}

/// Runs `fcm simulate`.
pub fn run(args: SimulateArgs) -> Result<String, Failure> {
    let mut scenarios =
        load_scenarios(&args.scenarios, &args.overrides()).map_err(|e| Failure(e.to_string()))?;
    if !args.experiments.is_empty() {
        for name in &args.experiments {
            if !scenarios.iter().any(|s| &s.name == name) {
                let known: Vec<&str> = scenarios.iter().map(|s| s.name.as_str()).collect();
                return Err(Failure(format!(
                    "{}: no experiment `{name}`; known: {}",
                    args.scenarios.display(),
                    known.join(", ")
                )));
            }
        }
        scenarios.retain(|s| args.experiments.contains(&s.name));
    }
    // Every trace is held until the figures are drawn: bound them together too.
    let recorded: u64 = scenarios
        .iter()
        .map(Scenario::recorded_samples)
        .fold(0, u64::saturating_add);
    if recorded > MAX_TOTAL_SAMPLES {
        return Err(Failure(format!(
            "error: the {} selected experiments record {recorded} samples together; at most \
             {MAX_TOTAL_SAMPLES} are held at once (about 2 GB)\n = help: select fewer with \
             --experiment, shorten them (--duration) or lower --output-rate",
            scenarios.len()
        )));
    }
    let traces = run_all(&scenarios, std::io::stderr().is_terminal())?;

    let out = &args.out;
    std::fs::create_dir_all(out)
        .map_err(|e| Failure(format!("cannot create {}: {e}", out.display())))?;
    crate::atomic::remove_stale_temps(out);
    let mut written = Vec::new();
    for (s, trace) in scenarios.iter().zip(&traces) {
        // the trace holds the recorded samples only (every `output_every`-th)
        let path = out.join(format!("{}.csv", s.name));
        crate::atomic::write(&path, csv::trace_csv(trace, 1))
            .map_err(|e| Failure(format!("cannot write {}: {e}", path.display())))?;
        written.push(path);
    }
    let figures = plot::write_figures(&traces, out).map_err(|e| {
        Failure(format!(
            "cannot write the figures into {}: {e}",
            out.display()
        ))
    })?;
    written.extend(figures);
    let summary = summary::summary_markdown(&traces);
    let path = out.join("summary.md");
    crate::atomic::write(&path, &summary)
        .map_err(|e| Failure(format!("cannot write {}: {e}", path.display())))?;
    written.push(path);

    let mut text = summary;
    if !text.is_empty() && !text.ends_with('\n') {
        text.push('\n');
    }
    if !text.is_empty() {
        text.push('\n');
    }
    text.push_str("wrote:\n");
    for p in &written {
        text.push_str(&format!("  {}\n", p.display()));
    }
    Ok(text)
}
