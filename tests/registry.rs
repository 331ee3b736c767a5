//! The output registry (`fcm_dynamics::OUTPUTS`) is the one list of generated quantities:
//! every place that cannot iterate over it at run time (the `no_std` proof, the nalgebra
//! API, the `Dynamics` trait) must name every entry, and every generated module must
//! declare exactly one function per entry.

use std::collections::BTreeSet;

fn source(path: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn missing(text: &str, pattern: impl Fn(&str) -> String) -> Vec<&'static str> {
    fcm_dynamics::OUTPUTS
        .iter()
        .map(|o| o.name)
        .filter(|name| !text.contains(&pattern(name)))
        .collect()
}

#[test]
fn the_no_std_check_calls_every_output() {
    let text = source("fcm-runtime/no-std-check/src/main.rs");
    let m = missing(&text, |n| format!("sink(model.{n}("));
    assert!(m.is_empty(), "fcm-runtime/no-std-check does not call {m:?}");
}

#[test]
fn the_nalgebra_api_wraps_every_output() {
    let text = source("fcm-runtime/src/na.rs");
    let m = missing(&text, |n| format!("pub fn {n}<"));
    assert!(m.is_empty(), "fcm-runtime/src/na.rs does not wrap {m:?}");
}

#[test]
fn the_dynamics_trait_has_every_output() {
    let text = source("fcm-runtime/src/model_trait.rs");
    let m = missing(&text, |n| format!("fn {n}<R: Real>("));
    assert!(m.is_empty(), "fcm_runtime::Dynamics has no method {m:?}");
}

#[test]
fn every_generated_module_has_one_function_per_output() {
    let expected: BTreeSet<&str> = fcm_dynamics::OUTPUTS.iter().map(|o| o.name).collect();
    for (module, path, recursive) in fcm_test_models::MODULES {
        let out = std::path::Path::new(path);
        let model = fcm_model::load_model(out).unwrap_or_else(|e| panic!("{e}"));
        let method = if recursive {
            fcm_dynamics::Method::Recursive
        } else {
            fcm_dynamics::Method::Auto
        };
        let options = fcm_dynamics::DeriveOptions {
            method,
            ..Default::default()
        };
        let code = fcm_codegen::generate_model_with(&model, "m.toml", &options)
            .unwrap_or_else(|e| panic!("{e}"));
        let file = syn::parse_file(&code.code).expect("generated code parses");
        let functions: BTreeSet<String> = file
            .items
            .iter()
            .filter_map(|i| match i {
                syn::Item::Fn(f) => Some(f.sig.ident.to_string()),
                _ => None,
            })
            .collect();
        let functions: BTreeSet<&str> = functions.iter().map(String::as_str).collect();
        assert_eq!(functions, expected, "{module}");
    }
}
