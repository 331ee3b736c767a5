//! The summary table: per experiment and joint, the computed figures next to the paper's.
//!
//! [`summary_markdown`] renders two Markdown tables with columns padded to equal width,
//! so the same text reads well printed on a terminal and rendered as Markdown:
//!
//! 1. per experiment and joint: max |e| (deg), RMS e (deg) and peak |τ| (N m), computed
//!    over every sample of the run, next to what the paper reports in Sections 5.1 and 5.2;
//! 2. per SMC experiment and joint: the ratio SMC/PD of max |e| and of peak |τ| against
//!    the PD experiment with the same jet, next to the ratio of the paper's numbers.
//!
//! Notes under the tables quote the paper's sentences the numbers were transcribed from
//! ([`PD_ERROR_SENTENCE`] and its siblings). The paper is a PDF conversion; where its text
//! is garbled (the SMC error sentence) the table says "ambiguous" and gives each reading.

use std::fmt::Write as _;

use super::scenario::ControllerKind;
use super::trace::Trace;

/// The figures computed from one joint of one experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointStats {
    /// Largest |q_des − q| over the run, degrees.
    pub max_abs_error_deg: f64,
    /// Root mean square of q_des − q over the run, degrees.
    pub rms_error_deg: f64,
    /// Largest |τ| commanded over the run, N m.
    pub peak_abs_torque_nm: f64,
}

/// The number of joints of `trace`: its joint names, or the width of its first sample.
pub fn joint_count(trace: &Trace) -> usize {
    if trace.joint_names.is_empty() {
        trace.q.width()
    } else {
        trace.joint_names.len()
    }
}

/// The name of joint `j` of `trace` (`joint j+1` if the trace names none).
pub fn joint_name(trace: &Trace, j: usize) -> String {
    match trace.joint_names.get(j) {
        Some(name) if !name.is_empty() => name.clone(),
        _ => format!("joint {}", j + 1),
    }
}

/// Max |e|, RMS e and peak |τ| of every joint of `trace`, over all its samples.
///
/// Samples missing a joint (ragged rows) are skipped; a joint without samples gets NaN.
pub fn joint_stats(trace: &Trace) -> Vec<JointStats> {
    if let Some(metrics) = &trace.metrics {
        // Accumulated over every sample in order during the run: the same numbers as below
        // on the full trace, to the last bit.
        return metrics
            .iter()
            .map(|m| JointStats {
                max_abs_error_deg: m.max_abs_error.to_degrees(),
                rms_error_deg: if m.samples == 0 {
                    f64::NAN
                } else {
                    (m.sum_sq_error_deg / m.samples as f64).sqrt()
                },
                peak_abs_torque_nm: m.peak_abs_torque,
            })
            .collect();
    }
    (0..joint_count(trace))
        .map(|j| {
            let errors: Vec<f64> = trace
                .q_des
                .iter()
                .zip(&trace.q)
                .filter_map(|(qd, q)| Some((qd.get(j)? - q.get(j)?).to_degrees()))
                .collect();
            let torques = trace.tau.iter().filter_map(|tau| tau.get(j).copied());
            let rms = if errors.is_empty() {
                f64::NAN
            } else {
                (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt()
            };
            JointStats {
                max_abs_error_deg: max_abs(errors.iter().copied()),
                rms_error_deg: rms,
                peak_abs_torque_nm: max_abs(torques),
            }
        })
        .collect()
}

/// Largest magnitude of `values`; NaN if there are none, NaN if any is NaN.
fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    let mut max: Option<f64> = None;
    for v in values {
        if v.is_nan() {
            return f64::NAN;
        }
        max = Some(max.map_or(v.abs(), |m| m.max(v.abs())));
    }
    max.unwrap_or(f64::NAN)
}

// ---------------------------------------------------------------------------------------------
// The paper's numbers
// ---------------------------------------------------------------------------------------------

/// Section 5.1, on Figures 9 and 11 (PD errors), verbatim from the converted text.
pub const PD_ERROR_SENTENCE: &str = "Figure 9 and 11 show that the errors of two joints are quite \
small (i.e., without disturbance, the error of the first a second joint is 0° and approximately \
7×10^{-3} °. On the other hand, under the disturbance of a water reaction, the error of first \
joint varies from -0.01° to 0.01° and second joint is varied from 0.005° to 0.014°).";

/// Section 5.1, on Figures 9 and 11 (PD torques), verbatim from the converted text.
pub const PD_TORQUE_SENTENCE: &str = "without disturbance, the input torques of the first and \
second link are approximately 11Nm and 0.3Nm, respectively, and under disturbance, the input \
torques of the first and second link are approximately 20Nm and 18Nm, respectively";

/// Section 5.2, on Figures 14 and 16 (SMC errors), verbatim from the converted text. It is
/// garbled: a clause is missing and one range runs from a number to itself.
pub const SMC_ERROR_SENTENCE: &str = "Figure 14 and 16 show that the errors of the two joints are \
very small (i.e., without a disturbance, the error of the first and second joint is 0° and from \
-0.25×10^{-5} degrees to 0.25×10^{-5} degrees to -2.2×10^{-3} degrees and that of the second \
joint varies from -1.87×10^{-3} degree to -1.87×10^{-3} degree).";

