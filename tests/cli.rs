//! The command-line tool: the build-time generated model and `fcm eval`'s run-time
//! derivation agree; output is identical across processes (hash seeds); errors are clear.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fcm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fcm"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("fcm runs")
}

fn parse(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "fcm failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

/// A JSON array of numbers.
fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// A JSON array of rows of numbers.
fn matrix(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("an array of rows")
        .iter()
        .map(numbers)
        .collect()
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * scale.max(1.0)
}

/// The user's model (`models/fcm.toml`, or `FCM_MODEL`), as a command-line argument.
fn user_model() -> String {
    fcm_test_models::user_model().display().to_string()
}

/// The frozen copy of the paper's model, for the checks of the paper's numbers.
const PAPER_MODEL: &str = "tests/models/fcm_paper.toml";

#[test]
fn eval_agrees_with_the_compiled_in_model() {
    let user = user_model();
    let states: [([f64; 2], [f64; 2], [f64; 2]); 4] = [
        ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
        ([0.3, -0.2], [1.0, 2.0], [0.5, -1.0]),
        ([-2.5, 1.4], [-0.7, 0.3], [3.0, 2.0]),
        ([6.0, 3.1], [2.0, -2.0], [-5.0, 5.0]),
    ];
    for (q, qd, qdd) in states {
        // any torques: ten times the accelerations
        let tau = qdd.map(|x| 10.0 * x);
        let out = fcm(&[
            "eval",
            "--model",
            &user,
            "--q",
            &list(&q),
            "--qd",
            &list(&qd),
            "--qdd",
            &list(&qdd),
            "--tau",
            &list(&tau),
            "--json",
        ]);
        let v = parse(&out);
        // every output of the registry with an `fcm eval` key, against the generated code
        let outputs: Vec<_> = fcm_dynamics::OUTPUTS
            .iter()
            .filter_map(|o| Some((o.eval_key?, o.name)))
            .collect();
        let obj = v.as_object().expect("object");
        // and with --tau the derivatives of forward dynamics
        assert_eq!(
            obj.len(),
            outputs.len() + 3,
            "exactly the registry's keys, Minv, dqdd_dq, dqdd_dqd"
        );
        let get = |k: &str| -> Vec<f64> {
            let x = &v[k];
            let flat: Vec<serde_json::Value> = match x {
                serde_json::Value::Number(_) => vec![x.clone()],
                _ => match x.as_array().and_then(|a| a.first()) {
                    Some(serde_json::Value::Array(_)) => x
                        .as_array()
                        .unwrap()
                        .iter()
                        .flat_map(|r| r.as_array().unwrap().clone())
                        .collect(),
                    _ => x.as_array().expect("array").clone(),
                },
            };
            flat.iter().map(|e| e.as_f64().expect("number")).collect()
        };
        let expected: Vec<(&str, Vec<f64>)> = outputs
            .iter()
            .map(|&(key, name)| {
                let parts = fcm_test_models::fcm::evaluate(
                    name,
                    &q,
                    &qd,
                    &qdd,
                    &tau,
                    &[0.0; 3],
                    &[[0.0; 3]; 2],
                )
                .unwrap_or_else(|| panic!("no generated {name}"));
                (key, parts.concat())
            })
            .chain({
                let (_, dq, dqd, minv) = fcm_runtime::dynamics::forward_dynamics_derivatives(
                    &fcm_test_models::fcm::Model,
                    &q,
                    &qd,
                    &tau,
                );
                [
                    ("Minv", minv.concat()),
                    ("dqdd_dq", dq.concat()),
                    ("dqdd_dqd", dqd.concat()),
                ]
            })
            .collect();
        for (k, want) in expected {
            let got = get(k);
            assert_eq!(got.len(), want.len(), "{k}");
            let scale = want.iter().fold(0.0f64, |s, x| s.max(x.abs()));
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    close(*g, *w, scale),
                    "{k} at {q:?}: eval {g} vs compiled {w}"
                );
            }
        }
    }
}

