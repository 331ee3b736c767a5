//! The simulator's report: the summary's numbers on synthetic traces with known answers, the
//! SMC/PD ratio table, and the figures (written, well-formed, identical when written twice).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use fcm_sim::plot::write_figures;
use fcm_sim::scenario::ControllerKind;
use fcm_sim::summary::{joint_stats, ratios, summary_markdown};
use fcm_sim::trace::Trace;

/// Samples per second and length of the synthetic runs: 10 s at 1 kHz, 10 001 samples (more
/// than the plots keep, so decimation is exercised).
const RATE: usize = 1000;
const SECONDS: usize = 10;

/// A run tracking the paper's trajectory with error `e_j = amp_j sin(2πt)` (rad) and torque
/// `τ_j = peak_j cos(2πt)` (N m): max |e| = amp, RMS known in closed form, peak |τ| = peak.
fn synthetic(
    experiment: &str,
    controller: &str,
    disturbance: &str,
    amp: [f64; 2],
    peak: [f64; 2],
) -> Trace {
    let n = RATE * SECONDS + 1;
    let mut trace = Trace {
        experiment: experiment.into(),
        controller: ControllerKind::parse(controller).expect("a controller name"),
        disturbance: disturbance.into(),
        joint_names: vec!["yaw".into(), "pitch".into()],
        paper_trajectory: true,
        ..Trace::default()
    };
    for k in 0..n {
        let t = k as f64 / RATE as f64;
        let q_des = vec![0.1 * (PI * t).sin(), 0.1 * (PI * t).cos()];
        let e = (2.0 * PI * t).sin();
        let c = (2.0 * PI * t).cos();
        trace.t.push(t);
        trace
            .q
            .push(&[q_des[0] - amp[0] * e, q_des[1] - amp[1] * e]);
        trace.q_des.push(&q_des);
        trace.qd.push(&[0.0, 0.0]);
        trace.tau.push(&[peak[0] * c, peak[1] * c]);
        trace.tau_ext.push(&[0.0, 0.0]);
        if trace.controller.is_smc() {
            trace.s.push(&[0.0, 0.0]);
        }
    }
    trace
}