/// Section 5.2, on Figures 14 and 16 (SMC torques), verbatim from the converted text: word for
/// word the PD sentence of Section 5.1 ([`PD_TORQUE_SENTENCE`]).
pub const SMC_TORQUE_SENTENCE: &str = "without a disturbance, the input torques of the first and \
second link are approximately 11Nm and 0.3Nm, respectively, and under a disturbance, the input \
torques of the first and second link are approximately 20Nm and 18Nm, respectively";

/// Reading (a) of [`SMC_ERROR_SENTENCE`], the one the ratios use.
pub const SMC_READING_A: &str = "(a) a clause was lost in conversion: without the jet, joint 1 \
is 0° and joint 2 varies from -0.25×10^{-5}° to 0.25×10^{-5}°; [under the jet, joint 1 varies \
from (lost)] to -2.2×10^{-3}°, and joint 2 from -1.87×10^{-3}° to (+)1.87×10^{-3}° (one sign \
lost). Max |e| with the jet: joint 1 ≥ 2.2×10^{-3}° (taken as 2.2×10^{-3}°), joint 2 \
1.87×10^{-3}°.";

/// Reading (b) of [`SMC_ERROR_SENTENCE`]: the text taken literally.
pub const SMC_READING_B: &str = "(b) literally, every number is for the case without the jet: \
joint 1 is 0°, joint 2 runs from -0.25×10^{-5}° through 0.25×10^{-5}° to -2.2×10^{-3}° and \
(again) sits at -1.87×10^{-3}°; nothing is reported for the jet.";

/// One number the paper reports for one joint, as printed and as compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reported {
    /// The value or range as the paper prints it (readings separated where ambiguous).
    pub printed: &'static str,
    /// Its largest magnitude, comparable with our max |e| or peak |τ|; under reading (a)
    /// where the text is ambiguous; `None` if the text gives no number.
    pub max_abs: Option<f64>,
    /// Whether the converted text can be read more than one way here.
    pub ambiguous: bool,
}

impl Reported {
    const fn clear(printed: &'static str, max_abs: f64) -> Self {
        Reported {
            printed,
            max_abs: Some(max_abs),
            ambiguous: false,
        }
    }

    const fn ambiguous(printed: &'static str, max_abs: Option<f64>) -> Self {
        Reported {
            printed,
            max_abs,
            ambiguous: true,
        }
    }
}

/// What the paper reports for one of its four experiments, per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperResult {
    /// The paper's figure of torques and errors this describes.
    pub figure: u32,
    /// Position error, degrees, per joint.
    pub error_deg: [Reported; 2],
    /// Input torque, N m, per joint.
    pub torque_nm: [Reported; 2],
    /// Keys of the notes (quoted sentences) the numbers come from: error, torque.
    pub notes: [&'static str; 2],
}

/// PD without the jet (Figure 9); from [`PD_ERROR_SENTENCE`] and [`PD_TORQUE_SENTENCE`].
pub const PAPER_PD: PaperResult = PaperResult {
    figure: 9,
    error_deg: [Reported::clear("0", 0.0), Reported::clear("≈7×10⁻³", 7e-3)],
    torque_nm: [Reported::clear("≈11", 11.0), Reported::clear("≈0.3", 0.3)],
    notes: ["P1", "P2"],
};

/// PD with the jet (Figure 11); from [`PD_ERROR_SENTENCE`] and [`PD_TORQUE_SENTENCE`].
pub const PAPER_PD_JET: PaperResult = PaperResult {
    figure: 11,
    error_deg: [
        Reported::clear("-0.01 … 0.01", 0.01),
        Reported::clear("0.005 … 0.014", 0.014),
    ],
    torque_nm: [Reported::clear("≈20", 20.0), Reported::clear("≈18", 18.0)],
    notes: ["P1", "P2"],
};

/// SMC without the jet (Figure 14); from [`SMC_ERROR_SENTENCE`] (ambiguous for joint 2)
/// and [`SMC_TORQUE_SENTENCE`].
pub const PAPER_SMC: PaperResult = PaperResult {
    figure: 14,
    error_deg: [
        Reported::clear("0", 0.0),
        Reported::ambiguous(
            "ambiguous: (a) ±0.25×10⁻⁵; (b) -0.25×10⁻⁵ … -2.2×10⁻³",
            Some(0.25e-5),
        ),
    ],
    torque_nm: [Reported::clear("≈11", 11.0), Reported::clear("≈0.3", 0.3)],
    notes: ["S1", "S2"],
};

/// SMC with the jet (Figure 16); from [`SMC_ERROR_SENTENCE`] (ambiguous) and
/// [`SMC_TORQUE_SENTENCE`].
pub const PAPER_SMC_JET: PaperResult = PaperResult {
    figure: 16,
    error_deg: [
        Reported::ambiguous("ambiguous: (a) (lost) … -2.2×10⁻³; (b) none", Some(2.2e-3)),
        Reported::ambiguous("ambiguous: (a) ±1.87×10⁻³; (b) none", Some(1.87e-3)),
    ],
    torque_nm: [Reported::clear("≈20", 20.0), Reported::clear("≈18", 18.0)],
    notes: ["S1", "S2"],
};

