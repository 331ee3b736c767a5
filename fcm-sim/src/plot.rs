//! Figures of the simulated experiments, laid out like the paper's Figures 8-18.
//!
//! Per experiment `<name>`:
//! - `<name>_angles.{png,svg}`: joint angles against the desired ones, one panel per joint,
//!   degrees (paper Figures 8, 10, 13, 15);
//! - `<name>_torques_errors.{png,svg}`: a 2×2 grid, joint torques (N m) on top and position
//!   errors `q_des − q` (degrees) below (Figures 9, 11, 14, 16).
//!
//! - `<name>_motors.{png,svg}`, where the scenario names drive trains: each joint's motor
//!   torque (N m) on top, against its continuous and peak ratings, and its speed (rpm)
//!   below, against its top speed ([`crate::drive`]).
//!
//! Per PD experiment with SMC counterparts ([`pd_counterpart`]): `errors_pd_vs_smc.{png,svg}`
//! for `pd` (Figure 17, no jet) and `errors_pd_vs_smc_jet.{png,svg}` for `pd_jet` (Figure 18),
//! the errors of PD and every SMC variant overlaid per joint.
//!
//! Text is drawn with the DejaVu Sans font embedded from `assets/fonts/` (plotters'
//! `ab_glyph` renderer), so the PNGs need no system fonts. Series are decimated to at most
//! [`MAX_POINTS`] points, keeping each bucket's extremes, so the SVGs stay small and peaks
//! survive. The output depends only on the traces: same traces, same bytes.

use std::io;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use super::scenario::ControllerKind;
use super::summary::{is_smc, joint_count, joint_name, pd_counterpart};
use super::trace::{Rows, Trace};

/// The font every figure's text is drawn with.
const FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
/// The family name the font is registered under (plotters' default family).
const FONT: &str = "sans-serif";
/// The most points a plotted series keeps after decimation.
pub const MAX_POINTS: usize = 4000;

const BLUE_: RGBColor = RGBColor(31, 119, 180);
const RED_: RGBColor = RGBColor(214, 39, 40);
const GREEN_: RGBColor = RGBColor(44, 160, 44);
const ORANGE_: RGBColor = RGBColor(255, 127, 14);
const GRID: RGBColor = RGBColor(225, 225, 225);

/// Registers the embedded font with plotters, once per process.
fn register_embedded_font() -> io::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err(io::Error::new(
            io::ErrorKind::InvalidData,
            "the embedded font assets/fonts/DejaVuSans.ttf is not a valid TrueType font",
        ))
    }
}

/// One line of a panel.
struct Series {
    label: String,
    color: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

/// One chart of a figure.
struct Panel {
    title: String,
    y_desc: String,
    /// A logarithmic y axis (only the positive values are drawn).
    log_y: bool,
    series: Vec<Series>,
}

/// A figure: a title over a grid of panels, filled row by row.
struct Figure {
    stem: String,
    title: String,
    size: (u32, u32),
    grid: (usize, usize),
    panels: Vec<Panel>,
}

/// Which image files a figure is written as (`--plots` of `fcm simulate`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Formats {
    /// No figures at all.
    None,
    /// PNG only.
    Png,
    /// SVG only.
    Svg,
    /// PNG and SVG (the default).
    #[default]
    All,
}

impl Formats {
    /// `none`, `png`, `svg` or `all`.
    pub fn parse(text: &str) -> Result<Formats, String> {
        match text {
            "none" => Ok(Formats::None),
            "png" => Ok(Formats::Png),
            "svg" => Ok(Formats::Svg),
            "all" => Ok(Formats::All),
            other => Err(format!(
                "unknown plot format `{}`; expected none, png, svg or all",
                other.escape_debug()
            )),
        }
    }

    fn png(self) -> bool {
        matches!(self, Formats::Png | Formats::All)
    }

    fn svg(self) -> bool {
        matches!(self, Formats::Svg | Formats::All)
    }
}