/// The four paper experiments with chosen amplitudes; SMC/PD ratios 0.1, 0.2 (error) and
/// 0.5, 2 (torque) without the jet, 0.25, 0.1 and 1, 0.5 with it.
fn four() -> Vec<Trace> {
    vec![
        synthetic("pd", "pd", "none", [1e-4, 2e-4], [11.0, 0.3]),
        synthetic("pd_jet", "pd", "paper", [2e-4, 3e-4], [20.0, 18.0]),
        synthetic("smc", "smc", "none", [1e-5, 4e-5], [5.5, 0.6]),
        synthetic("smc_jet", "smc", "paper", [5e-5, 3e-5], [20.0, 9.0]),
    ]
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn stats_are_the_known_amplitudes() {
    let trace = synthetic("pd", "pd", "none", [1e-4, 2e-4], [11.0, 0.3]);
    let stats = joint_stats(&trace);
    assert_eq!(stats.len(), 2);
    // 10 whole periods of sin² (mean 1/2) over n - 1 samples, plus sin(20π) = 0 at the end.
    let n = (RATE * SECONDS + 1) as f64;
    let rms_factor = (0.5 * (n - 1.0) / n).sqrt();
    for (j, (amp, peak)) in [(1e-4_f64, 11.0), (2e-4_f64, 0.3)].into_iter().enumerate() {
        let s = stats[j];
        assert!(close(s.max_abs_error_deg, amp.to_degrees(), 1e-9), "{s:?}");
        assert!(
            close(s.rms_error_deg, amp.to_degrees() * rms_factor, 1e-9),
            "{s:?}"
        );
        assert!(close(s.peak_abs_torque_nm, peak, 1e-12), "{s:?}");
    }
}

#[test]
fn summary_lists_every_experiment_with_the_paper_numbers() {
    let traces = four();
    let md = summary_markdown(&traces);
    for trace in &traces {
        for (j, s) in joint_stats(trace).iter().enumerate() {
            let name = &trace.joint_names[j];
            let row = md
                .lines()
                .find(|l| {
                    let cells: Vec<&str> = l.split('|').map(str::trim).collect();
                    cells.get(1) == Some(&trace.experiment.as_str())
                        && cells.get(4) == Some(&name.as_str())
                })
                .unwrap_or_else(|| panic!("no row for {} {name}:\n{md}", trace.experiment));
            for v in [s.max_abs_error_deg, s.rms_error_deg, s.peak_abs_torque_nm] {
                assert!(row.contains(&format!("{v:.3e}")), "{v:.3e} not in {row}");
            }
        }
    }
    // The paper's numbers sit next to ours; the garbled SMC sentence is flagged.
    assert!(md.contains("≈7×10⁻³ [P1]"), "{md}");
    assert!(md.contains("0.005 … 0.014 [P1]"), "{md}");
    assert!(md.contains("≈20 [P2]"), "{md}");
    assert!(md.contains("ambiguous: (a)"), "{md}");
    assert!(md.contains("[S1] \"Figure 14 and 16"), "{md}");
    // Same traces, same text.
    assert_eq!(md, summary_markdown(&traces));
}

#[test]
fn ratio_table_divides_smc_by_pd_with_the_same_jet() {
    let traces = four();
    let rows = ratios(&traces);
    let expected = [
        ("smc", "pd", 0, 0.1, 0.5),
        ("smc", "pd", 1, 0.2, 2.0),
        ("smc_jet", "pd_jet", 0, 0.25, 1.0),
        ("smc_jet", "pd_jet", 1, 0.1, 0.5),
    ];
    assert_eq!(rows.len(), expected.len(), "{rows:?}");
    for (r, (smc, pd, joint, e, tau)) in rows.iter().zip(expected) {
        assert_eq!((r.smc.as_str(), r.pd.as_str(), r.joint), (smc, pd, joint));
        assert!(close(r.max_error.unwrap(), e, 1e-9), "{r:?}");
        assert!(close(r.peak_torque.unwrap(), tau, 1e-12), "{r:?}");
    }
    let md = summary_markdown(&traces);
    let ratio_row = |smc: &str, joint: &str| {
        md.lines()
            .find(|l| {
                let cells: Vec<&str> = l.split('|').map(str::trim).collect();
                cells.len() == 9 && cells[1] == smc && cells[3] == joint
            })
            .unwrap_or_else(|| panic!("no ratio row {smc} {joint}:\n{md}"))
            .split('|')
            .map(|c| c.trim().to_string())
            .collect::<Vec<_>>()
    };
    let row = ratio_row("smc_jet", "yaw");
    assert_eq!(
        &row[4..8],
        ["0.250", "1.000", "0.220 (a)", "1.000"],
        "{row:?}"
    );
    let row = ratio_row("smc_jet", "pitch");
    assert_eq!(
        &row[4..8],
        ["0.100", "0.500", "0.134 (a)", "1.000"],
        "{row:?}"
    );
    let row = ratio_row("smc", "yaw");
    assert_eq!(
        &row[4..8],
        ["0.100", "0.500", "— (0/0)", "1.000"],
        "{row:?}"
    );
}

#[test]
fn missing_experiments_are_skipped() {
    let only_pd = vec![synthetic("pd", "pd", "none", [1e-4, 2e-4], [11.0, 0.3])];
    assert!(ratios(&only_pd).is_empty());
    let md = summary_markdown(&only_pd);
    assert!(md.contains("| pd "), "{md}");
    assert!(
        md.contains("(no SMC experiment with a PD counterpart)"),
        "{md}"
    );
    assert!(!md.contains("| smc"), "{md}");

    // A robust SMC run pairs with the PD run of the same name suffix, without paper ratios.
    let mut traces = four();
    traces.push(synthetic(
        "smc_robust_jet",
        "smc_robust",
        "paper",
        [1e-4, 1.5e-4],
        [10.0, 9.0],
    ));
    let robust: Vec<_> = ratios(&traces)
        .into_iter()
        .filter(|r| r.smc == "smc_robust_jet")
        .collect();
    assert_eq!(robust.len(), 2);
    assert!(robust.iter().all(|r| r.pd == "pd_jet"));
    assert!(close(robust[0].max_error.unwrap(), 0.5, 1e-9));

    assert!(summary_markdown(&[]).contains("(no experiments)"));
}

/// A folder under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("fcm-sim-report-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn figures_are_written_well_formed_and_deterministic() {
    let mut traces = four();
    traces.push(synthetic(
        "smc_robust_jet",
        "smc_robust",
        "paper",
        [1e-4, 1.5e-4],
        [10.0, 9.0],
    ));
    let (a, b) = (TempDir::new("a"), TempDir::new("b"));
    let written = write_figures(&traces, &a.0).expect("figures written");
    let again = write_figures(&traces, &b.0).expect("figures written again");

    let mut stems: Vec<String> = traces
        .iter()
        .flat_map(|t| {
            [
                format!("{}_angles", t.experiment),
                format!("{}_torques_errors", t.experiment),
            ]
        })
        .collect();
    stems.push("errors_pd_vs_smc".into());
    stems.push("errors_pd_vs_smc_jet".into());
    let expected: Vec<PathBuf> = stems
        .iter()
        .flat_map(|s| [a.0.join(format!("{s}.png")), a.0.join(format!("{s}.svg"))])
        .collect();
    assert_eq!(written, expected);
    assert_eq!(again.len(), written.len());

    for (path, other) in written.iter().zip(&again) {
        let bytes = read(path);
        match path.extension().and_then(|e| e.to_str()) {
            Some("png") => assert!(
                bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
                "{}",
                path.display()
            ),
            Some("svg") => {
                let text = std::str::from_utf8(&bytes).expect("SVG is UTF-8 text");
                assert!(text.trim_start().starts_with("<svg"), "{}", path.display());
                assert!(text.trim_end().ends_with("</svg>"), "{}", path.display());
                assert!(text.contains("Figure") || text.contains("not in the paper"));
                // Decimated: 10 001 samples per series would be far larger.
                assert!(
                    bytes.len() < 1_500_000,
                    "{} is {} bytes",
                    path.display(),
                    bytes.len()
                );
            }
            _ => panic!("unexpected file {}", path.display()),
        }
        assert!(
            bytes == read(other),
            "{} differs when written twice",
            path.display()
        );
    }

    let svg = String::from_utf8(read(&a.0.join("pd_jet_torques_errors.svg"))).unwrap();
    assert!(
        svg.contains("Figure 11: Joint torques and position errors"),
        "{}",
        &svg[..2000.min(svg.len())]
    );
    let svg = String::from_utf8(read(&a.0.join("errors_pd_vs_smc_jet.svg"))).unwrap();
    assert!(svg.contains("Figure 18: Position errors of the joints"));
    assert!(svg.contains("robust SMC (smc_robust_jet)"));
    // Angles figures show both the actual and the desired trajectory.
    let svg = String::from_utf8(read(&a.0.join("smc_angles.svg"))).unwrap();
    assert!(svg.contains("Figure 13: Joint angles") && svg.contains("desired q_d"));
}

