//! The simulator: the paper's experiments on the generated model (`fcm simulate`).
//!
//! [`scenario`] reads the experiments of `models/scenarios.toml` (PD and SMC, without and
//! with the water jet, and a robust SMC), [`simulate`] runs each closed loop (controller
//! sampled with zero-order hold, plant integrated by [`integrate`]'s RK4 or Dormand-Prince,
//! external forces of [`force`] as the disturbance, e.g. the paper's water jet), and
//! [`write_outputs`] writes one CSV per experiment ([`csv`]), the figures ([`plot`]) and
//! the summary table ([`summary`]). `fcm simulate` streams each CSV to the disk as its
//! experiment runs instead ([`run_all_to`], [`write_streamed_outputs`]), so that a run of
//! any length holds a bounded number of samples in memory. [`study`] runs one experiment
//! many times: over a grid of parameters (`fcm sweep`) or on randomly perturbed plants
//! ([`parametric`], `fcm montecarlo`), with figures from [`study_plot`].
//!
//! ```no_run
//! use fcm_sim::scenario::{load_scenarios, RawExperiment};
//!
//! let scenarios = load_scenarios("models/scenarios.toml".as_ref(), &RawExperiment::default()).unwrap();
//! let trace = scenarios[0].run(|_| {}).unwrap();
//! println!("{}: max |e1| = {} rad", trace.experiment, trace.max_abs_error(0));
//! ```

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod csv;
pub mod drive;
pub mod force;
pub mod integrate;
pub mod parametric;
pub mod plot;
pub mod scenario;
pub mod simulate;
pub mod study;
pub mod study_plot;
pub mod summary;
pub mod trace;

use std::io::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use fcm_model::files::{self, Staged};
use fcm_runtime::model::DOF;

use scenario::Scenario;
use simulate::{Sample, SimError};
use trace::Trace;

/// A run whose CSV was streamed: its trace and that CSV, staged (not yet in place).
pub type Streamed = (Trace, Staged);

/// Runs the selected experiments, on one thread each; the traces in scenario order. A run
/// that records more than its `settings.keep_at_most` samples comes back with every n-th
/// ([`Trace::kept_every`]); [`run_all_to`] streams every one of them to a CSV.
pub fn run_all(scenarios: &[Scenario], show_progress: bool) -> Result<Vec<Trace>, RunError> {
    run_each(scenarios, show_progress, |s, progress| {
        s.run(progress)
            .map_err(|e| RunError(format!("experiment `{}`: {e}", s.name)))
    })
}

/// [`run_all`], streaming each experiment's CSV (`<name>.csv`) into `dir` as it runs, so that
/// memory stays bounded however long the runs (each trace keeps at most
/// [`scenario::KEEP_AT_MOST`] samples for the figures). The CSVs are staged: they replace
/// the files of `dir` when [`write_streamed_outputs`] commits them, and are removed if
/// dropped (a failed run leaves `dir` as it was). Setting `stop` (e.g. on Ctrl-C) stops
/// every run at its next recorded sample, with an error.
pub fn run_all_to(
    scenarios: &[Scenario],
    show_progress: bool,
    dir: &Path,
    stop: &AtomicBool,
) -> Result<Vec<Streamed>, RunError> {
    prepare_dir(dir).map_err(RunError)?;
    run_each(scenarios, show_progress, |s, progress| {
        run_streaming(s, dir, stop, |sink| s.run_into(progress, sink))
    })
}

/// Runs `s` by `run`, which gets the sink of the recorded samples, streaming them to the
/// staged CSV `<dir>/<name>.csv`: the trace and that CSV, not yet in place. The sink stops
/// the run once `stop` is set, or when a write fails.
pub fn run_streaming(
    s: &Scenario,
    dir: &Path,
    stop: &AtomicBool,
    run: impl FnOnce(&mut dyn FnMut(&Sample<DOF>) -> ControlFlow<()>) -> Result<Trace, SimError>,
) -> Result<Streamed, RunError> {
    let path = dir.join(format!("{}.csv", s.name));
    let cannot = |e: std::io::Error| RunError(format!("cannot write {}: {e}", path.display()));
    let mut staged = Staged::create(&path).map_err(cannot)?;
    let with_s = s.controller.is_smc();
    staged
        .writer()
        .write_all(csv::header(&fcm_runtime::model::JOINT_NAMES, with_s).as_bytes())
        .map_err(cannot)?;
    // a write error (a full disk) stops the run at once
    let mut failed: Option<std::io::Error> = None;
    let mut line = String::with_capacity(512);
    let result = run(&mut |sample| {
        if stop.load(Ordering::Relaxed) {
            return ControlFlow::Break(());
        }
        line.clear();
        csv::push_sample(&mut line, sample, with_s);
        match staged.writer().write_all(line.as_bytes()) {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                failed = Some(e);
                ControlFlow::Break(())
            }
        }
    });
    match (result, failed) {
        (_, Some(e)) => Err(cannot(e)),
        (Err(e), None) => Err(RunError(format!("experiment `{}`: {e}", s.name))),
        (Ok(trace), None) => Ok((trace, staged)),
    }
}

