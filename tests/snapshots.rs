//! Snapshots of the derived equations (as `fcm derive` prints them) and of the generated
//! Rust, for every model of the repository in every formulation: editing a model and running
//! `cargo insta test --review` shows exactly which equations changed.
//!
//! `FCM_SNAPSHOT_DIR` puts the snapshots elsewhere than `tests/snapshots` (tests/workflow.rs
//! accepts an edited model's snapshots into a scratch folder).

mod common;

use std::path::PathBuf;

use fcm_dynamics::{derive, DeriveOptions, Parameters};
use fcm_model::load_model;

fn settings() -> insta::Settings {
    let dir = std::env::var_os("FCM_SNAPSHOT_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots"),
        PathBuf::from,
    );
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path(dir);
    s.set_prepend_module_to_snapshot(false);
    s.set_omit_expression(true);
    s
}

fn label(path: &std::path::Path) -> String {
    path.file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned()
}

/// Asserts every snapshot, then fails once listing those that changed: so a plain
/// `cargo test --no-fail-fast` leaves a `.snap.new` for every change, not only the first.
#[test]
fn derived_equations_and_generated_code() {
    let mut changed = Vec::new();
    for f in common::formulations() {
        let d = common::derivation(&f);
        let header = format!(
            "equations of model \"{}\" ({}), {:?}",
            f.model.chain.name,
            label(&f.path),
            f.method
        );
        let text = fcm::equations::text(&d, &header);
        let info = fcm_codegen::module_info(&f.model, &label(&f.path));
        let code = fcm_codegen::generate(&d, &info).code;
        // the printed equations grow like the generated code (issue 11: within a small
        // factor; they are 4 to 6 times smaller)
        assert!(
            text.len() <= code.len(),
            "{}: {} bytes of equations for {} of code",
            f.name,
            text.len(),
            code.len()
        );
        for (name, value) in [
            (format!("{}_equations", f.name), text),
            (format!("{}_generated", f.name), code),
        ] {
            let check = || settings().bind(|| insta::assert_snapshot!(name.clone(), value));
            if std::panic::catch_unwind(std::panic::AssertUnwindSafe(check)).is_err() {
                changed.push(name);
            }
        }
    }
    assert!(
        changed.is_empty(),
        "changed snapshots (review with `cargo insta review`): {changed:?}"
    );
}

#[test]
fn symbolic_equations_of_the_cannon() {
    let model = load_model(&fcm_test_models::user_model()).expect("model loads");
    let options = DeriveOptions {
        parameters: Parameters::Symbolic,
        ..DeriveOptions::default()
    };
    let d = derive(&model.chain, &options);
    let text = fcm::equations::text(&d, "symbolic equations of model \"fcm\"");
    settings().bind(|| insta::assert_snapshot!("fcm_equations_symbolic", text));
}

#[test]
fn generation_is_deterministic_in_process() {
    for f in common::formulations() {
        let a = fcm::equations::text(&common::derivation(&f), "");
        let b = fcm::equations::text(&common::derivation(&f), "");
        assert_eq!(a, b, "{}: two printings differ", f.name);
    }
    for (_, path) in fcm_test_models::model_files() {
        let model = load_model(&path).expect("model loads");
        let a = fcm_codegen::generate_model(&model, "m.toml").unwrap().code;
        let b = fcm_codegen::generate_model(&model, "m.toml").unwrap().code;
        assert_eq!(a, b, "{}: two generations differ", path.display());
    }
}
