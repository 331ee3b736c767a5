//! The firmware example (examples/cortex-m3) on an emulated Cortex-M3, against the host.
//!
//! `scripts/firmware.sh` builds the firmware for `thumbv7m-none-eabi` (soft-float `f32`)
//! and runs it in QEMU (`mps2-an385`); this test parses its report and compares it with the
//! same experiment run here on the host, in `f32` and `f64`. The host reference is the very
//! source the firmware runs: `examples/cortex-m3/src/experiment.rs`, included below.
//!
//! * Firmware `f32` vs host `f32`: **bit for bit** (max errors, peak torques, final state).
//!   Both execute the same Rust source on IEEE-754 binary32 with round-to-nearest-even:
//!   the soft-float `+ - * /` on the M3 (compiler-builtins' by default, or libgcc's with the
//!   feature `libgcc-float`) and SSE on the host are all correctly rounded; sin/cos are
//!   `fcm_runtime::trig` (integer arithmetic) and `sqrtf` is `libm`'s (correctly rounded)
//!   on both; Rust never contracts `a * b + c` into an FMA or reassociates. So any
//!   difference is a bug (in the toolchain, QEMU, or a target-specific code path).
//! * `f32` vs `f64`: within [`F32_F64_BOUND_RAD`], see there.
//!
//! The QEMU tests are reported as *ignored* (with the install command) on a machine
//! without `qemu-system-arm`, and the libgcc variant without `arm-none-eabi-gcc`: the build
//! script (build.rs) looks for them on `PATH`. CI installs both and fails if it cannot, so
//! CI never skips them. A missing `thumbv7m-none-eabi` target or a failing build is an
//! error, not a skip.

#[allow(dead_code)]
#[path = "../examples/cortex-m3/src/experiment.rs"]
mod experiment;

use std::path::Path;
use std::process::Command;

use experiment::{Summary, FULL_STEPS};

/// Bound on `|max_err_f32 - max_err_f64|` and on `|q_f32 - q_f64|` at the end, rad.
///
/// The closed loop forgets perturbations: inside the boundary layer the SMC makes the
/// sliding variable decay with rate `K / (phi M) > 4000 1/s` and `e` follow it with rate
/// `lambda = 800 1/s`, i.e. within ~1/(lambda dt) = 12.5 control periods. So the `f32`
/// run differs from the `f64` run by the rounding of the last ~dozen steps, not of all
/// 100 000. Per step, the dominant rounding is that of the state itself: `|q| <= 0.1 rad`
/// has an `f32` spacing of 7.5e-9 rad (half of it per rounding), and the desired state
/// `0.1 sin(pi t)` is evaluated at `pi t <= 31.4`, whose `f32` spacing 1.9e-6 rad becomes
/// 1.9e-7 rad in position after the factor 0.1. With ~12 steps of memory and a few
/// roundings per step that is of order 1e-7..1e-6 rad. Measured: max |e| 2.40e-7 rad in
/// `f32` against 6.6e-9 rad in `f64` (a difference of 2.3e-7 rad: the `f32` error *is* the
/// rounding, since with the jet known the paper's SMC cancels it exactly). The bound,
/// 2e-6 rad (1.1e-4 deg), is ~9x that, and far below what a wrong model, sign or
/// controller would show (an uncompensated jet moves the error by degrees).
const F32_F64_BOUND_RAD: f64 = 2e-6;

/// Relative bound on `|peak_tau_f32 - peak_tau_f64| / peak_tau_f64`. Inside the boundary
/// layer the switching term is `K s / phi`, `s = edot + lambda e`, so a state difference
/// `de` (bounded above) moves the torque by up to `K lambda de / phi` = 500 * 800 * 2e-6
/// = 0.8 N m in the worst case, and the roundings of `e` actually seen (~2.4e-7 rad) by
/// ~0.1 N m, 0.5 % of the ~17.5 N m peak. Measured: 3.4e-3 N m (0.02 %).
const PEAK_TAU_REL_BOUND: f64 = 0.005;

/// What the firmware printed.
#[derive(Debug)]
struct FirmwareReport {
    steps: u32,
    max_err_deg: [f64; 2],
    peak_tau: [f64; 2],
    max_err_bits: [u32; 2],
    peak_tau_bits: [u32; 2],
    final_state_bits: [u32; 4],
    pass: bool,
}

/// `key=value` of a report line starting with `record`.
fn field<'a>(text: &'a str, record: &str, key: &str) -> &'a str {
    let line = text
        .lines()
        .find(|l| l.split_whitespace().next() == Some(record))
        .unwrap_or_else(|| panic!("no `{record}` line in the firmware report:\n{text}"));
    line.split_whitespace()
        .find_map(|kv| kv.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
        .unwrap_or_else(|| panic!("no `{key}=` in `{line}`"))
}

fn floats<const N: usize>(s: &str) -> [f64; N] {
    let v: Vec<f64> = s.split(',').map(|x| x.parse().expect(s)).collect();
    v.try_into()
        .unwrap_or_else(|_| panic!("{N} numbers expected: {s}"))
}