/// The paper's result for the experiment of `trace`: by controller (`pd`, `smc`; the paper
/// has no robust SMC) and whether it has a jet (any disturbance but `none`); none for a run
/// that did not follow the paper's trajectory.
pub fn paper_result(trace: &Trace) -> Option<&'static PaperResult> {
    if !trace.paper_trajectory {
        return None;
    }
    let jet = trace.disturbance != "none";
    match (trace.controller, jet) {
        (ControllerKind::Pd, false) => Some(&PAPER_PD),
        (ControllerKind::Pd, true) => Some(&PAPER_PD_JET),
        (ControllerKind::Smc, false) => Some(&PAPER_SMC),
        (ControllerKind::Smc, true) => Some(&PAPER_SMC_JET),
        (ControllerKind::SmcRobust, _) => None,
    }
}

/// The notes under the tables: key and text.
const NOTES: [(&str, &str); 4] = [
    ("P1", PD_ERROR_SENTENCE),
    ("P2", PD_TORQUE_SENTENCE),
    ("S1", SMC_ERROR_SENTENCE),
    ("S2", SMC_TORQUE_SENTENCE),
];

// ---------------------------------------------------------------------------------------------
// SMC / PD
// ---------------------------------------------------------------------------------------------

/// Whether `trace` runs a sliding-mode controller (`smc`, `smc_robust`, ...).
pub fn is_smc(trace: &Trace) -> bool {
    trace.controller.is_smc()
}

/// The PD experiment an SMC experiment is compared with: `pd<suffix>` for `smc<suffix>`
/// (and `smc_robust<suffix>`), else the first PD experiment with the same disturbance.
pub fn pd_counterpart<'a>(smc: &Trace, traces: &'a [Trace]) -> Option<&'a Trace> {
    let pd = |t: &&Trace| t.controller == ControllerKind::Pd;
    let by_name = smc
        .experiment
        .strip_prefix(smc.controller.name())
        .map(|suffix| format!("pd{suffix}"))
        .and_then(|name| traces.iter().filter(pd).find(|t| t.experiment == name));
    by_name.or_else(|| {
        traces
            .iter()
            .filter(pd)
            .find(|t| t.disturbance == smc.disturbance)
    })
}

/// One row of the ratio table: an SMC experiment against its PD counterpart, one joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Ratio {
    /// The SMC experiment.
    pub smc: String,
    /// The PD experiment it is compared with.
    pub pd: String,
    /// Joint index.
    pub joint: usize,
    /// SMC max |e| / PD max |e|; `None` if PD's is zero.
    pub max_error: Option<f64>,
    /// SMC peak |τ| / PD peak |τ|; `None` if PD's is zero.
    pub peak_torque: Option<f64>,
}

/// The ratios SMC/PD of every SMC experiment of `traces` that has a PD counterpart.
pub fn ratios(traces: &[Trace]) -> Vec<Ratio> {
    let mut rows = Vec::new();
    for smc in traces.iter().filter(|t| is_smc(t)) {
        let Some(pd) = pd_counterpart(smc, traces) else {
            continue;
        };
        let (s, p) = (joint_stats(smc), joint_stats(pd));
        for (joint, (s, p)) in s.iter().zip(&p).enumerate() {
            rows.push(Ratio {
                smc: smc.experiment.clone(),
                pd: pd.experiment.clone(),
                joint,
                max_error: ratio(s.max_abs_error_deg, p.max_abs_error_deg),
                peak_torque: ratio(s.peak_abs_torque_nm, p.peak_abs_torque_nm),
            });
        }
    }
    rows
}

fn ratio(num: f64, den: f64) -> Option<f64> {
    (den != 0.0).then(|| num / den)
}

/// The paper's SMC/PD ratio of one quantity, from its two reported numbers.
fn paper_ratio(smc: &Reported, pd: &Reported) -> String {
    match (smc.max_abs, pd.max_abs) {
        (Some(s), Some(p)) if p != 0.0 => {
            let mark = if smc.ambiguous || pd.ambiguous {
                " (a)"
            } else {
                ""
            };
            format!("{}{mark}", format_ratio(s / p))
        }
        (Some(_), Some(_)) => "— (0/0)".into(),
        _ => "—".into(),
    }
}

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

/// An error in degrees or a torque in N m: three significant digits, scientific.
fn format_value(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3e}")
    } else {
        format!("{v}")
    }
}

/// A ratio: three decimals between 0.01 and 1000, otherwise scientific.
fn format_ratio(r: f64) -> String {
    if r.is_finite() && (r == 0.0 || (0.01..1000.0).contains(&r.abs())) {
        format!("{r:.3}")
    } else if r.is_finite() {
        format!("{r:.2e}")
    } else {
        format!("{r}")
    }
}

fn format_option_ratio(r: Option<f64>) -> String {
    r.map_or_else(|| "— (PD is 0)".into(), format_ratio)
}