/// Writes every figure of `traces` as PNG and SVG into `dir` (created if missing); returns
/// the files written, in a fixed order.
pub fn write_figures(traces: &[Trace], dir: &Path) -> io::Result<Vec<PathBuf>> {
    write_figures_as(traces, dir, Formats::All)
}

/// [`write_figures`] in the given formats (nothing, not even `dir`, for [`Formats::None`]).
pub fn write_figures_as(
    traces: &[Trace],
    dir: &Path,
    formats: Formats,
) -> io::Result<Vec<PathBuf>> {
    if formats == Formats::None {
        // an earlier run's figures would no longer match the CSVs
        for figure in figures(traces) {
            remove_unwritten(dir, &figure.stem, formats)?;
        }
        return Ok(Vec::new());
    }
    register_embedded_font()?;
    std::fs::create_dir_all(dir)?;
    // drawn on every core (each figure on its own); the files listed in figure order
    let figures = figures(traces);
    let results = crate::study::parallel_map(&figures, crate::study::threads(), |_, figure| {
        write_figure(figure, dir, formats)
    });
    let mut written = Vec::new();
    for r in results {
        written.extend(r?);
    }
    Ok(written)
}

/// All figures of `traces`: per experiment, then the comparisons.
fn figures(traces: &[Trace]) -> Vec<Figure> {
    let mut out = Vec::new();
    for trace in traces {
        out.push(angles_figure(trace));
        out.push(torques_errors_figure(trace));
        if let Some(drives) = &trace.drives {
            out.push(motors_figure(trace, drives));
        }
        if let (Some(phi), false) = (&trace.boundary_layer, trace.s.is_empty()) {
            out.push(sliding_figure(trace, phi));
        }
    }
    for pd in traces.iter().filter(|t| t.controller == ControllerKind::Pd) {
        let smcs: Vec<&Trace> = traces
            .iter()
            .filter(|t| is_smc(t))
            .filter(|t| pd_counterpart(t, traces).is_some_and(|p| std::ptr::eq(p, pd)))
            .collect();
        if !smcs.is_empty() {
            out.push(comparison_figure(pd, &smcs));
        }
    }
    out
}

/// The paper's figure numbers (angles, torques and errors) for an experiment that follows
/// the paper's trajectory.
fn paper_figures(trace: &Trace) -> Option<(u32, u32)> {
    if !trace.paper_trajectory {
        return None;
    }
    match (trace.controller, trace.disturbance != "none") {
        (ControllerKind::Pd, false) => Some((8, 9)),
        (ControllerKind::Pd, true) => Some((10, 11)),
        (ControllerKind::Smc, false) => Some((13, 14)),
        (ControllerKind::Smc, true) => Some((15, 16)),
        (ControllerKind::SmcRobust, _) => None,
    }
}

/// The controller as the paper's captions name it.
/// The controller of `trace` as a caption names it, with the robust SMC's model scale.
fn controller_label(trace: &Trace) -> String {
    match trace.nominal_scale {
        Some(f) if trace.controller == ControllerKind::SmcRobust => {
            format!("robust SMC, model at {} %", (f * 100.0 * 1e6).round() / 1e6)
        }
        _ => controller_phrase(trace.controller).to_string(),
    }
}

fn controller_phrase(controller: ControllerKind) -> &'static str {
    match controller {
        ControllerKind::Pd => "PD control",
        ControllerKind::Smc => "SMC",
        ControllerKind::SmcRobust => "robust SMC",
    }
}

/// The disturbance as the paper's captions name it.
fn disturbance_phrase(disturbance: &str) -> String {
    match disturbance {
        "none" => "without a disturbance".into(),
        "paper" => "with a disturbance, paper's jet model".into(),
        "physical" => "with a disturbance, physical jet model".into(),
        other => format!("with disturbance `{other}`"),
    }
}

/// `Figure N: caption [experiment]`, or `caption [experiment], not in the paper`.
fn figure_title(number: Option<u32>, caption: &str, experiment: &str) -> String {
    match number {
        Some(n) => format!("Figure {n}: {caption}  [{experiment}]"),
        None => format!("{caption}  [{experiment}; not in the paper]"),
    }
}