fn hexes<const N: usize>(s: &str) -> [u32; N] {
    let v: Vec<u32> = s
        .split(',')
        .map(|x| u32::from_str_radix(x.trim_start_matches("0x"), 16).expect(s))
        .collect();
    v.try_into()
        .unwrap_or_else(|_| panic!("{N} words expected: {s}"))
}

fn parse(text: &str) -> FirmwareReport {
    FirmwareReport {
        steps: field(text, "fcm-firmware", "steps").parse().unwrap(),
        max_err_deg: floats(field(text, "result", "max_err_deg")),
        peak_tau: floats(field(text, "result", "peak_tau_nm")),
        max_err_bits: hexes(field(text, "bits", "max_err_rad")),
        peak_tau_bits: hexes(field(text, "bits", "peak_tau_nm")),
        final_state_bits: hexes(field(text, "bits", "final_state")),
        pass: field(text, "done", "pass") == "true",
    }
}

fn qemu_available() -> bool {
    Command::new("qemu-system-arm")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn bits<const N: usize>(v: [f32; N]) -> [u32; N] {
    v.map(f32::to_bits)
}

fn host_runs() -> (Summary<f32>, Summary<f64>) {
    (
        experiment::run::<f32>(FULL_STEPS, &mut ()),
        experiment::run::<f64>(FULL_STEPS, &mut ()),
    )
}

/// Checks the `f32` run against the `f64` run within the bounds above.
fn check_f32_against_f64(s32: &Summary<f32>, s64: &Summary<f64>) {
    assert!(s32.ok && s64.ok);
    for i in 0..2 {
        let (e32, e64) = (f64::from(s32.max_abs_error[i]), s64.max_abs_error[i]);
        assert!(
            (e32 - e64).abs() <= F32_F64_BOUND_RAD,
            "joint {i}: max |error| f32 {e32:e} vs f64 {e64:e} rad"
        );
        let (q32, q64) = (f64::from(s32.final_state[i]), s64.final_state[i]);
        assert!(
            (q32 - q64).abs() <= F32_F64_BOUND_RAD,
            "joint {i}: final q f32 {q32:e} vs f64 {q64:e} rad"
        );
        let (t32, t64) = (f64::from(s32.peak_abs_tau[i]), s64.peak_abs_tau[i]);
        assert!(
            (t32 - t64).abs() <= PEAK_TAU_REL_BOUND * t64,
            "joint {i}: peak |tau| f32 {t32} vs f64 {t64} N m"
        );
    }
}

/// The paper's scenario, frozen (`tests/scenarios/paper.toml`): the user's
/// models/scenarios.toml may change, the firmware's experiment is the paper's.
fn paper_scenarios() -> Vec<fcm_sim::scenario::Scenario> {
    use fcm_sim::scenario::{load_scenarios, RawExperiment};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    load_scenarios(
        &root.join("tests/scenarios/paper.toml"),
        &RawExperiment::default(),
    )
    .expect("tests/scenarios/paper.toml")
}

/// The experiment's constants are the paper scenario's (the firmware cannot read TOML):
/// its SMC gains, and its `smc_jet` disturbance is one force of [`experiment::JET_FORCE`]
/// N along `+x0` at link 2's centre of mass.
#[test]
fn host_reference_uses_the_paper_scenarios_gains_and_jet() {
    use fcm_sim::force::{Direction, ExternalForce, Point, Ramp};
    let scenarios = paper_scenarios();
    let smc_jet = scenarios
        .iter()
        .find(|s| s.name == "smc_jet")
        .expect("smc_jet");
    let g = smc_jet.smc.expect("[gains.smc]");
    assert_eq!(g.lambda, experiment::LAMBDA);
    assert_eq!(g.k, experiment::K);
    assert_eq!(g.phi, experiment::PHI);
    let jet = ExternalForce {
        point: Point::CentreOfMass(1),
        direction: Direction::Fixed([1.0, 0.0, 0.0]),
        magnitude: experiment::JET_FORCE,
        ramp: Ramp::None,
    };
    assert_eq!(smc_jet.disturbance.forces, [jet]);
    // Eq. (6) as corrected: F = rho pi D^2 / 4 v^2 = 754.3 N, the paper crate's
    assert_eq!(experiment::JET_FORCE, fcm_paper::jet::reaction_force());
    assert_eq!(fcm_paper::jet::paper(experiment::JET_FORCE), jet);
}

/// The host `f32` run agrees with the host `f64` run (no QEMU needed).
#[test]
fn host_f32_agrees_with_f64() {
    let (s32, s64) = host_runs();
    println!("host f32: {s32:?}\nhost f64: {s64:?}");
    check_f32_against_f64(&s32, &s64);
}

/// Runs `scripts/firmware.sh` on the M3 with `extra` arguments and checks its report: the
/// full 10 s, bit-identical to the host `f32` run, within the bounds of `f64`.
fn check_firmware(extra: &[&str], host: &(Summary<f32>, Summary<f64>)) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new("bash")
        .arg(root.join("scripts/firmware.sh"))
        .args(["--target", "thumbv7m-none-eabi"])
        .args(extra)
        .output()
        .expect("run scripts/firmware.sh");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "scripts/firmware.sh {extra:?} failed ({}):\n{stdout}\n{stderr}",
        out.status
    );
    println!("{stdout}");
    let fw = parse(&stdout);
    assert!(fw.pass, "the firmware reported a failure");
    assert_eq!(fw.steps, FULL_STEPS, "the test compares the full 10 s run");

    let (s32, s64) = host;
    println!(
        "max |error| deg: firmware f32 {:?}, host f32 {:?}, host f64 {:?}",
        fw.max_err_deg,
        s32.max_abs_error.map(|e| f64::from(e).to_degrees()),
        s64.max_abs_error.map(f64::to_degrees)
    );
    println!(
        "peak |tau| N m: firmware f32 {:?}, host f32 {:?}, host f64 {:?}",
        fw.peak_tau, s32.peak_abs_tau, s64.peak_abs_tau
    );

    // firmware f32 == host f32, bit for bit
    assert_eq!(fw.max_err_bits, bits(s32.max_abs_error), "max |error| bits");
    assert_eq!(fw.peak_tau_bits, bits(s32.peak_abs_tau), "peak |tau| bits");
    assert_eq!(
        fw.final_state_bits,
        bits(s32.final_state),
        "final state bits"
    );
    // and the printed decimals are those numbers
    for i in 0..2 {
        let e = f64::from(s32.max_abs_error[i] * (180.0 / std::f32::consts::PI));
        assert!((fw.max_err_deg[i] - e).abs() <= 1e-6 * e.abs());
        let t = f64::from(s32.peak_abs_tau[i]);
        assert!((fw.peak_tau[i] - t).abs() <= 1e-6 * t.abs());
    }
    // f32 vs f64 within the stated bounds
    check_f32_against_f64(s32, s64);
}