/// Runs `run` on each scenario, on one thread each, at most as many at once as there are
/// cores, with one progress bar over all; the results in scenario order.
fn run_each<T: Send>(
    scenarios: &[Scenario],
    show_progress: bool,
    run: impl Fn(&Scenario, &mut dyn FnMut(u64)) -> Result<T, RunError> + Sync,
) -> Result<Vec<T>, RunError> {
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
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut results: Vec<Result<T, RunError>> = Vec::with_capacity(scenarios.len());
    let run = &run;
    for batch in scenarios.chunks(cores.max(1)) {
        results.extend(std::thread::scope(|scope| {
            let handles: Vec<_> = batch
                .iter()
                .map(|s| {
                    let bar = bar.clone();
                    scope.spawn(move || {
                        let mut done = 0;
                        run(s, &mut |k| {
                            bar.inc(k - done);
                            done = k;
                        })
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err(RunError("a simulation thread panicked".into())))
                })
                .collect::<Vec<_>>()
        }));
    }
    bar.finish_and_clear();
    results.into_iter().collect()
}

fn prepare_dir(out: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    files::remove_stale_temps(out);
    Ok(())
}

/// An experiment that could not be run to its end (e.g. the integrator failed); the
/// message names the experiment.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunError(pub String);

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RunError {}

/// Writes one CSV per trace, the figures and `summary.md` into `out` (created if needed),
/// each file atomically; returns the summary and the files written, in order.
pub fn write_outputs(
    scenarios: &[Scenario],
    traces: &[Trace],
    out: &Path,
) -> Result<(String, Vec<PathBuf>), String> {
    write_outputs_as(scenarios, traces, out, plot::Formats::All)
}

/// [`write_outputs`] with the figures in the given formats. A trace that kept only every
/// n-th sample of a long run ([`Trace::kept_every`]) is refused: its CSV must be the one
/// streamed as it ran ([`run_all_to`], [`write_streamed_outputs`]).
pub fn write_outputs_as(
    scenarios: &[Scenario],
    traces: &[Trace],
    out: &Path,
    formats: plot::Formats,
) -> Result<(String, Vec<PathBuf>), String> {
    if let Some(t) = traces.iter().find(|t| t.kept_every > 1) {
        return Err(format!(
            "experiment `{}` kept every {} of its samples only; its CSV is the one \
             streamed as it ran (fcm_sim::run_all_to)",
            t.experiment,
            summary::ordinal(t.kept_every)
        ));
    }
    let csvs = (0..traces.len()).map(|_| None).collect();
    write_all(scenarios, traces, csvs, out, formats)
}

/// [`write_outputs_as`] for runs whose CSVs were streamed into `out` ([`run_all_to`],
/// [`run_streaming`]): the CSVs are committed into place, in scenario order, then the
/// figures and `summary.md` written.
pub fn write_streamed_outputs(
    scenarios: &[Scenario],
    runs: Vec<Streamed>,
    out: &Path,
    formats: plot::Formats,
) -> Result<(String, Vec<PathBuf>), String> {
    let (traces, csvs): (Vec<Trace>, Vec<Staged>) = runs.into_iter().unzip();
    write_all(
        scenarios,
        &traces,
        csvs.into_iter().map(Some).collect(),
        out,
        formats,
    )
}

fn write_all(
    scenarios: &[Scenario],
    traces: &[Trace],
    csvs: Vec<Option<Staged>>,
    out: &Path,
    formats: plot::Formats,
) -> Result<(String, Vec<PathBuf>), String> {
    if scenarios.len() != traces.len() || traces.len() != csvs.len() {
        return Err(format!(
            "{} experiments, {} traces and {} CSVs to write",
            scenarios.len(),
            traces.len(),
            csvs.len()
        ));
    }
    prepare_dir(out)?;
    let mut written = Vec::new();
    for ((s, trace), staged) in scenarios.iter().zip(traces).zip(csvs) {
        let path = out.join(format!("{}.csv", s.name));
        match staged {
            Some(staged) if staged.path() != path => {
                return Err(format!(
                    "the CSV of `{}` was streamed to {}, not into {}",
                    s.name,
                    staged.path().display(),
                    out.display()
                ))
            }
            Some(staged) => staged.commit(),
            // the trace holds the recorded samples only (every `output_every`-th)
            None => files::write(&path, csv::trace_csv(trace, 1)),
        }
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        written.push(path);
    }
    let figures = plot::write_figures_as(traces, out, formats)
        .map_err(|e| format!("cannot write the figures into {}: {e}", out.display()))?;
    written.extend(figures);
    let summary = summary::summary_markdown(traces);
    let path = out.join("summary.md");
    files::write(&path, &summary).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    written.push(path);
    Ok((summary, written))
}