#[test]
fn figures_of_nothing_is_nothing() {
    let dir = TempDir::new("empty");
    assert!(write_figures(&[], &dir.0).expect("no figures").is_empty());
}

/// With `FCM_REPORT_DIR` set, writes the synthetic report there for a look by eye.
#[test]
fn report_for_inspection() {
    let Some(dir) = std::env::var_os("FCM_REPORT_DIR") else {
        return;
    };
    let dir = PathBuf::from(dir);
    let traces = four();
    write_figures(&traces, &dir).expect("figures written");
    std::fs::write(dir.join("summary.md"), summary_markdown(&traces)).expect("summary written");
}

/// A drive train of ratio 1150 with a self-locking worm (forward efficiency 0.3) and motor
/// ratings `continuous`, `peak` (N m), top speed 10,000 rpm.
fn worm_drive(continuous: f64, peak: f64) -> fcm_model::Drive {
    use fcm_model::{Drive, GearStage, MotorRatings, Number};
    let f = |x: f64| Number::float(x).unwrap();
    Drive {
        stages: vec![
            GearStage {
                ratio: Number::int(23),
                efficiency: f(0.75),
                backdrive_efficiency: None,
            },
            GearStage {
                ratio: Number::int(50),
                efficiency: f(0.4),
                backdrive_efficiency: Some(Number::ZERO),
            },
        ],
        motor: Some(MotorRatings {
            continuous_torque: f(continuous),
            peak_torque: f(peak),
            max_speed: f(10_000.0 * std::f64::consts::TAU / 60.0),
        }),
        ..Drive::default()
    }
}