/// Column alignment.
#[derive(Clone, Copy)]
enum Align {
    Left,
    Right,
}

/// A Markdown table with columns padded to equal width, so it also reads as plain text.
fn table(header: &[(&str, Align)], rows: &[Vec<String>]) -> String {
    let width = |s: &str| s.chars().count();
    let mut widths: Vec<usize> = header.iter().map(|(h, _)| width(h).max(3)).collect();
    for row in rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(width(cell));
        }
    }
    let pad = |s: &str, w: usize, align: Align| {
        let fill = " ".repeat(w.saturating_sub(width(s)));
        match align {
            Align::Left => format!("{s}{fill}"),
            Align::Right => format!("{fill}{s}"),
        }
    };
    let mut out = String::new();
    let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
    out.push_str(&line(
        header
            .iter()
            .zip(&widths)
            .map(|((h, a), &w)| pad(h, w, *a))
            .collect(),
    ));
    out.push_str(&line(
        header
            .iter()
            .zip(&widths)
            .map(|((_, a), &w)| match a {
                Align::Left => "-".repeat(w),
                Align::Right => format!("{}:", "-".repeat(w - 1)),
            })
            .collect(),
    ));
    for row in rows {
        out.push_str(&line(
            header
                .iter()
                .zip(&widths)
                .enumerate()
                .map(|(i, ((_, a), &w))| pad(row.get(i).map_or("", String::as_str), w, *a))
                .collect(),
        ));
    }
    out
}

/// Escapes the characters that would break a Markdown table cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The summary as Markdown: the per-experiment table, the SMC/PD ratio table and the notes
/// quoting the paper. Experiments absent from `traces` are simply not listed; the output
/// depends only on `traces` (same traces, same text).
pub fn summary_markdown(traces: &[Trace]) -> String {
    let mut out = String::new();
    out.push_str("## Tracking summary\n\n");
    out.push_str(
        "Computed over every sample of each run: max err = max |e| and RMS err of \
         e = q_des − q in degrees, peak τ = max |τ| of the commanded joint torque in N m. \
         The paper columns are the numbers of its Sections 5.1 and 5.2 \
         (Figures 9, 11, 14, 16), transcribed from the sentences quoted under \
         Notes; a range is printed as `lo … hi`, ± a range symmetric about 0.\n\n",
    );
    let mut rows = Vec::new();
    for trace in traces {
        let paper = paper_result(trace);
        for (j, stats) in joint_stats(trace).iter().enumerate() {
            let (paper_error, paper_torque) = match paper {
                Some(p) if j < 2 => (
                    format!("{} [{}]", p.error_deg[j].printed, p.notes[0]),
                    format!("{} [{}]", p.torque_nm[j].printed, p.notes[1]),
                ),
                _ => ("—".to_string(), "—".to_string()),
            };
            rows.push(vec![
                cell(&trace.experiment),
                cell(trace.controller.name()),
                cell(&trace.disturbance),
                cell(&joint_name(trace, j)),
                format_value(stats.max_abs_error_deg),
                format_value(stats.rms_error_deg),
                format_value(stats.peak_abs_torque_nm),
                paper.map_or_else(|| "—".to_string(), |p| format!("Fig. {}", p.figure)),
                cell(&paper_error),
                cell(&paper_torque),
            ]);
        }
    }
    if rows.is_empty() {
        out.push_str("(no experiments)\n");
    } else {
        out.push_str(&table(
            &[
                ("experiment", Align::Left),
                ("controller", Align::Left),
                ("disturbance", Align::Left),
                ("joint", Align::Left),
                ("max err (deg)", Align::Right),
                ("RMS err (deg)", Align::Right),
                ("peak τ (N m)", Align::Right),
                ("paper", Align::Left),
                ("paper err (deg)", Align::Left),
                ("paper τ (N m)", Align::Left),
            ],
            &rows,
        ));
    }

    out.push_str("\n## SMC / PD\n\n");
    out.push_str(
        "Ratio of the SMC experiment's max err and peak τ to those of the PD experiment with \
         the same jet (below 1: SMC smaller). The paper columns divide its reported numbers \
         (the largest magnitude of each range); (a) marks reading (a) of note [S1]. The paper \
         has no robust SMC, so robust rows have no paper ratio.\n\n",
    );
    let ratio_rows: Vec<Vec<String>> = ratios(traces)
        .iter()
        .map(|r| {
            let smc = traces.iter().find(|t| t.experiment == r.smc);
            let pd = traces.iter().find(|t| t.experiment == r.pd);
            let papers = match (smc, pd) {
                (Some(s), Some(p)) if s.controller == ControllerKind::Smc => {
                    paper_result(s).zip(paper_result(p))
                }
                _ => None,
            };
            let (paper_error, paper_torque) = match papers {
                Some((s, p)) if r.joint < 2 => (
                    paper_ratio(&s.error_deg[r.joint], &p.error_deg[r.joint]),
                    paper_ratio(&s.torque_nm[r.joint], &p.torque_nm[r.joint]),
                ),
                _ => ("—".to_string(), "—".to_string()),
            };
            let joint = smc.map_or_else(
                || format!("joint {}", r.joint + 1),
                |t| joint_name(t, r.joint),
            );
            vec![
                cell(&r.smc),
                cell(&r.pd),
                cell(&joint),
                format_option_ratio(r.max_error),
                format_option_ratio(r.peak_torque),
                paper_error,
                paper_torque,
            ]
        })
        .collect();
    if ratio_rows.is_empty() {
        out.push_str("(no SMC experiment with a PD counterpart)\n");
    } else {
        out.push_str(&table(
            &[
                ("SMC", Align::Left),
                ("PD", Align::Left),
                ("joint", Align::Left),
                ("max err SMC/PD", Align::Right),
                ("peak τ SMC/PD", Align::Right),
                ("paper err SMC/PD", Align::Right),
                ("paper τ SMC/PD", Align::Right),
            ],
            &ratio_rows,
        ));
    }

    out.push_str(&appendix_section(traces));
    out.push_str(&sliding_section(traces));
    out.push_str(&jet_sign_section(traces));
    out.push_str(&motors_section(traces));
    out.push_str(&long_runs_section(traces));

    out.push_str("\n## Notes\n\n");
    out.push_str(
        "The paper's sentences, verbatim from its PDF conversion (`../shared/paper/fcm-paper.txt`).\n\n",
    );
    for (key, text) in NOTES {
        let _ = writeln!(out, "- [{key}] \"{text}\"");
        if key == "S1" {
            let _ = writeln!(out, "  Ambiguous; readings:");
            let _ = writeln!(out, "  {SMC_READING_A}");
            let _ = writeln!(out, "  {SMC_READING_B}");
        }
        if key == "S2" {
            let _ = writeln!(
                out,
                "  Word for word the PD sentence [P2]; possibly copied rather than measured."
            );
        }
    }
    out
}