/// The firmware in QEMU, with compiler-builtins' soft-float (Rust's default):
/// bit-identical to the host `f32` run, within the bounds of `f64`. Ignored, with the
/// install command, where `qemu-system-arm` is missing (the build script looks).
#[test]
#[cfg_attr(
    not(fcm_has_qemu),
    ignore = "needs qemu-system-arm (apt-get install -y qemu-system-arm); CI installs it"
)]
fn firmware_in_qemu_matches_the_host() {
    assert!(
        qemu_available(),
        "qemu-system-arm was on PATH at build time but does not run"
    );
    check_firmware(&[], &host_runs());
}

/// The same with libgcc's hand-written Thumb-2 soft-float (`--libgcc-float`).
#[test]
#[cfg_attr(
    not(all(fcm_has_qemu, fcm_has_arm_gcc)),
    ignore = "needs qemu-system-arm and arm-none-eabi-gcc \
              (apt-get install -y qemu-system-arm gcc-arm-none-eabi); CI installs them"
)]
fn firmware_with_libgcc_soft_float_matches_the_host() {
    assert!(
        qemu_available(),
        "qemu-system-arm was on PATH at build time but does not run"
    );
    check_firmware(&["--libgcc-float"], &host_runs());
}
/// The host reference (the firmware's own experiment source, in `f64`) is the host
/// simulator's `smc_jet` experiment (`fcm simulate --experiment smc_jet`): same model, same
/// settings from the paper's scenario, so the same numbers up to `f64` rounding (the
/// simulator writes θ2 as 0.1 sin(πt + 90°) and integrates its own way around the runtime's
/// functions). Compared within the `f32`-vs-`f64` bounds, which are far looser.
#[test]
fn host_reference_agrees_with_fcm_simulate() {
    let mut scenarios = paper_scenarios();
    scenarios.retain(|s| s.name == "smc_jet");
    assert_eq!(
        scenarios.len(),
        1,
        "no experiment smc_jet in the paper's scenario"
    );
    let traces = fcm_sim::run_all(&scenarios, false).expect("fcm simulate smc_jet");
    let stats = fcm_sim::summary::joint_stats(&traces[0]);
    let s64 = experiment::run::<f64>(FULL_STEPS, &mut ());
    for (i, st) in stats.iter().enumerate() {
        let ours_deg = s64.max_abs_error[i].to_degrees();
        println!(
            "joint {i}: max |e| simulator {:e} deg, firmware source f64 {ours_deg:e} deg; \
             peak |tau| simulator {} N m, firmware source f64 {} N m",
            st.max_abs_error_deg, st.peak_abs_torque_nm, s64.peak_abs_tau[i]
        );
        assert!(
            (st.max_abs_error_deg - ours_deg).abs() <= F32_F64_BOUND_RAD.to_degrees(),
            "joint {i}: max |e| differs"
        );
        assert!(
            (st.peak_abs_torque_nm - s64.peak_abs_tau[i]).abs() <= 1e-3 * s64.peak_abs_tau[i],
            "joint {i}: peak |tau| differs"
        );
    }
}