/// `fcm linearize`: `A` and `B` against differences of the generated forward dynamics, and
/// the zero-order-hold `Ad`, `Bd` against integrating `xdot = A x + B u` over one sample
/// with `u` held (RK4, 1,000 substeps).
#[test]
fn linearize_agrees_with_the_dynamics_and_with_integration() {
    use fcm_test_models::fcm as generated;
    let user = user_model();
    let (q, qd, tau, dt) = ([0.3, -0.7], [0.8, -1.1], [2.0, 3.0], 0.01);
    let out = fcm(&[
        "linearize",
        "--model",
        &user,
        "--q",
        &list(&q),
        "--qd",
        &list(&qd),
        "--tau",
        &list(&tau),
        "--dt",
        "0.01",
        "--json",
    ]);
    let v = parse(&out);
    let (a, b, ad, bd) = (
        matrix(&v["A"]),
        matrix(&v["B"]),
        matrix(&v["Ad"]),
        matrix(&v["Bd"]),
    );
    assert_eq!((a.len(), a[0].len(), b.len(), b[0].len()), (4, 4, 4, 2));
    // x = (q, qd): the first rows are the identity on qd, the last the dynamics
    let f = |x: &[f64; 4], u: &[f64; 2]| -> [f64; 4] {
        let qdd = generated::forward_dynamics(&[x[0], x[1]], &[x[2], x[3]], u);
        [x[2], x[3], qdd[0], qdd[1]]
    };
    let x0 = [q[0], q[1], qd[0], qd[1]];
    let h = 1e-6;
    for j in 0..4 {
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp, &tau), f(&xm, &tau));
        for i in 0..4 {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            assert!(
                (a[i][j] - fd).abs() < 1e-6 * fd.abs().max(1.0),
                "A[{i}][{j}] = {} vs {fd}",
                a[i][j]
            );
        }
    }
    for j in 0..2 {
        let (mut up, mut um) = (tau, tau);
        up[j] += 1.0;
        um[j] -= 1.0;
        let (fp, fm) = (f(&x0, &up), f(&x0, &um));
        for i in 0..4 {
            let fd = (fp[i] - fm[i]) / 2.0;
            assert!(
                (b[i][j] - fd).abs() < 1e-12 * fd.abs().max(1.0),
                "B[{i}][{j}] = {} vs {fd}",
                b[i][j]
            );
        }
    }
    // the linear system from x = e_j (u = 0) and from x = 0 under u = e_j, one sample
    let linear = |x: &[f64; 4], u: &[f64; 2]| -> [f64; 4] {
        std::array::from_fn(|i| {
            (0..4).map(|k| a[i][k] * x[k]).sum::<f64>()
                + (0..2).map(|k| b[i][k] * u[k]).sum::<f64>()
        })
    };
    let integrate = |mut x: [f64; 4], u: [f64; 2]| -> [f64; 4] {
        let steps = 1000;
        let h = dt / f64::from(steps);
        for _ in 0..steps {
            let k1 = linear(&x, &u);
            let k2 = linear(&std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]), &u);
            let k3 = linear(&std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]), &u);
            let k4 = linear(&std::array::from_fn(|i| x[i] + h * k3[i]), &u);
            x = std::array::from_fn(|i| {
                x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        x
    };
    for j in 0..4 {
        let x = integrate(
            std::array::from_fn(|i| f64::from(u8::from(i == j))),
            [0.0; 2],
        );
        for (i, (row, xi)) in ad.iter().zip(x).enumerate() {
            assert!(
                (row[j] - xi).abs() < 1e-12,
                "Ad[{i}][{j}] = {} vs {xi}",
                row[j]
            );
        }
    }
    for j in 0..2 {
        let x = integrate(
            [0.0; 4],
            std::array::from_fn(|i| f64::from(u8::from(i == j))),
        );
        for (i, (row, xi)) in bd.iter().zip(x).enumerate() {
            assert!(
                (row[j] - xi).abs() < 1e-12,
                "Bd[{i}][{j}] = {} vs {xi}",
                row[j]
            );
        }
    }
    // bad arguments: located, no output
    for (args, want) in [
        (
            &["linearize", "--model", user.as_str(), "--q", "0.1"][..],
            "--q has 1 values but the model has 2 joints",
        ),
        (
            &[
                "linearize",
                "--model",
                user.as_str(),
                "--q",
                "0,0",
                "--dt",
                "0",
            ][..],
            "--dt must be a positive",
        ),
        (
            &[
                "linearize",
                "--model",
                user.as_str(),
                "--q",
                "0,0",
                "--tau",
                "1,nan",
            ][..],
            "--tau contains NaN",
        ),
        (
            &[
                "linearize",
                "--model",
                user.as_str(),
                "--q",
                "0,0",
                "--qd",
                "1e55,1e55",
                "--dt",
                "1",
            ][..],
            "is too long for this state",
        ),
        (
            &[
                "linearize",
                "--model",
                user.as_str(),
                "--q",
                "0,0",
                "--dt",
                "1e45",
            ][..],
            "is too long for this state",
        ),
    ] {
        let out = fcm(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(out.stdout.is_empty(), "{args:?} printed output");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

/// `fcm linearize` on a model with drive trains linearises the plant with their friction,
/// `M qdd + C qd + G + friction(qd) = tau`: its `A` against differences of the generated
/// `forward_dynamics` and `joint_friction`, and its default torque holding the state at zero
/// acceleration.
#[test]
fn linearize_includes_the_drive_trains_friction() {
    use fcm_test_models::drives as generated;
    let (q, qd) = ([0.3, -0.7, 0.2, 0.5], [0.8, -1.1, 0.05, 2.0]);
    let out = fcm(&[
        "linearize",
        "--model",
        "tests/models/drives.toml",
        "--q",
        &list(&q),
        "--qd",
        &list(&qd),
        "--json",
    ]);
    let v = parse(&out);
    let a = matrix(&v["A"]);
    let tau: [f64; 4] = numbers(&v["tau"]).try_into().unwrap();
    let qdd = |q: &[f64; 4], qd: &[f64; 4]| -> [f64; 4] {
        let f = generated::joint_friction(qd);
        generated::forward_dynamics(q, qd, &std::array::from_fn(|i| tau[i] - f[i]))
    };
    assert!(
        qdd(&q, &qd).iter().all(|x| x.abs() < 1e-10),
        "the default torque holds the state: {:?}",
        qdd(&q, &qd)
    );
    assert!(
        generated::joint_friction(&qd).iter().any(|f| f.abs() > 0.1),
        "the state moves the friction"
    );
    let h = 1e-6;
    for j in 0..8 {
        let (mut xp, mut xm) = ((q, qd), (q, qd));
        if j < 4 {
            xp.0[j] += h;
            xm.0[j] -= h;
        } else {
            xp.1[j - 4] += h;
            xm.1[j - 4] -= h;
        }
        let (fp, fm) = (qdd(&xp.0, &xp.1), qdd(&xm.0, &xm.1));
        for (i, row) in a[4..].iter().enumerate() {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            assert!(
                (row[j] - fd).abs() < 1e-6 * fd.abs().max(1.0),
                "A[{}][{j}] = {} vs {fd}",
                4 + i,
                row[j]
            );
        }
    }
}

/// A model whose `M` is singular everywhere (the tip link has neither mass nor inertia):
/// forward dynamics does not exist, and `fcm eval --tau` and `fcm linearize` say so instead
/// of printing the finite numbers that `0^-1 = 0` would give.
#[test]
fn a_singular_mass_matrix_has_no_forward_dynamics() {
    let text = std::fs::read_to_string(root().join(PAPER_MODEL)).unwrap();
    let (mut links, mut out) = (0, String::new());
    for line in text.lines() {
        links += usize::from(line.trim() == "[[links]]");
        let line = if links == 2 && line.starts_with("mass =") {
            "mass = \"0 kg\"".to_string()
        } else if links == 2 && line.starts_with("inertia =") {
            "inertia = { ixx = \"0 kg m^2\", iyy = \"0 kg m^2\", izz = \"0 kg m^2\", ixy = \"0 kg m^2\", ixz = \"0 kg m^2\", iyz = \"0 kg m^2\" }".to_string()
        } else {
            line.to_string()
        };
        out.push_str(&line);
        out.push('\n');
    }
    let dir = std::env::temp_dir().join(format!("fcm-cli-singular-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let path = dir.join("singular.toml");
    std::fs::write(&path, out).unwrap();
    let path = path.display().to_string();
    for args in [
        &[
            "eval",
            "--model",
            path.as_str(),
            "--q",
            "0.3,-0.2",
            "--tau",
            "1,2",
        ][..],
        &["linearize", "--model", path.as_str(), "--q", "0.3,-0.2"][..],
    ] {
        let out = fcm(args);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(out.stdout.is_empty(), "{args:?} printed output");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("M(q) is not positive definite"),
            "{args:?}: {err}"
        );
    }
    // the generated code gives NaN where 1/D_k is needed (sqrt(-1), not 0)
    let model = fcm_model::load_model(std::path::Path::new(&path)).unwrap();
    let code = fcm_codegen::generate_model(&model, "singular")
        .unwrap()
        .code;
    assert!(code.contains("R::lit(-1.0).sqrt()"), "{code}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn emit_is_identical_across_processes_and_matches_the_library() {
    let user = user_model();
    let model = fcm_model::load_model(std::path::Path::new(&user)).unwrap();
    let label = fcm_test_models::user_model()
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let lib = fcm_codegen::generate_model(&model, &label).unwrap().code;
    for _ in 0..3 {
        let out = fcm(&["emit", "--model", &user]);
        assert!(out.status.success());
        assert_eq!(String::from_utf8(out.stdout).unwrap(), lib);
    }
    for model in [
        "tests/models/rrr_modified.toml",
        "tests/models/stanford_like.toml",
    ] {
        let a = fcm(&["emit", "--model", model]).stdout;
        let b = fcm(&["emit", "--model", model]).stdout;
        assert!(!a.is_empty());
        assert_eq!(a, b, "{model}");
    }
}

#[test]
fn emit_writes_the_file_only_when_it_changes() {
    let dir = std::env::temp_dir().join(format!("fcm-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("model.rs");
    let path = file.to_str().unwrap();
    let first = fcm(&["emit", "-o", path]);
    assert!(first.status.success());
    assert!(String::from_utf8_lossy(&first.stderr).contains("wrote"));
    let before = std::fs::metadata(&file).unwrap().modified().unwrap();
    let second = fcm(&["emit", "-o", path]);
    assert!(String::from_utf8_lossy(&second.stderr).contains("unchanged"));
    assert_eq!(
        std::fs::metadata(&file).unwrap().modified().unwrap(),
        before
    );
    // A broken model writes nothing and leaves the good file alone.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[model]\nname = 1\n").unwrap();
    let good = std::fs::read(&file).unwrap();
    let failed = fcm(&["emit", "--model", bad.to_str().unwrap(), "-o", path]);
    assert!(!failed.status.success());
    assert_eq!(std::fs::read(&file).unwrap(), good);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn eval_rejects_a_state_of_the_wrong_size() {
    let out = fcm(&["eval", "--model", PAPER_MODEL, "--q", "0.1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--q has 1 values but the model has 2 joints"),
        "{err}"
    );
}

#[test]
fn derive_formats_parse() {
    // The paper's numbers, from the frozen copy of the paper's model.
    let v = parse(&fcm(&[
        "derive",
        "--model",
        PAPER_MODEL,
        "--format",
        "json",
    ]));
    assert_eq!(v["dof"], 2);
    assert_eq!(v["M"][1][1], "0.092072313304");
    let sym = fcm(&["derive", "--model", PAPER_MODEL, "--symbolic"]);
    let text = String::from_utf8_lossy(&sym.stdout);
    assert!(
        text.contains("M[2,2] = 2*a2*rx2*m2 + a2^2*m2 + rx2^2*m2 + Izz2"),
        "{text}"
    );
    // Any model: every format of the user's model is well formed (tests/printed_equations.rs
    // checks what the text and JSON mean).
    let user = user_model();
    let v = parse(&fcm(&["derive", "--model", &user, "--format", "json"]));
    let n = v["dof"].as_u64().expect("dof") as usize;
    assert_eq!(v["M"].as_array().map(Vec::len), Some(n));
    assert!(v["where"].is_object());
    for format in ["text", "latex"] {
        let out = fcm(&["derive", "--model", &user, "--format", format]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).expect("UTF-8");
        assert!(text.contains("M[1,1] =") || format == "latex", "{text}");
        if format == "latex" {
            assert!(text.starts_with("\\documentclass"), "{text}");
            assert!(text.trim_end().ends_with("\\end{document}"), "{text}");
            assert_eq!(
                text.matches("\\begin{").count(),
                text.matches("\\end{").count(),
                "{text}"
            );
        }
    }
}

/// A state too large for `f64` gives an error naming the quantity, not `NaN` with exit 0
/// (the exact value of C qd at q = 0 is 0; `1e200^2` overflows on the way).
#[test]
fn eval_refuses_a_non_finite_result() {
    let out = fcm(&[
        "eval",
        "--model",
        PAPER_MODEL,
        "--q",
        "0,0",
        "--qd",
        "1e200,1e200",
        "--json",
    ]);
    assert!(!out.status.success());
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        (err.contains("evaluates to NaN")
            || err.contains("evaluates to -inf")
            || err.contains("evaluates to inf"))
            && err.contains("qd = [1e200,1e200]"),
        "{err}"
    );
}

/// `fcm eval` on a URDF tree: `--tip` chooses the chain (the values agree with Pinocchio, see
/// tests/urdf.rs); without it, the error lists the leaves to choose from.
#[test]
fn eval_reads_a_urdf_tree_with_a_tip() {
    let urdf = "tests/fixtures/urdf/mixed.urdf";
    let q = "0.1,0.2,0.03,0.4,0.5";
    let v = parse(&fcm(&[
        "eval", "--model", urdf, "--tip", "tool_tip", "--q", q, "--json",
    ]));
    assert_eq!(v["M"].as_array().map(Vec::len), Some(5));
    let out = fcm(&["eval", "--model", urdf, "--q", q]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("mixed.urdf:") && err.contains("--tip") && err.contains("tool_tip"),
        "{err}"
    );
}

/// `fcm import` writes a model file that `fcm eval` reads to the same numbers, and does not
/// replace an existing file without `--force`; `fcm export --format urdf` writes XML.
#[test]
fn import_and_export_round_trip_on_the_command_line() {
    let dir = std::env::temp_dir().join(format!("fcm-cli-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let toml = dir.join("ur5.toml");
    let toml_s = toml.to_str().expect("UTF-8 path");
    let urdf = "tests/fixtures/urdf/ur5_robot.urdf";
    let out = fcm(&["import", urdf, "--tip", "tool0", "-o", toml_s]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let before = std::fs::read(&toml).expect("written");
    let again = fcm(&["import", urdf, "--tip", "tool0", "-o", toml_s]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert_eq!(std::fs::read(&toml).expect("kept"), before, "not replaced");
    let q = "0.3,-0.7,1.1,0.2,-0.4,0.9";
    let a = parse(&fcm(&[
        "eval", "--model", urdf, "--tip", "tool0", "--q", q, "--json",
    ]));
    let b = parse(&fcm(&["eval", "--model", toml_s, "--q", q, "--json"]));
    let (ma, mb) = (a["M"].to_string(), b["M"].to_string());
    let flat = |s: &str| -> Vec<f64> {
        s.split([',', '[', ']'])
            .filter_map(|x| x.trim().parse().ok())
            .collect()
    };
    for (x, y) in flat(&ma).into_iter().zip(flat(&mb)) {
        assert!(close(x, y, 1.0), "{x} {y}");
    }
    let out = fcm(&[
        "export",
        "--format",
        "urdf",
        "--model",
        "models/puma560.toml",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("<robot name=\"puma560\"") && text.contains("</robot>"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A log of the paper's cannon (its frozen model, with friction added) along a periodic
/// excitation, torques from the independent reference: `(csv, the true chain)`.
fn excitation_log() -> (String, fcm_model::Chain) {
    use fcm_model::{Drive, Number};
    let mut chain = fcm_model::load_model(&root().join(PAPER_MODEL))
        .unwrap()
        .chain;
    chain.links[1].mass = Number::float(4.5).unwrap();
    let drive = |fv: f64, fc: f64, rotor: f64| Drive {
        viscous_friction: Number::float(fv).unwrap(),
        coulomb_friction: Number::float(fc).unwrap(),
        rotor_inertia: Number::float(rotor).unwrap(),
        ..Drive::default()
    };
    // friction on the yaw joint only: the pitch's lies on the boundary of the consistent
    // set (zero), which its estimate (+-noise) may cross
    chain.drives = vec![drive(0.3, 0.2, 0.01), drive(0.0, 0.0, 0.0)];
    let truth = fcm_reference::RefModel::new(&chain);
    let mut csv = String::from("t,q_yaw,q_pitch,tau_yaw,tau_pitch\n");
    // torque sensors' noise, uniform in +-1.7 mN m (standard deviation 1 mN m)
    let mut rng = fcm_model::SplitMix64::new(3);
    let mut noise = || 1.7e-3 * (2.0 * rng.unit() - 1.0);
    let w = std::f64::consts::TAU * 0.2;
    for k in 0..=10_000 {
        let t = k as f64 / 500.0;
        let (a, b) = ((w * t).sin(), (2.0 * w * t).sin());
        let q = [3.0 + 0.8 * a + 0.3 * b, 1.2 + 0.5 * b - 0.4 * a];
        let (da, db) = (w * (w * t).cos(), 2.0 * w * (2.0 * w * t).cos());
        let qd = [0.8 * da + 0.3 * db, 0.5 * db - 0.4 * da];
        let (dda, ddb) = (-w * w * a, -4.0 * w * w * b);
        let qdd = [0.8 * dda + 0.3 * ddb, 0.5 * ddb - 0.4 * dda];
        let tau =
            fcm_reference::rnea(&truth, &q, &qd, &qdd) + fcm_reference::joint_friction(&truth, &qd);
        let (t0, t1) = (tau[0] + noise(), tau[1] + noise());
        csv.push_str(&format!("{t},{},{},{t0},{t1}\n", q[0], q[1]));
    }
    (csv, chain)
}

#[test]
fn identify_recovers_a_heavier_link_and_writes_a_consistent_model() {
    let dir = std::env::temp_dir().join(format!("fcm-cli-identify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, truth) = excitation_log();
    let log = dir.join("log.csv");
    std::fs::write(&log, csv).unwrap();
    let out_model = dir.join("identified.toml");
    let args = |json: bool| {
        let mut a = vec![
            "identify".to_string(),
            "--model".into(),
            PAPER_MODEL.into(),
            "--log".into(),
            log.display().to_string(),
            "-o".into(),
            out_model.display().to_string(),
            "--force".into(),
        ];
        if json {
            a.push("--json".into());
        }
        a
    };
    let run = |json: bool| {
        let a = args(json);
        fcm(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let text = run(false);
    assert!(
        text.status.success(),
        "{}",
        String::from_utf8_lossy(&text.stderr)
    );
    let report = String::from_utf8_lossy(&text.stdout);
    assert!(report.contains("beta[9] = MX2 + 0.27556*M2"), "{report}");
    assert!(report.contains("physically consistent"), "{report}");
    let v = parse(&run(true));
    assert_eq!(v["base_parameters"].as_array().unwrap().len(), 12);
    assert_eq!(v["physically_consistent"], true, "{report}");
    // the identified model reproduces the true robot's torques at a new state
    let identified = fcm_model::load_model(&out_model).unwrap();
    let (a, b) = (
        fcm_reference::RefModel::new(&identified.chain),
        fcm_reference::RefModel::new(&truth),
    );
    let (q, qd, qdd) = ([0.4, 0.9], [0.7, -0.3], [1.5, -2.0]);
    let tau = |m| fcm_reference::rnea(m, &q, &qd, &qdd) + fcm_reference::joint_friction(m, &qd);
    let (got, want) = (tau(&a), tau(&b));
    for j in 0..2 {
        assert!(
            (got[j] - want[j]).abs() < 1e-3 * want.norm(),
            "{got} vs {want}"
        );
    }
    // a bad log: located, and the model file is left as it was
    let before = std::fs::read(&out_model).unwrap();
    std::fs::write(
        &log,
        "t,q_yaw,q_pitch,tau_yaw,tau_pitch\n0,1,2,3,4\n0.002,1,2,3,x\n",
    )
    .unwrap();
    let bad = run(false);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("log.csv:3:13") && err.contains("tau_pitch"),
        "{err}"
    );
    assert_eq!(std::fs::read(&out_model).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn excite_simulate_identify_is_a_workflow() {
    let dir = std::env::temp_dir().join(format!("fcm-cli-excite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let user = user_model();
    let scenario = dir.join("excite.toml");
    let s = scenario.display().to_string();
    let excite = [
        "excite",
        "--model",
        &user,
        "-o",
        &s,
        "--force",
        "--duration",
        "6",
        "--starts",
        "2",
        "--steps",
        "30",
    ];
    let out = fcm(&excite);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let first = std::fs::read(&scenario).unwrap();
    assert!(fcm(&excite).status.success());
    assert_eq!(
        std::fs::read(&scenario).unwrap(),
        first,
        "excite is deterministic"
    );
    // bad arguments: a clear error, nothing written
    for (args, want) in [
        (vec!["--duration", "1e300"], "more than a day"),
        (vec!["--harmonics", "0"], "--harmonics must be in 1..=50"),
        (
            vec!["--frequency", "300", "--harmonics", "5"],
            "must be below 1 kHz",
        ),
    ] {
        let mut a = vec!["excite", "--model", &user];
        a.extend(args);
        let out = fcm(&a);
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{err}");
    }
    // the trajectory stays within the model's joint limits
    let scenarios =
        fcm_sim::scenario::load_scenarios(&scenario, &fcm_sim::scenario::RawExperiment::default())
            .unwrap();
    let model = fcm_model::load_model(std::path::Path::new(&user)).unwrap();
    for k in 0..600 {
        let sp = fcm_sim::scenario::setpoint(&scenarios[0].trajectory, k as f64 * 0.01);
        for (j, joint) in model.chain.joints.iter().enumerate() {
            let pi = std::f64::consts::PI;
            let [lo, hi] = if joint.limits.iter().all(|x| x.is_finite()) {
                joint.limits
            } else {
                [-pi, pi]
            };
            assert!(sp.q[j] >= lo && sp.q[j] <= hi, "{j}: {}", sp.q[j]);
            assert!(sp.qd[j].abs() <= 1.0 && sp.qdd[j].abs() <= 3.0);
        }
    }
    let out_dir = dir.join("out").display().to_string();
    // the scenario sets `control = "continuous"` itself
    let sim = fcm(&["simulate", "--scenarios", &s, "--out", &out_dir]);
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let log = dir.join("out/excite.csv").display().to_string();
    let identified = dir.join("identified.toml").display().to_string();
    let v = parse(&fcm(&[
        "identify",
        "--model",
        &user,
        "--log",
        &log,
        "-o",
        &identified,
        "--json",
    ]));
    assert_eq!(v["physically_consistent"], true, "{v}");
    let rel = |k: &str, j: usize| {
        v[k][j].as_f64().unwrap() / v["validation_torque_rms"][j].as_f64().unwrap()
    };
    for j in 0..model.chain.dof() {
        assert!(rel("validation_rms", j) < 1e-4, "{v}");
    }
    assert!(fcm_model::load_model(std::path::Path::new(&identified)).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn montecarlo_is_reproducible_from_its_seed_and_sweep_writes_its_table() {
    let dir = std::env::temp_dir().join(format!("fcm-cli-studies-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scenarios = "tests/scenarios/paper.toml";
    let run = |out: &str, seed: &str, threads: &str| {
        let out = dir.join(out).display().to_string();
        let o = fcm(&[
            "montecarlo",
            "--scenarios",
            scenarios,
            "--experiment",
            "smc_robust_jet",
            "--runs",
            "6",
            "--uncertainty",
            "masses=±20%,inertias=+-20%,com=±5mm",
            "--seed",
            seed,
            "--duration",
            "0.05 s",
            "--threads",
            threads,
            "--plots",
            "svg",
            "--out",
            &out,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let read = |f: &str| std::fs::read(dir.join(&out).join(f)).unwrap();
        (
            read("montecarlo.csv"),
            read("montecarlo.md"),
            read("montecarlo.svg"),
        )
    };
    let a = run("a", "7", "1");
    let b = run("b", "7", "2");
    assert!(a == b, "same seed, other thread count: other bytes");
    let c = run("c", "8", "2");
    assert_ne!(a.0, c.0, "another seed draws other plants");
    let csv = String::from_utf8(a.0).unwrap();
    assert_eq!(csv.lines().count(), 7, "{csv}");
    assert!(csv.starts_with("run,mass_factor_1,"), "{csv}");
    assert!(
        !dir.join("a/montecarlo.png").exists(),
        "--plots svg writes no PNG"
    );
    // fewer figures than before: the old ones go, so none contradicts the new CSV
    let sim = |plots: &str| {
        let out = dir.join("sim").display().to_string();
        let o = fcm(&[
            "simulate",
            "--scenarios",
            scenarios,
            "--experiment",
            "pd",
            "--duration",
            "0.05 s",
            "--plots",
            plots,
            "--out",
            &out,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    sim("all");
    assert!(dir.join("sim/pd_angles.svg").exists() && dir.join("sim/pd_angles.png").exists());
    sim("png");
    assert!(!dir.join("sim/pd_angles.svg").exists() && dir.join("sim/pd_angles.png").exists());
    let text = sim("none");
    assert!(!dir.join("sim/pd_angles.png").exists() && dir.join("sim/pd.csv").exists());
    assert!(
        text.lines()
            .last()
            .unwrap()
            .starts_with("time: simulation "),
        "{text}"
    );
    // the appendix's own equations beside the correct plant
    let out = dir.join("sim").display().to_string();
    let o = fcm(&[
        "simulate",
        "--scenarios",
        scenarios,
        "--experiment",
        "pd",
        "--duration",
        "0.05 s",
        "--plots",
        "none",
        "--plant",
        "appendix",
        "--out",
        &out,
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("## The appendix's own equations"), "{text}");
    assert!(dir.join("sim/pd_appendix.csv").exists());
    let o = fcm(&["simulate", "--plant", "wrong", "--out", &out]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--plant wrong"));
    // an experiment of the file named like an appendix run: refused before anything runs
    let frozen = std::fs::read_to_string(scenarios).unwrap();
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/fcm.toml");
    let twin = frozen.replace(
        "model = \"../../models/fcm.toml\"",
        &format!("model = {:?}", model.display().to_string()),
    ) + "\n[[experiment]]\nname = \"pd_appendix\"\ncontroller = \"pd\"\n";
    let twin_path = dir.join("twin.toml");
    std::fs::write(&twin_path, twin).unwrap();
    let twin_out = dir.join("twin");
    let o = fcm(&[
        "simulate",
        "--scenarios",
        &twin_path.display().to_string(),
        "--plant",
        "appendix",
        "--duration",
        "0.05 s",
        "--out",
        &twin_out.display().to_string(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("both would write pd_appendix.csv"),
        "{err}"
    );
    assert!(!twin_out.exists(), "nothing written");

    let out = dir.join("sweep").display().to_string();
    let o = fcm(&[
        "sweep",
        "--scenarios",
        scenarios,
        "--experiment",
        "pd_jet",
        "--param",
        "exit_velocity=0:14:2",
        "--param",
        "kp=45000:90000:2",
        "--duration",
        "0.05 s",
        "--out",
        &out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("4 run(s)") && text.contains("time: "),
        "{text}"
    );
    let csv = std::fs::read_to_string(dir.join("sweep/sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5);
    assert!(lines[0].starts_with("exit_velocity,kp,max_abs_e_"), "{csv}");
    assert!(
        lines[1].starts_with("0e0,4.5e4,") && lines[4].starts_with("1.4e1,9e4,"),
        "{csv}"
    );
    for ext in ["png", "svg"] {
        assert!(dir.join(format!("sweep/sweep.{ext}")).exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn study_arguments_are_checked_before_anything_runs() {
    let base = [
        "--scenarios",
        "tests/scenarios/paper.toml",
        "--out",
        "/nonexistent/never",
    ];
    let cases: [(&[&str], &str); 9] = [
        (
            &["sweep", "--experiment", "pd", "--param", "kp=1:2"],
            "--param kp=1:2",
        ),
        (
            &["sweep", "--experiment", "pd", "--param", "speed=1:2:2"],
            "unknown key `speed`",
        ),
        (
            &["sweep", "--experiment", "pd", "--param", "kp.7=1:2:2"],
            "joint 7 does not exist",
        ),
        (
            &["sweep", "--experiment", "pd", "--param", "phi=1:2:2"],
            "no sliding-mode controller",
        ),
        (
            &["sweep", "--experiment", "nope", "--param", "kp=1:2:2"],
            "no experiment `nope`",
        ),
        (
            &[
                "sweep",
                "--experiment",
                "pd",
                "--param",
                "kp=1:2:2",
                "--param",
                "kp=3:4:2",
            ],
            "swept twice",
        ),
        (
            &[
                "montecarlo",
                "--experiment",
                "pd",
                "--runs",
                "3",
                "--uncertainty",
                "masses=150%",
            ],
            "below 100 %",
        ),
        (
            &[
                "montecarlo",
                "--experiment",
                "pd",
                "--runs",
                "0",
                "--uncertainty",
                "masses=1%",
            ],
            "--runs 0",
        ),
        (
            &[
                "montecarlo",
                "--experiment",
                "pd",
                "--runs",
                "2",
                "--uncertainty",
                "x",
                "--plots",
                "gif",
            ],
            "--plots",
        ),
    ];
    for (args, wanted) in cases {
        let mut all: Vec<&str> = args.to_vec();
        all.extend(base);
        let o = fcm(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(err.contains(wanted), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!Path::new("/nonexistent/never").exists());
}

#[test]
fn aim_prints_both_solutions_and_json_and_refuses_what_it_cannot_hit() {
    let v = parse(&fcm(&[
        "aim",
        "--target",
        "10,5,1",
        "--json",
        "--solution",
        "high",
    ]));
    assert_eq!(v["solution"], "high");
    let q = numbers(&v["q"]);
    assert_eq!(q.len(), 2);
    assert!(
        (q[0] - 0.5f64.atan()).abs() < 1e-12,
        "yaw toward the target: {q:?}"
    );
    assert!(v["time_of_flight"].as_f64().unwrap() > 0.0);
    assert!(v["miss"].as_f64().unwrap() < 1e-9);
    let text = fcm(&["aim", "--target", "12 m, 0 m, 50 cm"]);
    let out = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.status.success() && out.contains("low ") && out.contains("high "),
        "{out}"
    );
    for (args, wanted) in [
        (vec!["--target", "30,0,0"], "out of range"),
        (
            vec!["--target", "0.05,0,0"],
            "within the nozzle's own circle",
        ),
        (vec!["--target", "1,2"], "expected X,Y,Z"),
        (vec!["--target", "1,2,nan"], "--target"),
        (
            vec!["--target", "5,0,0", "--solution", "middle"],
            "low or high",
        ),
        (
            vec!["--target", "5,0,0", "--exit-velocity", "14 m"],
            "--exit-velocity",
        ),
        (vec!["--target", "3,0,-3", "--json"], "outside its limits"),
        (vec!["--target", "18,0,0", "--drag", "5 mm"], "with drag"),
        (
            vec![
                "--target",
                "10,5,1",
                "-o",
                "/nonexistent-dir/aim.toml",
                "--slew-time",
                "0.3 s",
            ],
            "rpm",
        ),
        (vec!["--target", "8,4,1", "--drag", "0 mm"], "--drag"),
        (
            vec!["--target", "8,4,1", "--drag", "5 mm", "--figure", "/tmp/x"],
            "drag-free",
        ),
    ] {
        let mut all = vec!["aim"];
        all.extend(&args);
        let o = fcm(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains(wanted), "{args:?}: {err}");
    }
}

#[test]
fn an_aiming_scenario_slews_to_the_aim_and_holds_it() {
    let dir = std::env::temp_dir().join(format!("fcm-cli-aim-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("aim.toml").display().to_string();
    let fig = dir.join("fig").display().to_string();
    let o = fcm(&[
        "aim",
        "--target",
        "10,5,1",
        "-o",
        &file,
        "--figure",
        &fig,
        "--slew-time",
        "1 s",
        "--hold",
        "0.5 s",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("fig/aim.png").exists() && dir.join("fig/aim.svg").exists());
    let v = parse(&fcm(&["aim", "--target", "10,5,1", "--json"]));
    let q = numbers(&v["q"]);
    let out = dir.join("out").display().to_string();
    let o = fcm(&[
        "simulate",
        "--scenarios",
        &file,
        "--out",
        &out,
        "--plots",
        "none",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // the last row of each run: on the aim, at rest, within the droop of PD's gravity error
    for name in ["aim_pd", "aim_smc", "aim_smc_paper_jet"] {
        let csv = std::fs::read_to_string(dir.join(format!("out/{name}.csv"))).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let last: Vec<f64> = csv
            .lines()
            .last()
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        let col = |n: &str| last[header.iter().position(|h| *h == n).unwrap()];
        assert!((col("t") - 1.5).abs() < 1e-9);
        for (j, joint) in ["yaw", "pitch"].iter().enumerate() {
            let (qd, qa) = (col(&format!("q_des_{joint}")), col(&format!("q_{joint}")));
            assert!(
                (qd - q[j]).abs() < 1e-12,
                "{name}: desired {qd} against the aim {}",
                q[j]
            );
            assert!(
                (qa - q[j]).abs() < 1e-4,
                "{name}: {joint} at {qa}, aim {}",
                q[j]
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Ctrl-C halfway through `fcm simulate`: the runs stop at their next sample, their partial
/// CSVs are removed and the outputs of the previous run are left as they were.
#[cfg(unix)]
#[test]
fn ctrl_c_leaves_the_outputs_as_they_were() {
    let dir = std::env::temp_dir().join(format!("fcm-cli-ctrl-c-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("smc_jet.csv"), "the previous run").unwrap();
    let scenarios = root().join("tests/scenarios/paper.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_fcm"))
        .args([
            "simulate",
            "--experiment",
            "smc_jet",
            "--duration",
            "4000 s",
        ])
        .args(["--plots", "none", "--scenarios"])
        .arg(&scenarios)
        .arg("--out")
        .arg(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("fcm runs");
    let hidden = |dir: &Path| {
        std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect::<Vec<_>>()
    };
    // the staged CSV appears once the run is under way (the handler is in place by then)
    let start = std::time::Instant::now();
    while hidden(&dir).is_empty() {
        assert!(start.elapsed().as_secs() < 120, "the run never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    // bash's own `kill` (a fresh machine need not have procps' /usr/bin/kill)
    let kill = Command::new("bash")
        .args(["-c", &format!("kill -INT {}", child.id())])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("error: interrupted: nothing was written"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("smc_jet.csv")).unwrap(),
        "the previous run"
    );
    assert!(hidden(&dir).is_empty(), "{:?}", hidden(&dir));
    assert!(!dir.join("summary.md").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