/// Whether `value` is what the paper reports (`reported`, of the same figure as the other
/// joint's `other`): within a factor 1.5, or for a reported 0, below 5 % of the other
/// joint's reported value (the paper reads its numbers off plots).
fn matches_paper(value: f64, reported: &Reported, other: &Reported) -> Option<bool> {
    let p = reported.max_abs?;
    if p == 0.0 {
        let scale = other.max_abs?;
        return Some(value.abs() <= 0.05 * scale);
    }
    Some((value.abs() / p).ln().abs() <= 1.5f64.ln())
}

/// The paper's numbers, the appendix's own equations (`<name>_appendix`, `fcm simulate
/// --plant appendix`) and the correct plant, side by side.
fn appendix_section(traces: &[Trace]) -> String {
    let mut rows = Vec::new();
    let mut verdicts: Vec<(String, bool, bool)> = Vec::new();
    for app in traces {
        let Some(base) = app.experiment.strip_suffix("_appendix") else {
            continue;
        };
        let Some(right) = traces.iter().find(|t| t.experiment == base) else {
            continue;
        };
        let Some(paper) = paper_result(right) else {
            continue;
        };
        let (sa, sr) = (joint_stats(app), joint_stats(right));
        for j in 0..sa.len().min(sr.len()).min(2) {
            let o = 1 - j;
            let verdict = |v: Option<bool>| match v {
                Some(true) => "yes",
                Some(false) => "no",
                None => "—",
            };
            let e = [
                matches_paper(
                    sa[j].max_abs_error_deg,
                    &paper.error_deg[j],
                    &paper.error_deg[o],
                ),
                matches_paper(
                    sr[j].max_abs_error_deg,
                    &paper.error_deg[j],
                    &paper.error_deg[o],
                ),
            ];
            // the paper's torque plots look swapped between the joints: compare both ways
            let t = [
                matches_paper(
                    sa[j].peak_abs_torque_nm,
                    &paper.torque_nm[j],
                    &paper.torque_nm[o],
                ),
                matches_paper(
                    sr[j].peak_abs_torque_nm,
                    &paper.torque_nm[j],
                    &paper.torque_nm[o],
                ),
                matches_paper(
                    sa[o].peak_abs_torque_nm,
                    &paper.torque_nm[j],
                    &paper.torque_nm[o],
                ),
                matches_paper(
                    sr[o].peak_abs_torque_nm,
                    &paper.torque_nm[j],
                    &paper.torque_nm[o],
                ),
            ];
            for (what, v) in [
                (
                    format!("{base} {} error", joint_name(right, j)),
                    [e[0], e[1]],
                ),
                (
                    format!("{base} {} torque", joint_name(right, j)),
                    [t[0], t[1]],
                ),
                (
                    format!("{base} {} torque, joints swapped", joint_name(right, j)),
                    [t[2], t[3]],
                ),
            ] {
                if let [Some(a), Some(r)] = v {
                    verdicts.push((what, a, r));
                }
            }
            rows.push(vec![
                cell(base),
                cell(&joint_name(right, j)),
                cell(paper.error_deg[j].printed),
                format_value(sa[j].max_abs_error_deg),
                format_value(sr[j].max_abs_error_deg),
                format!("{} / {}", verdict(e[0]), verdict(e[1])),
                cell(paper.torque_nm[j].printed),
                format_value(sa[j].peak_abs_torque_nm),
                format_value(sr[j].peak_abs_torque_nm),
                format!("{} / {}", verdict(t[0]), verdict(t[1])),
                format!("{} / {}", verdict(t[2]), verdict(t[3])),
            ]);
        }
    }
    if rows.is_empty() {
        return String::new();
    }
    let mut out = String::from("\n## The appendix's own equations\n\n");
    out.push_str(
        "Each paper experiment run twice: on the appendix's M, C, G exactly as printed (the \
         readings `fcm errata` names: m11 (a), C (b)) and on the correct, derived plant. A \
         value matches the paper where it is within a factor 1.5 of the reported one (for a \
         reported 0: below 5 % of the other joint's); \"appendix / correct\" in the match \
         columns, the torques also compared with the joints swapped.\n\n",
    );
    out.push_str(&table(
        &[
            ("experiment", Align::Left),
            ("joint", Align::Left),
            ("paper err (deg)", Align::Left),
            ("appendix plant", Align::Right),
            ("correct plant", Align::Right),
            ("err matches", Align::Left),
            ("paper τ (N m)", Align::Left),
            ("appendix plant", Align::Right),
            ("correct plant", Align::Right),
            ("τ matches", Align::Left),
            ("τ swapped matches", Align::Left),
        ],
        &rows,
    ));
    let only = |f: fn(&(String, bool, bool)) -> bool| {
        let v: Vec<&str> = verdicts
            .iter()
            .filter(|x| f(x))
            .map(|x| x.0.as_str())
            .collect();
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join("; ")
        }
    };
    let both = verdicts.iter().filter(|x| x.1 && x.2).count();
    let _ = write!(
        out,
        "\nReproduced by the appendix's equations and not by the correct plant: {}. By the \
         correct plant and not by the appendix's: {}. By both: {both} of the {} \
         comparisons. By neither: {}.\n\nIn both runs the SMC's own model is the correct \
         one (the generated M, C, G), so on the appendix's plant it meets a model error the \
         paper's own controller would not.\n",
        only(|x| x.1 && !x.2),
        only(|x| !x.1 && x.2),
        verdicts.len(),
        only(|x| !x.1 && !x.2),
    );
    out
}

