//! Real URDFs against Pinocchio: fcm's dynamics of the UR5, the Panda (fingers locked) and a
//! hand-made tree (`tests/fixtures/urdf/`) at 50 states each, against the values Pinocchio
//! 4.1.0 computed from the same files (`tests/fixtures/pinocchio/*.json`, written once by
//! `scripts/pinocchio_fixtures.py`; the suite needs no Python). Checked: the generated code
//! (UR5, mixed), the run-time derivation (all three) and the independent reference
//! (`fcm-reference`), each to 1e-12 relative to the quantity's largest entry.

mod common;

use fcm_dynamics::{derive, DeriveOptions};
use fcm_model::{load_model_with, LoadOptions};
use fcm_reference as reference;
use serde_json::Value;

const TOL: f64 = 1e-12;

/// One robot's fixture.
struct Fixture {
    name: String,
    chain: fcm_model::Chain,
    states: Vec<State>,
}

/// One state and Pinocchio's values there.
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// name -> row-major values
    values: Vec<(&'static str, Vec<f64>)>,
}

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(n) => vec![n.as_f64().expect("a number")],
        other => panic!("not a number: {other}"),
    }
}

fn fixture(file: &str) -> Fixture {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text =
        std::fs::read_to_string(root.join("tests/fixtures/pinocchio").join(file)).expect("fixture");
    let f: Value = serde_json::from_str(&text).expect("JSON");
    let urdf = root.join(f["urdf"].as_str().expect("urdf"));
    let tip = f["tip"].as_str().expect("tip").to_string();
    let options = LoadOptions {
        tip: Some(tip.clone()),
        ..LoadOptions::default()
    };
    let model = load_model_with(&urdf, &options)
        .unwrap_or_else(|e| panic!("{}", fcm_model::render_error(&e)));
    let names: Vec<&str> = f["joints"]
        .as_array()
        .expect("joints")
        .iter()
        .map(|j| j["name"].as_str().expect("name"))
        .collect();
    let ours: Vec<&str> = model.chain.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(ours, names, "{file}: the chain's joints, base to {tip}");
    let states = f["states"]
        .as_array()
        .expect("states")
        .iter()
        .map(|s| State {
            q: flat(&s["q"]),
            qd: flat(&s["qd"]),
            qdd: flat(&s["qdd"]),
            values: [
                "M",
                "C",
                "G",
                "nle",
                "tau",
                "tip_translation",
                "tip_jacobian_linear",
            ]
            .into_iter()
            .map(|k| (k, flat(&s[k])))
            .chain(std::iter::once(("tip_axis", {
                // the tool axis is the tip frame's z axis: the rotation's third column
                let r = flat(&s["tip_rotation"]);
                vec![r[2], r[5], r[8]]
            })))
            .collect(),
        })
        .collect();
    Fixture {
        name: file.to_string(),
        chain: model.chain,
        states,
    }
}