/// Keeps file names to letters, digits, `-` and `_`.
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn panel_title(trace: &Trace, j: usize, what: &str) -> String {
    format!("{what}, joint {} ({})", j + 1, joint_name(trace, j))
}

fn angles_figure(trace: &Trace) -> Figure {
    let caption = format!(
        "Joint angles ({} {})",
        controller_label(trace),
        disturbance_phrase(&trace.disturbance)
    );
    let n = joint_count(trace);
    let panels = (0..n)
        .map(|j| Panel {
            title: panel_title(trace, j, "Angle"),
            y_desc: format!("θ{} (deg)", j + 1),
            log_y: false,
            series: vec![
                Series {
                    label: "actual q".into(),
                    color: BLUE_,
                    dashed: false,
                    points: decimate(&trace.t, |k| column(&trace.q, k, j).to_degrees()),
                },
                Series {
                    label: "desired q_d".into(),
                    color: RED_,
                    dashed: true,
                    points: decimate(&trace.t, |k| column(&trace.q_des, k, j).to_degrees()),
                },
            ],
        })
        .collect();
    Figure {
        stem: format!("{}_angles", file_stem(&trace.experiment)),
        title: figure_title(
            paper_figures(trace).map(|f| f.0),
            &caption,
            &trace.experiment,
        ),
        size: (1400, 560),
        grid: (1, n.max(1)),
        panels,
    }
}

/// The sliding variable against the boundary layer: `s` with `±phi` on top, `s` alone below
/// (where `s` stays far inside the layer, the top row shows it flat at 0: that is the point).
fn sliding_figure(trace: &Trace, phi: &[f64]) -> Figure {
    let n = joint_count(trace);
    let s = |j: usize| decimate(&trace.t, |k| column(&trace.s, k, j));
    let band = |j: usize, sign: f64| {
        let v = sign * phi.get(j).copied().unwrap_or(f64::NAN);
        let (t0, t1) = (
            trace.t.first().copied().unwrap_or(0.0),
            trace.t.last().copied().unwrap_or(1.0),
        );
        vec![(t0, v), (t1, v)]
    };
    let mut panels = Vec::new();
    for j in 0..n {
        panels.push(Panel {
            title: format!(
                "{}: s and ±φ (max |s| / φ = {:.1e})",
                joint_name(trace, j),
                trace.max_abs_s(j) / phi.get(j).copied().unwrap_or(f64::NAN)
            ),
            y_desc: format!("s{} (rad/s)", j + 1),
            log_y: false,
            series: vec![
                Series {
                    label: "s".into(),
                    color: BLUE_,
                    dashed: false,
                    points: s(j),
                },
                Series {
                    label: "±φ".into(),
                    color: RED_,
                    dashed: true,
                    points: band(j, 1.0),
                },
                Series {
                    label: String::new(),
                    color: RED_,
                    dashed: true,
                    points: band(j, -1.0),
                },
            ],
        });
    }
    for j in 0..n {
        panels.push(Panel {
            title: format!("{}: s alone", joint_name(trace, j)),
            y_desc: format!("s{} (rad/s)", j + 1),
            log_y: false,
            series: vec![Series {
                label: String::new(),
                color: BLUE_,
                dashed: false,
                points: s(j),
            }],
        });
    }
    Figure {
        stem: format!("{}_sliding", file_stem(&trace.experiment)),
        title: format!(
            "{}: the sliding variable against the boundary layer",
            trace.experiment
        ),
        size: (1400, 900),
        grid: (2, n.max(1)),
        panels,
    }
}