/// What the sliding-mode controllers did: how far `s` came toward the boundary layer.
fn sliding_section(traces: &[Trace]) -> String {
    let mut rows = Vec::new();
    for t in traces {
        let Some(phi) = &t.boundary_layer else {
            continue;
        };
        for (j, &phi) in phi.iter().enumerate().take(joint_count(t)) {
            let s = t.max_abs_s(j);
            rows.push(vec![
                cell(&t.experiment),
                cell(&joint_name(t, j)),
                format!("{s:.3e}"),
                format_value(phi),
                format!("{:.1e}", s / phi),
                if s < phi { "never" } else { "yes" }.to_string(),
            ]);
        }
    }
    if rows.is_empty() {
        return String::new();
    }
    let mut out = String::from("\n## What the SMC does\n\n");
    out.push_str(
        "The switching term of Eq. 16 is K sat(s / phi): inside the boundary layer \
         (|s| < phi) it is the linear feedback K s / phi, and K acts as a switch only where \
         |s| reaches phi. Largest |s| over every sample of each run, in rad/s:\n\n",
    );
    out.push_str(&table(
        &[
            ("experiment", Align::Left),
            ("joint", Align::Left),
            ("max \\|s\\|", Align::Right),
            ("phi", Align::Right),
            ("max \\|s\\| / phi", Align::Right),
            ("saturated", Align::Left),
        ],
        &rows,
    ));
    out.push_str(
        "\nWhere |s| stays far inside the layer, the controller is computed torque plus a \
         stiff linear feedback and its switching gain K never switches: its robustness \
         margin is not used. A thinner layer lets K act, down to the edge of the sampled \
         loop's stability, phi > h K / (2 M_ii) for control period h; below it the loop \
         chatters at the control rate (`fcm sweep --param phi=LO:HI:N:log`). \
         `<name>_sliding.png` plots s against ±phi.\n",
    );
    out
}

