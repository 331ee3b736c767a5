//! Snapshots of the derived equations and of the generated Rust, per model: editing a
//! model and running `cargo insta review` shows exactly which equations changed.

use std::path::PathBuf;

use fcm_codegen::model::load_model;
use fcm_symbolic::{derive, DeriveOptions, Parameters};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path(root().join("tests/snapshots"));
    s.set_prepend_module_to_snapshot(false);
    s.set_omit_expression(true);
    s
}

#[test]
fn derived_equations_and_generated_code() {
    for (name, path) in fcm_test_models::MODEL_FILES {
        let model = load_model(&root().join(path)).expect("model loads");
        let file = PathBuf::from(path);
        let label = file.file_name().unwrap().to_string_lossy().into_owned();
        let d = derive(&model.chain, &DeriveOptions::default());
        let header = format!("equations of model \"{}\" ({label})", model.chain.name);
        let text = fcm::equations::text(&d, &header);
        let code = fcm_codegen::generate_model(&model, &label).unwrap();
        settings().bind(|| {
            insta::assert_snapshot!(format!("{name}_equations"), text);
            insta::assert_snapshot!(format!("{name}_generated"), code.code);
        });
    }
}

#[test]
fn symbolic_equations_of_the_cannon() {
    let model = load_model(&root().join("models/fcm.toml")).expect("model loads");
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
    for (_, path) in fcm_test_models::MODEL_FILES {
        let model = load_model(&root().join(path)).expect("model loads");
        let a = fcm_codegen::generate_model(&model, "m.toml").unwrap().code;
        let b = fcm_codegen::generate_model(&model, "m.toml").unwrap().code;
        assert_eq!(a, b, "{path}: two generations differ");
    }
}