/// Compares `got` with Pinocchio's `key` at every state; `None` skips a key.
fn check(
    fx: &Fixture,
    who: &str,
    got: impl Fn(&State) -> Vec<(&'static str, Vec<f64>)>,
    failures: &mut Vec<String>,
) {
    let mut worst = std::collections::BTreeMap::<&str, f64>::new();
    for s in &fx.states {
        for (key, ours) in got(s) {
            let want = &s.values.iter().find(|(k, _)| *k == key).expect("key").1;
            assert_eq!(ours.len(), want.len(), "{} {who} {key}: size", fx.name);
            let scale = want.iter().fold(0f64, |m, x| m.max(x.abs())).max(1e-300);
            let err = ours
                .iter()
                .zip(want)
                .fold(0f64, |m, (a, b)| m.max((a - b).abs()))
                / scale;
            let w = worst.entry(key).or_insert(0.0);
            *w = w.max(err);
        }
    }
    for (key, err) in worst {
        eprintln!("{} {who:>10} {key:>20}: {err:.1e}", fx.name);
        if !(err <= TOL) {
            failures.push(format!("{} {who} {key}: {err:e} > {TOL:e}", fx.name));
        }
    }
}

fn reference_values(r: &reference::RefModel, s: &State) -> Vec<(&'static str, Vec<f64>)> {
    let zeros = vec![0.0; s.q.len()];
    vec![
        ("M", common::dmatrix_rows(&reference::crba(r, &s.q))),
        (
            "C",
            common::dmatrix_rows(&reference::coriolis_matrix(r, &s.q, &s.qd)),
        ),
        ("G", reference::gravity(r, &s.q).as_slice().to_vec()),
        (
            "nle",
            reference::rnea(r, &s.q, &s.qd, &zeros).as_slice().to_vec(),
        ),
        (
            "tau",
            reference::rnea(r, &s.q, &s.qd, &s.qdd).as_slice().to_vec(),
        ),
        (
            "tip_translation",
            reference::tool_position(r, &s.q).as_slice().to_vec(),
        ),
        (
            "tip_axis",
            reference::tool_axis(r, &s.q).as_slice().to_vec(),
        ),
        (
            "tip_jacobian_linear",
            common::dmatrix_rows(&reference::tool_jacobian(r, &s.q)),
        ),
    ]
}

fn derivation_values(d: &fcm_dynamics::Derivation, s: &State) -> Vec<(&'static str, Vec<f64>)> {
    let f = [0.0; 3];
    let zeros = vec![0.0; s.q.len()];
    let rows = |m: &[Vec<fcm_symbolic::Id>]| m.iter().flatten().copied().collect::<Vec<_>>();
    let at = |ids: &[fcm_symbolic::Id], qdd: &[f64]| d.evaluate(ids, &s.q, &s.qd, qdd, &f);
    vec![
        ("M", at(&rows(&d.mass_matrix), &zeros)),
        ("C", at(&rows(&d.coriolis_matrix), &zeros)),
        ("G", at(&d.gravity, &zeros)),
        ("nle", at(&d.bias, &zeros)),
        ("tau", at(&d.inverse_dynamics, &s.qdd)),
        ("tip_translation", at(&d.tool_position, &zeros)),
        ("tip_axis", at(&d.tool_axis, &zeros)),
        ("tip_jacobian_linear", at(&rows(&d.tool_jacobian), &zeros)),
    ]
}

macro_rules! generated_values {
    ($module:ident) => {
        |s: &State| -> Vec<(&'static str, Vec<f64>)> {
            use fcm_test_models::$module as g;
            use fcm_test_models::Flat as _;
            const N: usize = g::DOF;
            let q: [f64; N] = s.q.as_slice().try_into().expect("dof");
            let qd: [f64; N] = s.qd.as_slice().try_into().expect("dof");
            let qdd: [f64; N] = s.qdd.as_slice().try_into().expect("dof");
            vec![
                ("M", g::mass_matrix(&q).flat()),
                ("C", g::coriolis_matrix(&q, &qd).flat()),
                ("G", g::gravity(&q).flat()),
                ("nle", g::mass_matrix_and_bias(&q, &qd).1.flat()),
                ("tau", g::inverse_dynamics(&q, &qd, &qdd).flat()),
                ("tip_translation", g::tool_position(&q).flat()),
                ("tip_axis", g::tool_axis(&q).flat()),
                ("tip_jacobian_linear", g::tool_jacobian(&q).flat()),
            ]
        }
    };
}

#[test]
fn ur5_agrees_with_pinocchio() {
    let fx = fixture("ur5.json");
    let mut failures = Vec::new();
    check(&fx, "generated", generated_values!(ur5), &mut failures);
    let d = derive(&fx.chain, &DeriveOptions::default());
    check(
        &fx,
        "derivation",
        |s| derivation_values(&d, s),
        &mut failures,
    );
    let r = reference::RefModel::new(&fx.chain);
    check(&fx, "reference", |s| reference_values(&r, s), &mut failures);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn mixed_tree_agrees_with_pinocchio() {
    let fx = fixture("mixed.json");
    let mut failures = Vec::new();
    check(&fx, "generated", generated_values!(mixed), &mut failures);
    let d = derive(&fx.chain, &DeriveOptions::default());
    check(
        &fx,
        "derivation",
        |s| derivation_values(&d, s),
        &mut failures,
    );
    let r = reference::RefModel::new(&fx.chain);
    check(&fx, "reference", |s| reference_values(&r, s), &mut failures);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn panda_with_locked_fingers_agrees_with_pinocchio() {
    let fx = fixture("panda.json");
    let mut failures = Vec::new();
    let d = derive(&fx.chain, &DeriveOptions::default());
    check(
        &fx,
        "derivation",
        |s| derivation_values(&d, s),
        &mut failures,
    );
    let r = reference::RefModel::new(&fx.chain);
    check(&fx, "reference", |s| reference_values(&r, s), &mut failures);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