/// The appendix's jet force read with either sign: pairs of runs whose disturbances are
/// `D` and `D_reversed` (otherwise the same experiment).
fn jet_sign_section(traces: &[Trace]) -> String {
    let mut rows = Vec::new();
    // `X` with `X_reversed`, and on the appendix's plant `X_appendix` with
    // `X_reversed_appendix`: the same plant on both sides
    let split = |name: &str| match name.strip_suffix("_appendix") {
        Some(base) => (base.to_string(), "_appendix"),
        None => (name.to_string(), ""),
    };
    for a in traces {
        let reversed = format!("{}_reversed", a.disturbance);
        let (base, plant) = split(&a.experiment);
        let Some(b) = traces.iter().find(|b| {
            b.disturbance == reversed
                && split(&b.experiment) == (format!("{base}_reversed"), plant)
                && b.controller == a.controller
                && b.paper_trajectory == a.paper_trajectory
                && b.drives.is_some() == a.drives.is_some()
                && b.motor.is_empty() == a.motor.is_empty()
        }) else {
            continue;
        };
        let change = |x: f64, y: f64| {
            if x == 0.0 {
                "—".to_string()
            } else {
                format!("{:+.1} %", 100.0 * (y / x - 1.0))
            }
        };
        let (sa, sb) = (joint_stats(a), joint_stats(b));
        for (j, (x, y)) in sa.iter().zip(&sb).enumerate() {
            rows.push(vec![
                cell(&a.experiment),
                cell(&b.experiment),
                cell(&joint_name(a, j)),
                format_value(x.max_abs_error_deg),
                format_value(y.max_abs_error_deg),
                change(x.max_abs_error_deg, y.max_abs_error_deg),
                format_value(x.peak_abs_torque_nm),
                format_value(y.peak_abs_torque_nm),
                change(x.peak_abs_torque_nm, y.peak_abs_torque_nm),
            ]);
        }
    }
    if rows.is_empty() {
        return String::new();
    }
    let mut out = String::from("\n## The jet's sign\n\n");
    out.push_str(
        "The appendix writes the jet as a force of magnitude F = 754.3 N at link 2's centre \
         of mass, along x0; its sign is a reading. The default (+F x0) is what the appendix's \
         tau1, tau2 give with F > 0, as the paper quotes it (\"the maximum disturbance force \
         is 754.3 (N)\"): their F terms are -J^T (F, 0, 0) exactly (`fcm errata`), and Eq. 7 \
         adds J^T F to the joint torque. Eq. 6's leading minus (F = -rho v A v^2) would flip \
         it; the reversed runs show what that changes:\n\n",
    );
    out.push_str(&table(
        &[
            ("+F x0", Align::Left),
            ("-F x0", Align::Left),
            ("joint", Align::Left),
            ("max err +F (deg)", Align::Right),
            ("max err -F (deg)", Align::Right),
            ("change", Align::Right),
            ("peak τ +F (N m)", Align::Right),
            ("peak τ -F (N m)", Align::Right),
            ("change", Align::Right),
        ],
        &rows,
    ));
    out
}

/// Which runs kept only every n-th recorded sample in memory (none: no section).
fn long_runs_section(traces: &[Trace]) -> String {
    let long: Vec<&Trace> = traces.iter().filter(|t| t.kept_every > 1).collect();
    if long.is_empty() {
        return String::new();
    }
    let mut out = String::from("\n## Long runs\n\n");
    out.push_str(
        "These runs recorded more samples than a run keeps in memory \
         (`fcm_sim::scenario::KEEP_AT_MOST`): their CSVs have every recorded sample, streamed \
         as they ran, and the tables above that say \"every sample\" are over every simulated \
         sample; the figures and the motors' table are from the kept ones, every n-th \
         recorded sample (the last one only if it is on their grid):\n\n",
    );
    for t in long {
        let _ = writeln!(
            out,
            "- `{}`: every {} ({} kept, {} s apart)",
            t.experiment,
            ordinal(t.kept_every),
            t.len(),
            format_value(if t.len() > 1 { t.t[1] - t.t[0] } else { 0.0 })
        );
    }
    out
}

/// `1st`, `2nd`, `3rd`, `4th`, ..., `11th`, ..., `32nd`.
pub fn ordinal(n: u64) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// `x` rad/s in rpm.
fn rpm(x: f64) -> f64 {
    x * 60.0 / std::f64::consts::TAU
}