fn torques_errors_figure(trace: &Trace) -> Figure {
    let caption = format!(
        "Joint torques and position errors ({} {})",
        controller_label(trace),
        disturbance_phrase(&trace.disturbance)
    );
    let n = joint_count(trace);
    let mut panels: Vec<Panel> = (0..n)
        .map(|j| Panel {
            title: panel_title(trace, j, "Torque"),
            y_desc: format!("τ{} (N m)", j + 1),
            log_y: false,
            series: {
                let mut v = vec![Series {
                    label: "τ".into(),
                    color: BLUE_,
                    dashed: false,
                    points: decimate(&trace.t, |k| column(&trace.tau, k, j)),
                }];
                // the jet's torque, which the controller works against
                if trace.disturbance != "none" && !trace.tau_ext.is_empty() {
                    v.push(Series {
                        label: "τ_ext (jet)".into(),
                        color: ORANGE_,
                        dashed: false,
                        points: decimate(&trace.t, |k| column(&trace.tau_ext, k, j)),
                    });
                }
                v.extend(paper_level(trace, j, Quantity::Torque));
                v
            },
        })
        .collect();
    panels.extend((0..n).map(|j| Panel {
        title: panel_title(trace, j, "Position error"),
        y_desc: format!("e{} (deg)", j + 1),
        log_y: false,
        series: {
            let mut v = vec![Series {
                label: "e = q_d − q".into(),
                color: RED_,
                dashed: false,
                points: decimate(&trace.t, |k| error_deg(trace, k, j)),
            }];
            v.extend(paper_level(trace, j, Quantity::Error));
            v
        },
    }));
    Figure {
        stem: format!("{}_torques_errors", file_stem(&trace.experiment)),
        title: figure_title(
            paper_figures(trace).map(|f| f.1),
            &caption,
            &trace.experiment,
        ),
        size: (1400, 1000),
        grid: (2, n.max(1)),
        panels,
    }
}

#[derive(Clone, Copy)]
enum Quantity {
    Error,
    Torque,
}