#[test]
fn the_motors_section_answers_both_questions_from_the_traces() {
    // a joint torque of 20 cos(2 pi t) N m at a joint speed of 0.3 sin(2 pi t) rad/s: the
    // joint takes power half of the time (20 / (1150 * 0.3) = 0.058 N m of the motor then)
    let mut pd_jet = synthetic("pd_jet", "pd", "paper", [2e-4, 3e-4], [20.0, 18.0]);
    for (k, qd) in pd_jet.qd.iter_mut().enumerate() {
        let t = pd_jet.t[k];
        qd.fill(0.3 * (2.0 * PI * t).sin());
    }
    for r in pd_jet.tau_ext.iter_mut() {
        r.copy_from_slice(&[12.0, 7.0]);
    }
    pd_jet.drives = Some(vec![worm_drive(0.06, 0.3), worm_drive(0.02, 0.2)]);
    let md = fcm_sim::summary::summary_markdown(&[pd_jet.clone()]);
    assert!(md.contains("## The motors"), "{md}");
    assert!(md.contains("| pd_jet     | yaw   | 1150:1 |"), "{md}");
    // yaw within its ratings, pitch over its continuous 0.02 N m
    assert!(md.contains("- `pd_jet`: **no**: pitch: RMS torque"), "{md}");
    assert!(!md.contains("yaw: RMS torque"), "{md}");
    let demand = fcm_sim::drive::motor_demand(&pd_jet, pd_jet.drives.as_ref().unwrap());
    let want = 20.0 / (1150.0 * 0.3);
    assert!((demand[0].peak_torque() - want).abs() < 1e-3 * want);
    assert!((demand[0].held_fraction() - 0.5).abs() < 0.01);
    assert!(
        md.contains("the external torque, up to 1.200e1 N m at the joint, cannot turn it"),
        "{md}"
    );
    // no drive trains, no section
    let plain = fcm_sim::summary::summary_markdown(&four());
    assert!(!plain.contains("## The motors"));
}

#[test]
fn the_summary_says_whether_s_reached_the_layer_and_what_the_jets_sign_changes() {
    let mut smc = synthetic("smc_jet", "smc", "paper", [1e-4, 1e-4], [20.0, 18.0]);
    smc.boundary_layer = Some(vec![1.0, 0.01]);
    for r in &mut smc.s {
        r.copy_from_slice(&[0.04, -0.02]); // inside phi = 1, beyond phi = 0.01
    }
    let pd = synthetic("pd_jet", "pd", "paper", [1e-4, 2e-4], [20.0, 18.0]);
    let pd_rev = synthetic(
        "pd_jet_reversed",
        "pd",
        "paper_reversed",
        [1.1e-4, 2e-4],
        [21.0, 18.0],
    );
    // the same pair on the appendix's plant: each pairs with its own plant's run only
    let mut pd_app = pd.clone();
    pd_app.experiment = "pd_jet_appendix".into();
    let mut pd_rev_app = pd_rev.clone();
    pd_rev_app.experiment = "pd_jet_reversed_appendix".into();
    let text = summary_markdown(&[pd, pd_rev, smc, pd_app, pd_rev_app]);
    let section = |title: &str| {
        let start = text
            .find(title)
            .unwrap_or_else(|| panic!("no {title}:\n{text}"));
        let rest = &text[start + title.len()..];
        rest[..rest.find("\n## ").unwrap_or(rest.len())].to_string()
    };
    let sliding = section("## What the SMC does");
    let rows: Vec<&str> = sliding
        .lines()
        .filter(|l| l.starts_with("| smc_jet"))
        .collect();
    assert_eq!(rows.len(), 2, "{sliding}");
    assert!(
        rows[0].contains("4.000e-2") && rows[0].contains("never"),
        "{}",
        rows[0]
    );
    assert!(
        rows[1].contains("2.000e-2") && rows[1].contains("yes"),
        "{}",
        rows[1]
    );
    let sign = section("## The jet's sign");
    let rows: Vec<&str> = sign
        .lines()
        .filter(|l| l.starts_with("| pd_jet "))
        .collect();
    assert_eq!(rows.len(), 2, "{sign}");
    let app: Vec<&str> = sign
        .lines()
        .filter(|l| l.starts_with("| pd_jet_appendix "))
        .collect();
    assert_eq!(app.len(), 2, "{sign}");
    assert!(
        app.iter().all(|l| l.contains("pd_jet_reversed_appendix")),
        "{sign}"
    );
    assert!(
        rows[0].contains("+10.0 %") && rows[0].contains("+5.0 %"),
        "{}",
        rows[0]
    );
    assert!(rows[1].contains("+0.0 %"), "{}", rows[1]);
    // no reversed pair, no section; no SMC, no sliding section
    let plain = summary_markdown(&four()[..2]);
    assert!(!plain.contains("## The jet's sign") && !plain.contains("## What the SMC does"));
}