/// The section on the motors ([`crate::drive`]) of the traces that have drive trains, with
/// the answers to "can the motors do what the controllers command?" and "what does a
/// self-locking stage do to the external torque's effect?"; empty if none has.
fn motors_section(traces: &[Trace]) -> String {
    let with: Vec<(&Trace, &[fcm_model::Drive])> = traces
        .iter()
        .filter_map(|t| t.drives.as_deref().map(|d| (t, d)))
        .collect();
    if with.is_empty() {
        return String::new();
    }
    let mut out = String::from("\n## The motors\n\n");
    out.push_str(
        "What each joint's drive train asks of its motor for the commanded joint torque \
         (`fcm_sim::drive`: through the gear's forward efficiency where the joint takes power, \
         its back-driving efficiency where the load gives power back, plus the torque that \
         accelerates the rotor), over the recorded samples, against the motor's ratings \
         (continuous torque for the RMS, peak torque, top speed); for a run through the \
         drives (`plant = \"drives\"`), the motor torques it recorded, and whether they \
         were at the motor's limit. `armature`: the rotor inertia reflected to the joint, \
         `N² J_rotor`, which a run on the links alone does not have and the motor supplies \
         on top. `held`: the share of the run in which a self-locking stage holds the load \
         by itself.\n\n",
    );
    let mut rows = Vec::new();
    let mut answers = Vec::new();
    let mut locking = Vec::new();
    for (trace, drives) in &with {
        let demand = crate::drive::motor_demand(trace, drives);
        let mut problems = Vec::new();
        let mut margins = Vec::new();
        for (j, (m, d)) in demand.iter().zip(drives.iter()).enumerate() {
            let name = joint_name(trace, j);
            let ratings = d.motor.as_ref().map(|r| {
                (
                    r.continuous_torque.to_f64(),
                    r.peak_torque.to_f64(),
                    r.max_speed.to_f64(),
                )
            });
            let (verdict, rating_cells) = match ratings {
                None => (
                    "no ratings".to_string(),
                    ["—".to_string(), "—".to_string(), "—".to_string()],
                ),
                Some((cont, peak, speed)) => {
                    let mut over = Vec::new();
                    if m.rms_torque() > cont {
                        over.push(format!(
                            "RMS torque {} N m > continuous {} N m",
                            format_value(m.rms_torque()),
                            format_value(cont)
                        ));
                    }
                    if m.peak_torque() > peak {
                        over.push(format!(
                            "peak torque {} N m > {} N m",
                            format_value(m.peak_torque()),
                            format_value(peak)
                        ));
                    }
                    if m.saturated_fraction() > 0.0 {
                        over.push(format!(
                            "at its torque limit {:.1} % of the run",
                            100.0 * m.saturated_fraction()
                        ));
                    }
                    if m.peak_speed() > speed {
                        over.push(format!(
                            "speed {:.0} rpm > {:.0} rpm",
                            rpm(m.peak_speed()),
                            rpm(speed)
                        ));
                    }
                    margins.push(format!(
                        "{name}: RMS {:.0} % of continuous, peak {:.0} % of peak torque, {:.0} % of top speed",
                        100.0 * m.rms_torque() / cont,
                        100.0 * m.peak_torque() / peak,
                        100.0 * m.peak_speed() / speed
                    ));
                    let verdict = if over.is_empty() {
                        "within".to_string()
                    } else {
                        problems.extend(over.iter().map(|o| format!("{name}: {o}")));
                        "EXCEEDS".to_string()
                    };
                    (
                        verdict,
                        [
                            format_value(cont),
                            format_value(peak),
                            format!("{:.0}", rpm(speed)),
                        ],
                    )
                }
            };
            if d.self_locking() && trace.disturbance != "none" {
                let ext = trace.tau_ext.iter().fold(0.0f64, |a, r| a.max(r[j].abs()));
                let passed = if trace.motor.is_empty() {
                    format!(
                        ", where a back-drivable gear (its forward efficiency both ways) would \
                         pass up to {} N m of the load to the motor",
                        format_value(m.peak_load_if_backdrivable())
                    )
                } else {
                    String::new()
                };
                locking.push(format!(
                    "`{}`, {name}: the load pushes back {:.0} % of the run, and there the worm \
                     takes its power, the motor giving only its rotor's torque (at most {} N m){passed}; \
                     the external torque, up to {} N m at the joint, cannot turn it",
                    trace.experiment,
                    100.0 * m.held_fraction(),
                    format_value(m.peak_torque_held()),
                    format_value(ext)
                ));
            }
            let n = d.ratio().to_f64();
            rows.push(vec![
                cell(&trace.experiment),
                cell(&name),
                format!("{}:1", d.ratio()),
                format_value(n * n * d.rotor_inertia.to_f64()),
                format_value(m.peak_torque()),
                format_value(m.rms_torque()),
                rating_cells[0].clone(),
                rating_cells[1].clone(),
                format!("{:.0}", rpm(m.peak_speed())),
                rating_cells[2].clone(),
                format_value(m.peak_power()),
                format!("{:.0} %", 100.0 * m.held_fraction()),
                verdict,
            ]);
        }
        answers.push(if problems.is_empty() {
            format!("- `{}`: yes ({}).", trace.experiment, margins.join("; "))
        } else {
            format!("- `{}`: **no**: {}.", trace.experiment, problems.join("; "))
        });
    }
    out.push_str(&table(
        &[
            ("experiment", Align::Left),
            ("joint", Align::Left),
            ("ratio", Align::Right),
            ("armature (kg m²)", Align::Right),
            ("peak τm (N m)", Align::Right),
            ("RMS τm (N m)", Align::Right),
            ("continuous", Align::Right),
            ("peak", Align::Right),
            ("peak speed (rpm)", Align::Right),
            ("top speed", Align::Right),
            ("peak power (W)", Align::Right),
            ("held", Align::Right),
            ("ratings", Align::Left),
        ],
        &rows,
    ));
    out.push_str("\n**Can the motors do what the controllers command?**\n\n");
    for a in &answers {
        let _ = writeln!(out, "{a}");
    }
    if !locking.is_empty() {
        out.push_str("\n**What does the self-locking worm do to the external torque?**\n\n");
        out.push_str(
            "Where the load pushes back, its power never reaches the motor: the worm's \
             friction takes it, and the joint moves only as the motor's own rotor does, so \
             the external torque alone cannot turn the joint; it still costs motor torque \
             while a joint moves against it. Runs on the links alone (`plant = \"links\"`) \
             let it move the joints freely; runs through the drives (`plant = \"drives\"`) \
             show what the worm changes.\n\n",
        );
        for l in &locking {
            let _ = writeln!(out, "- {l}.");
        }
    }
    out
}