/// The paper's reported value for joint `j` of a paper experiment, as a dashed grey level
/// at its largest magnitude (with the sign of the run's own values), labelled as printed;
/// nothing where the paper gives no unambiguous number.
fn paper_level(trace: &Trace, j: usize, what: Quantity) -> Vec<Series> {
    let Some(p) = crate::summary::paper_result(trace) else {
        return Vec::new();
    };
    let r = match what {
        Quantity::Error => p.error_deg.get(j),
        Quantity::Torque => p.torque_nm.get(j),
    };
    let Some(v) = r.and_then(|r| r.max_abs.filter(|v| *v > 0.0 && !r.ambiguous)) else {
        return Vec::new();
    };
    let value = |k: usize| match what {
        Quantity::Error => error_deg(trace, k, j),
        Quantity::Torque => column(&trace.tau, k, j),
    };
    let (lo, hi) = (0..trace.len())
        .map(value)
        .filter(|x| x.is_finite())
        .fold((0.0f64, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    // an oscillation about zero gets the band on both sides; a one-sided run, its side
    let top = lo.abs().max(hi.abs());
    let signs: &[f64] = if -lo > 0.2 * top && hi > 0.2 * top {
        &[1.0, -1.0]
    } else if -lo > hi {
        &[-1.0]
    } else {
        &[1.0]
    };
    let printed = r.map_or("", |r| r.printed);
    signs
        .iter()
        .enumerate()
        .map(|(i, s)| Series {
            label: if i == 0 {
                format!("paper: {printed}")
            } else {
                String::new()
            },
            color: RGBColor(120, 120, 120),
            dashed: true,
            points: level(trace, s * v),
        })
        .collect()
}

/// A horizontal line at `y` over the trace's time span.
fn level(trace: &Trace, y: f64) -> Vec<(f64, f64)> {
    match (trace.t.first(), trace.t.last()) {
        (Some(&a), Some(&b)) if y.is_finite() => vec![(a, y), (b, y)],
        _ => Vec::new(),
    }
}

fn motors_figure(trace: &Trace, drives: &[fcm_model::Drive]) -> Figure {
    let demand = crate::drive::motor_demand(trace, drives);
    let n = demand.len();
    let rpm = 60.0 / std::f64::consts::TAU;
    let rating = |j: usize| drives[j].motor.as_ref();
    let mut panels: Vec<Panel> = (0..n)
        .map(|j| {
            let m = &demand[j];
            let mut series = vec![Series {
                label: "motor torque".into(),
                color: BLUE_,
                dashed: false,
                points: decimate(&trace.t, |k| m.torque.get(k).copied().unwrap_or(f64::NAN)),
            }];
            if let Some(r) = rating(j) {
                for (label, value, color) in [
                    ("± continuous", r.continuous_torque.to_f64(), ORANGE_),
                    ("± peak", r.peak_torque.to_f64(), RED_),
                ] {
                    for (sign, label) in [(1.0, label), (-1.0, "")] {
                        series.push(Series {
                            label: label.into(),
                            color,
                            dashed: true,
                            points: level(trace, sign * value),
                        });
                    }
                }
            }
            Panel {
                title: panel_title(trace, j, "Motor torque"),
                y_desc: format!("τm{} (N m)", j + 1),
                log_y: false,
                series,
            }
        })
        .collect();
    panels.extend((0..n).map(|j| {
        let m = &demand[j];
        let mut series = vec![Series {
            label: "motor speed".into(),
            color: GREEN_,
            dashed: false,
            points: decimate(&trace.t, |k| m.speed.get(k).map_or(f64::NAN, |w| w * rpm)),
        }];
        if let Some(r) = rating(j) {
            for (sign, label) in [(1.0, "± top speed"), (-1.0, "")] {
                series.push(Series {
                    label: label.into(),
                    color: RED_,
                    dashed: true,
                    points: level(trace, sign * r.max_speed.to_f64() * rpm),
                });
            }
        }
        Panel {
            title: panel_title(trace, j, "Motor speed"),
            y_desc: format!("ωm{} (rpm)", j + 1),
            log_y: false,
            series,
        }
    }));
    let caption = format!(
        "Motors behind the joints ({} {})",
        controller_label(trace),
        disturbance_phrase(&trace.disturbance)
    );
    Figure {
        stem: format!("{}_motors", file_stem(&trace.experiment)),
        title: figure_title(None, &caption, &trace.experiment),
        size: (1400, 1000),
        grid: (2, n.max(1)),
        panels,
    }
}

fn comparison_figure(pd: &Trace, smcs: &[&Trace]) -> Figure {
    let jet = pd.disturbance != "none";
    let number = if jet { 18 } else { 17 };
    let caption = format!(
        "Position errors of the joints (PD control and SMC {})",
        disturbance_phrase(&pd.disturbance)
    );
    let names: Vec<&str> = std::iter::once(pd.experiment.as_str())
        .chain(smcs.iter().map(|t| t.experiment.as_str()))
        .collect();
    let suffix = match pd.experiment.strip_prefix("pd") {
        Some(rest) => rest.to_string(),
        None => format!("_{}", pd.experiment),
    };
    let n = joint_count(pd);
    let colors = [BLUE_, GREEN_, ORANGE_];
    let panels = (0..n)
        .map(|j| {
            let mut series = vec![Series {
                label: format!("PD ({})", pd.experiment),
                color: RED_,
                dashed: false,
                points: decimate(&pd.t, |k| error_deg(pd, k, j)),
            }];
            for (i, smc) in smcs.iter().enumerate() {
                series.push(Series {
                    label: format!("{} ({})", controller_label(smc), smc.experiment),
                    color: colors[i % colors.len()],
                    dashed: false,
                    points: decimate(&smc.t, |k| error_deg(smc, k, j)),
                });
            }
            Panel {
                title: panel_title(pd, j, "Position error"),
                y_desc: format!("e{} (deg)", j + 1),
                log_y: false,
                series,
            }
        })
        .collect::<Vec<_>>();
    // the same on log axes: SMC's errors are orders of magnitude below PD's, flat at 0 above
    let logs: Vec<Panel> = panels
        .iter()
        .enumerate()
        .map(|(j, p)| Panel {
            title: format!("|e{}|, log scale", j + 1),
            y_desc: format!("|e{}| (deg)", j + 1),
            log_y: true,
            series: p
                .series
                .iter()
                .map(|s| Series {
                    label: s.label.clone(),
                    color: s.color,
                    dashed: s.dashed,
                    points: s.points.iter().map(|&(t, e)| (t, e.abs())).collect(),
                })
                .collect(),
        })
        .collect();
    let panels: Vec<Panel> = panels.into_iter().chain(logs).collect();
    // Only the paper's own pairing is its Figure 17/18; robust variants are extra lines.
    let paper_pair = smcs.iter().any(|t| t.controller == ControllerKind::Smc)
        && pd.controller == ControllerKind::Pd;
    Figure {
        stem: format!("errors_pd_vs_smc{}", file_stem(&suffix)),
        title: figure_title(paper_pair.then_some(number), &caption, &names.join(", ")),
        size: (1400, 1000),
        grid: (2, n.max(1)),
        panels,
    }
}

/// Sample `k` of joint `j` of a per-sample table; NaN if missing (not plotted).
fn column(rows: &Rows, k: usize, j: usize) -> f64 {
    rows.get(k)
        .and_then(|r| r.get(j))
        .copied()
        .unwrap_or(f64::NAN)
}

fn error_deg(trace: &Trace, k: usize, j: usize) -> f64 {
    (column(&trace.q_des, k, j) - column(&trace.q, k, j)).to_degrees()
}

/// The finite points `(t[k], y(k))`, decimated to at most [`MAX_POINTS`]: the samples are cut
/// into buckets and each keeps its minimum and maximum, in time order.
fn decimate(t: &[f64], y: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    let points: Vec<(f64, f64)> = t
        .iter()
        .enumerate()
        .map(|(k, &tk)| (tk, y(k)))
        .filter(|(tk, yk)| tk.is_finite() && yk.is_finite())
        .collect();
    if points.len() <= MAX_POINTS {
        return points;
    }
    let bucket = points.len().div_ceil(MAX_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_POINTS);
    for chunk in points.chunks(bucket) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (first, second) = (lo.min(hi), lo.max(hi));
        out.push(chunk[first]);
        if second != first {
            out.push(chunk[second]);
        }
    }
    out
}

/// Removes `<stem>.png` and `<stem>.svg` from `dir` where `formats` does not write them (an
/// earlier run's figure next to this run's data would mislead); missing files are fine.
pub(crate) fn remove_unwritten(dir: &Path, stem: &str, formats: Formats) -> io::Result<()> {
    for (ext, written) in [("png", formats.png()), ("svg", formats.svg())] {
        if written {
            continue;
        }
        match std::fs::remove_file(dir.join(format!("{stem}.{ext}"))) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e),
            _ => {}
        }
    }
    Ok(())
}

