//! The derivation's cost is bounded by its work limit (`max_derivation_work`, default
//! `fcm_dynamics::MAX_WORK`), and long, oblique chains within it derive correctly.
//!
//! - A 12-joint chain whose every twist (±30°) and joint offset (17°) is oblique, with
//!   offsets in a and d and full inertia tensors (the worst case for the simplifier: every
//!   constant angle adds sine-cosine atoms), derives within the default limit and agrees
//!   with the independent numeric reference (RNEA, CRBA on nalgebra) at random states.
//! - A 30-joint oblique chain with a small limit is stopped early with a located error,
//!   after work close to the limit, instead of running for minutes and gigabytes.

use fcm_dynamics::DeriveOptions;
use fcm_model::parse_model;

/// An `n`-joint revolute chain, every constant angle oblique.
fn oblique(n: usize, extra_model_lines: &str) -> String {
    let mut s = format!(
        "[model]\nname = \"oblique{n}\"\nconvention = \"standard\"\n\
         gravity = [\"0 m/s^2\", \"0 m/s^2\", \"-9.81 m/s^2\"]\nmax_joints = 64\n\
         accept_singular_mass_matrix = true\n{extra_model_lines}\n"
    );
    for i in 0..n {
        s += &format!(
            "[[joints]]\ntype = \"revolute\"\na = \"{} mm\"\nalpha = \"{} deg\"\nd = \"{} mm\"\n\
             theta = \"17 deg\"\nlimits = [\"-180 deg\", \"180 deg\"]\n\n",
            100 + 10 * (i % 3),
            if i % 2 == 0 { 30 } else { -30 },
            50 + 5 * (i % 4)
        );
    }
    for i in 0..n {
        s += &format!(
            "[[links]]\nmass = \"{}.5 kg\"\ncom = [\"21 mm\", \"-13 mm\", \"34 mm\"]\n\
             inertia = {{ ixx = \"0.031 kg m^2\", iyy = \"0.027 kg m^2\", izz = \"0.012 kg m^2\", \
             ixy = \"0.001 kg m^2\", ixz = \"-0.0007 kg m^2\", iyz = \"0.0004 kg m^2\" }}\n\n",
            1 + i % 3
        );
    }
    s + &format!("[tool]\nlink = {n}\npoint = [\"0 mm\", \"0 mm\", \"0 mm\"]\naxis = [0, 0, 1]\n")
}

/// A deterministic state in [-1, 1) rad per joint.
fn state(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = fcm_model::SplitMix64::new(seed);
    (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect()
}

#[test]
fn a_12_joint_oblique_chain_derives_within_the_limit_and_is_right() {
    let n = 12;
    let model = parse_model(&oblique(n, ""), "oblique12.toml").unwrap();
    let d = fcm_dynamics::derive_model(&model, &DeriveOptions::default())
        .unwrap_or_else(|e| panic!("{}", fcm_model::render_error(&e)));
    let code = fcm_codegen::generate(&d, &fcm_codegen::module_info(&model, "oblique12.toml"));
    syn::parse_file(&code.code).expect("the generated code parses");
    let reference = fcm_reference::RefModel::new(&model.chain);
    for seed in 1..=3 {
        let (q, qd, qdd) = (state(n, seed), state(n, seed + 10), state(n, seed + 20));
        let tau = d.evaluate(&d.inverse_dynamics, &q, &qd, &qdd, &[0.0; 3]);
        let want = fcm_reference::rnea(&reference, &q, &qd, &qdd);
        let m = fcm_reference::crba(&reference, &q);
        let scale = want.amax().max(1.0);
        for k in 0..n {
            assert!(
                (tau[k] - want[k]).abs() <= 1e-10 * scale,
                "tau[{k}]: {} vs {}",
                tau[k],
                want[k]
            );
            let row = d.evaluate(&d.mass_matrix[k], &q, &qd, &qdd, &[0.0; 3]);
            for j in 0..n {
                assert!(
                    (row[j] - m[(k, j)]).abs() <= 1e-10 * m.amax(),
                    "M[{k}][{j}]"
                );
            }
        }
        // C qd from the Christoffel matrix, against the Newton-Euler bias at qdd = 0
        let c_qd: Vec<f64> = (0..n)
            .map(|k| {
                let row = d.evaluate(&d.coriolis_matrix[k], &q, &qd, &qdd, &[0.0; 3]);
                row.iter().zip(&qd).map(|(c, v)| c * v).sum()
            })
            .collect();
        let g = fcm_reference::rnea(&reference, &q, &vec![0.0; n], &vec![0.0; n]);
        let bias = fcm_reference::rnea(&reference, &q, &qd, &vec![0.0; n]);
        for k in 0..n {
            let want = bias[k] - g[k];
            assert!(
                (c_qd[k] - want).abs() <= 1e-9 * bias.amax().max(1.0),
                "(C qd)[{k}]: {} vs {want}",
                c_qd[k]
            );
        }
    }
}

#[test]
fn a_30_joint_oblique_chain_stops_early_with_a_located_error() {
    let limit = 100_000;
    let text = oblique(30, &format!("max_derivation_work = {limit}"));
    let model = parse_model(&text, "oblique30.toml").unwrap();
    assert_eq!(model.max_derivation_work, limit);
    let e = fcm_dynamics::derive_model(&model, &DeriveOptions::default()).unwrap_err();
    let shown = fcm_model::render_error(&e);
    assert_eq!((e.line, e.field.as_str()), (1, "model"), "{shown}");
    assert!(shown.contains("30-joint chain"), "{shown}");
    assert!(shown.contains("max_derivation_work = 400000"), "{shown}");
    // The same through the command line, with a non-zero exit and nothing on stdout.
    let dir = std::env::temp_dir().join(format!("fcm-long-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("oblique30.toml");
    std::fs::write(&path, &text).unwrap();
    for cmd in ["emit", "derive"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_fcm"))
            .args([cmd, "--model"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(!out.status.success(), "fcm {cmd}");
        assert!(out.stdout.is_empty(), "fcm {cmd} printed a half result");
        assert!(String::from_utf8_lossy(&out.stderr).contains("exceeded its work limit"));
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_work_limit_bounds_the_work() {
    // The default limit leaves room for a 6-joint oblique chain; a tiny one stops it and
    // says what it stopped.
    let model = parse_model(&oblique(6, ""), "oblique6.toml").unwrap();
    let options = |max_work| DeriveOptions {
        max_work,
        ..DeriveOptions::default()
    };
    assert!(fcm_dynamics::try_derive(&model.chain, &options(fcm_dynamics::MAX_WORK)).is_ok());
    let e = fcm_dynamics::try_derive(&model.chain, &options(1_000)).unwrap_err();
    assert_eq!((e.joints, e.oblique_angles, e.max_work), (6, 12, 1_000));
}
