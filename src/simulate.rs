//! `fcm simulate`: the command-line face of [`fcm_sim`].

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use signal_hook::consts::SIGINT;

use fcm_sim::plot::Formats;
use fcm_sim::scenario::{load_scenarios, RawExperiment, Scenario};
use fcm_sim::{run_all_to, run_streaming, write_streamed_outputs, Streamed};

use crate::cli::Failure;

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
    /// Override the disturbance: none, or a set of external forces the scenario file defines ([[disturbance.NAME]]; models/scenarios.toml: physical, paper).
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
    /// Which figures to write: all (PNG and SVG), png, svg or none.
    #[arg(long, value_name = "FORMATS", default_value = "all")]
    pub plots: String,
    /// `appendix`: also run each experiment (on the links alone) on the paper's appendix's
    /// equations as printed, as `<name>_appendix`, and set the two beside the paper's numbers
    /// in the summary.
    #[arg(long, value_name = "PLANT")]
    pub plant: Option<String>,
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

/// The experiments on the links alone, run again on the appendix's equations as
/// `<name>_appendix`, their CSVs streamed into `out`.
fn run_appendix(
    scenarios: &[Scenario],
    out: &std::path::Path,
    stop: &AtomicBool,
) -> Result<(Vec<Scenario>, Vec<Streamed>), Failure> {
    let mut cases = Vec::new();
    for s in scenarios.iter().filter(|s| !s.drive_loop) {
        let plant = fcm_paper::appendix::AppendixPlant::load(&s.model_path)
            .map_err(|e| Failure(format!("error: {}", e.0)))?;
        let mut copy = s.clone();
        copy.name = format!("{}_appendix", s.name);
        cases.push((copy, plant));
    }
    let traces = fcm_sim::study::parallel_map(&cases, fcm_sim::study::threads(), |_, (s, p)| {
        run_streaming(s, out, stop, |sink| s.run_on_into(p, |_| {}, sink))
            .map_err(|e| Failure(format!("error: {e}")))
    })
    .into_iter()
    .collect::<Result<Vec<_>, _>>()?;
    Ok((cases.into_iter().map(|(s, _)| s).collect(), traces))
}

/// Runs `fcm simulate`.
pub fn run(args: SimulateArgs) -> Result<String, Failure> {
    let formats =
        Formats::parse(&args.plots).map_err(|e| Failure(format!("error: --plots: {e}")))?;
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
    let appendix = match args.plant.as_deref() {
        None => false,
        Some("appendix") => true,
        Some(other) => {
            return Err(Failure(format!(
                "error: --plant {}: the only other plant is `appendix` (the experiments' own \
                 plant is the scenario file's `plant`)",
                other.escape_debug()
            )))
        }
    };
    if appendix {
        // `<name>_appendix` is the appendix run's CSV: it must not be an experiment's own
        for s in scenarios.iter().filter(|s| !s.drive_loop) {
            let twin = format!("{}_appendix", s.name);
            if scenarios.iter().any(|o| o.name == twin) {
                return Err(Failure(format!(
                    "error: --plant appendix runs `{}` again as `{twin}`, which is also an \
                     experiment of {}: both would write {twin}.csv\n = help: rename one, or \
                     select the experiments with --experiment",
                    s.name,
                    args.scenarios.display()
                )));
            }
        }
    }
    // Ctrl-C stops the runs at their next sample and removes their partial CSVs, leaving
    // the outputs as they were; a second Ctrl-C ends the process at once
    let interrupted = Arc::new(AtomicBool::new(false));
    for register in [
        signal_hook::flag::register_conditional_shutdown(SIGINT, 130, Arc::clone(&interrupted))
            .map(|_| ()),
        signal_hook::flag::register(SIGINT, Arc::clone(&interrupted)).map(|_| ()),
    ] {
        register.map_err(|e| Failure(format!("error: cannot handle Ctrl-C: {e}")))?;
    }
    let stopped = || {
        Failure(format!(
            "error: interrupted: nothing was written, the outputs in {} are as they were",
            args.out.display()
        ))
    };
    let started = Instant::now();
    // each CSV is streamed to the disk as its experiment runs, and put in place at the end
    let runs = run_all_to(
        &scenarios,
        std::io::stderr().is_terminal(),
        &args.out,
        &interrupted,
    );
    let mut runs = match runs {
        Err(_) if interrupted.load(Ordering::Relaxed) => return Err(stopped()),
        r => r.map_err(|e| Failure(format!("error: {e}")))?,
    };
    if appendix {
        let (more, more_runs) = match run_appendix(&scenarios, &args.out, &interrupted) {
            Err(_) if interrupted.load(Ordering::Relaxed) => return Err(stopped()),
            r => r?,
        };
        scenarios.extend(more);
        runs.extend(more_runs);
    }
    if interrupted.load(Ordering::Relaxed) {
        return Err(stopped());
    }
    let simulated = started.elapsed();

    let (summary, written) = write_streamed_outputs(&scenarios, runs, &args.out, formats)
        .map_err(|e| Failure(format!("error: {e}")))?;
    let output = started.elapsed() - simulated;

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
    // wall-clock times, the one line that differs from run to run
    text.push_str(&format!(
        "time: simulation {:.3} s ({} experiment(s) on up to {} threads), output {:.3} s ({} file(s))\n",
        simulated.as_secs_f64(),
        scenarios.len(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        output.as_secs_f64(),
        written.len(),
    ));
    Ok(text)
}