/// Something drawn on any backend: a figure of this module or of [`crate::study_plot`].
pub(crate) trait Drawing {
    /// The file stem, e.g. `pd_angles`.
    fn stem(&self) -> &str;
    /// Pixels, width and height.
    fn size(&self) -> (u32, u32);
    /// Draws on `root`; errors as text (the backends' error types differ).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

impl Drawing for Figure {
    fn stem(&self) -> &str {
        &self.stem
    }
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_figure(root, self)
    }
}

/// Writes `figure` as `<stem>.png` and/or `<stem>.svg` into `dir`.
fn write_figure(figure: &Figure, dir: &Path, formats: Formats) -> io::Result<Vec<PathBuf>> {
    write_drawing(figure, dir, formats)
}

/// Writes `drawing` as `<stem>.png` and/or `<stem>.svg` into `dir` (created if missing),
/// each file atomically.
pub(crate) fn write_drawing(
    drawing: &impl Drawing,
    dir: &Path,
    formats: Formats,
) -> io::Result<Vec<PathBuf>> {
    remove_unwritten(dir, drawing.stem(), formats)?;
    if formats == Formats::None {
        return Ok(Vec::new());
    }
    register_embedded_font()?;
    std::fs::create_dir_all(dir)?;
    let png = dir.join(format!("{}.png", drawing.stem()));
    let svg = dir.join(format!("{}.svg", drawing.stem()));
    let context = |path: &Path| {
        let path = path.display().to_string();
        move |e: String| io::Error::other(format!("drawing {path}: {e}"))
    };
    let mut written = Vec::new();
    if formats.png() {
        fcm_model::files::replace_with(&png, |tmp| {
            let root = BitMapBackend::new(tmp, drawing.size()).into_drawing_area();
            drawing.draw(&root).map_err(context(&png))?;
            root.present()
                .map_err(|e| e.to_string())
                .map_err(context(&png))
        })?;
        written.push(png);
    }
    if !formats.svg() {
        return Ok(written);
    }
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, drawing.size()).into_drawing_area();
        drawing.draw(&root).map_err(context(&svg))?;
        root.present()
            .map_err(|e| e.to_string())
            .map_err(context(&svg))?;
    }
    fcm_model::files::write(&svg, text)?;
    written.push(svg);
    Ok(written)
}

/// Draws `figure` on `root`; errors as text (the backends' error types differ).
fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    // 26 px, smaller where a long title would not fit (about 0.55 em a character)
    let chars = figure.title.chars().count().max(1) as f64;
    let size = (0.95 * f64::from(figure.size.0) / (0.55 * chars)).clamp(12.0, 26.0);
    let body = root
        .titled(&figure.title, (FONT, size).into_font().color(&BLACK))
        .map_err(err)?;
    for (area, panel) in body.split_evenly(figure.grid).iter().zip(&figure.panels) {
        draw_panel(area, panel).map_err(err)?;
    }
    Ok(())
}

/// The plotted range of the values `v`, padded; with headroom on top for the legend.
fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let span = if span > 0.0 {
        span
    } else if lo != 0.0 {
        lo.abs() * 0.2
    } else {
        1.0
    };
    (lo - 0.05 * span, hi + 0.15 * span)
}

/// Tick labels with as many decimals as the tick spacing needs; scientific when tiny or huge.
pub(crate) fn tick_formatter(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let step = (hi - lo) / 8.0;
    let magnitude = lo.abs().max(hi.abs());
    let scientific = magnitude != 0.0 && !(1e-2..1e5).contains(&magnitude);
    let decimals = if step > 0.0 {
        (-step.log10().floor()).clamp(0.0, 6.0) as usize
    } else {
        0
    };
    move |v: &f64| {
        // Ticks land on multiples of the step; a rounding residue at zero is zero (no "-0.00").
        let v = if v.abs() <= step.abs() * 1e-6 {
            0.0
        } else {
            *v
        };
        if scientific {
            if v == 0.0 {
                "0".into()
            } else {
                // enough mantissa digits to tell neighbouring ticks apart
                let digits = if step > 0.0 {
                    (magnitude.log10().floor() - step.log10().floor()).clamp(1.0, 6.0) as usize
                } else {
                    1
                };
                format!("{v:.digits$e}")
            }
        } else {
            format!("{v:.decimals$}")
        }
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let all = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| !panel.log_y || p.1 > 0.0)
    };
    let (t0, t1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let (t0, t1) = if t0.is_finite() && t1 > t0 {
        (t0, t1)
    } else {
        (0.0, 1.0)
    };
    let mut title = panel.title.clone();
    let (y0, y1) = if panel.log_y {
        log_range(all().map(|p| p.1))
    } else {
        // a start-up transient (the first 1 % of the run) that would flatten the rest
        // goes off scale, and the title says so
        let full = y_range(all().map(|p| p.1));
        let skip = t0 + 0.01 * (t1 - t0);
        let body = y_range(all().filter(|p| p.0 >= skip).map(|p| p.1));
        if full.1 - full.0 > 3.0 * (body.1 - body.0) {
            title.push_str(" (start-up off scale)");
            body
        } else {
            full
        }
    };
    // A series that sweeps its panel's height many times per pixel column (a long run's
    // oscillation, decimated to its envelope) is drawn 1 px wide: plotters' wider lines
    // break up on the near-vertical segments such a band is made of.
    let columns = f64::from(area.dim_in_pixel().0.max(1));
    let stroke_width = |points: &[(f64, f64)]| -> u32 {
        let swept: f64 = points.windows(2).map(|w| (w[1].1 - w[0].1).abs()).sum();
        if !panel.log_y && swept > 2.0 * columns * (y1 - y0) {
            1
        } else {
            2
        }
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(&title, (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(85);
    let labelled = panel.series.iter().filter(|s| !s.label.is_empty()).count();
    let corner = legend_corner(panel, (t0, t1), (y0, y1));
    macro_rules! body {
        ($chart:expr, $y_format:expr) => {{
            let mut chart = $chart;
            let x_format = tick_formatter(t0, t1);
            chart
                .configure_mesh()
                .light_line_style(GRID.mix(0.5))
                .bold_line_style(GRID)
                .max_light_lines(4)
                .x_desc("t (s)")
                .y_desc(panel.y_desc.as_str())
                .x_label_formatter(&x_format)
                .y_label_formatter(&$y_format)
                .label_style((FONT, 15))
                .axis_desc_style((FONT, 17))
                .draw()?;
            for series in &panel.series {
                let style = series.color.stroke_width(stroke_width(&series.points));
                let points = series
                    .points
                    .iter()
                    .copied()
                    .filter(|p| !panel.log_y || p.1 > 0.0);
                let drawn = if series.dashed {
                    chart.draw_series(DashedLineSeries::new(points, 10, 6, style))?
                } else {
                    chart.draw_series(LineSeries::new(points, style))?
                };
                // an unlabelled series (the lower half of a ± pair) has no legend entry
                if !series.label.is_empty() {
                    drawn
                        .label(series.label.as_str())
                        .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], style));
                }
            }
            // one series needs no legend: the title and the axis say what it is
            if labelled >= 2 {
                chart
                    .configure_series_labels()
                    .position(corner)
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.4))
                    .label_font((FONT, 15))
                    .draw()?;
            }
        }};
    }
    if panel.log_y {
        let chart = builder.build_cartesian_2d(t0..t1, (y0..y1).log_scale())?;
        body!(chart, |v: &f64| format!("{v:.0e}"));
    } else {
        let chart = builder.build_cartesian_2d(t0..t1, y0..y1)?;
        body!(chart, tick_formatter(y0, y1));
    }
    Ok(())
}

/// The plotted range of the positive values `v` on a log axis, with a decade of headroom
/// on top for the legend.
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (1e-12, 1.0);
    }
    // the tiny values of a sign change would stretch the axis over many empty decades
    let lo = lo.max(hi * 1e-9);
    (lo / 2.0, hi * 10.0)
}

/// The corner of a panel with the fewest points near it, for the legend (ties: upper right).
fn legend_corner(panel: &Panel, (t0, t1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let unit_y = |v: f64| {
        if panel.log_y {
            (v.max(y0).ln() - y0.ln()) / (y1.ln() - y0.ln())
        } else {
            (v - y0) / (y1 - y0)
        }
    };
    let mut count = [0usize; 4]; // upper right, upper left, lower right, lower left
    for s in &panel.series {
        for &(t, y) in &s.points {
            let (u, w) = ((t - t0) / (t1 - t0), unit_y(y));
            let (left, right, low, high) = (u < 0.35, u > 0.65, w < 0.3, w > 0.7);
            count[0] += usize::from(right && high);
            count[1] += usize::from(left && high);
            count[2] += usize::from(right && low);
            count[3] += usize::from(left && low);
        }
    }
    match (0..4).min_by_key(|&i| (count[i], i)).unwrap_or(0) {
        0 => SeriesLabelPosition::UpperRight,
        1 => SeriesLabelPosition::UpperLeft,
        2 => SeriesLabelPosition::LowerRight,
        _ => SeriesLabelPosition::LowerLeft,
    }
}
