//! The corpus of malformed models under `tests/bad_models/`: one mistake per file, each
//! rendered as the user sees it (`fcm derive/emit/eval` and the build script), and snapshotted
//! so that message quality is reviewed like code (`cargo insta review`).
//!
//! Every file starts with `# rule: <rule>` and `# mistake: <what is wrong>`. Files named
//! `warn_*` are accepted with at least one warning; every other file must be rejected.

use std::collections::BTreeMap;
use std::path::PathBuf;

use fcm_codegen::diagnostic::{render_error, render_warning};
use fcm_codegen::model::{load_model, parse_model};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The corpus, sorted by file name, as (path relative to the workspace, text).
fn corpus() -> Vec<(String, String)> {
    let dir = root().join("tests/bad_models");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/bad_models")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = format!(
                "tests/bad_models/{}",
                p.file_name().unwrap().to_string_lossy()
            );
            (name, std::fs::read_to_string(&p).expect("read"))
        })
        .collect()
}

fn rule_of(text: &str) -> &str {
    text.lines()
        .find_map(|l| l.strip_prefix("# rule: "))
        .expect("every corpus file names its rule")
        .trim()
}

/// The rendered diagnostics of one file (loaded with a relative path, as the CLI would).
fn render(name: &str, text: &str) -> String {
    match parse_model(text, name) {
        Ok(model) => model.warnings.iter().map(render_warning).collect(),
        Err(e) => render_error(&e),
    }
}

#[test]
fn every_bad_model_is_diagnosed() {
    let corpus = corpus();
    assert!(corpus.len() >= 40, "only {} bad models", corpus.len());
    let mut rules: BTreeMap<&str, usize> = BTreeMap::new();
    let mut snapshot = String::new();
    for (name, text) in &corpus {
        *rules.entry(rule_of(text)).or_default() += 1;
        let is_warning = name.starts_with("tests/bad_models/warn_");
        match parse_model(text, name) {
            Ok(model) => {
                assert!(is_warning, "{name} was accepted");
                assert!(!model.warnings.is_empty(), "{name}: no warning");
                for w in &model.warnings {
                    assert!(w.line > 0 && !w.field.is_empty(), "{name}: {w:?}");
                    assert!(
                        w.message.contains("help: "),
                        "{name}: a warning must say how to silence it: {w}"
                    );
                }
            }
            Err(e) => {
                assert!(!is_warning, "{name} was rejected: {e}");
                assert!(e.line > 0, "{name}: no location: {e}");
                assert_eq!(e.file, *name);
            }
        }
        let rendered = render(name, text);
        assert!(rendered.contains(&format!("--> {name}:")), "{rendered}");
        snapshot.push_str(&format!("==> {name} ({})\n{rendered}\n", rule_of(text)));
    }
    let summary: Vec<String> = rules.iter().map(|(r, n)| format!("{r}: {n}")).collect();
    println!("corpus: {} files\n{}", corpus.len(), summary.join("\n"));
    insta::assert_snapshot!("bad_models", snapshot);
}

#[test]
fn every_rule_has_a_file() {
    let corpus = corpus();
    let rules: Vec<&str> = corpus.iter().map(|(_, t)| rule_of(t)).collect();
    for rule in [
        "toml-syntax",
        "unknown-field",
        "missing-field",
        "wrong-type",
        "non-finite",
        "out-of-range",
        "unknown-unit",
        "dimension-mismatch",
        "negative-mass",
        "inertia-not-psd",
        "inertia-triangle",
        "joint-limits",
        "zero-joints",
        "tool-link",
        "chain-too-long",
        "warn-com-outside-link",
        "warn-massless-with-inertia",
        "warn-singular-mass-matrix",
    ] {
        assert!(rules.contains(&rule), "no corpus file for rule {rule}");
    }
}

#[test]
fn good_models_have_no_new_warnings() {
    for model in [
        "models/fcm.toml",
        "models/panda.toml",
        "tests/models/rrr_modified.toml",
        "tests/models/stanford_like.toml",
    ] {
        let m = load_model(&root().join(model)).unwrap();
        let shown: Vec<String> = m.warnings.iter().map(render_warning).collect();
        assert!(m.warnings.is_empty(), "{model}:\n{}", shown.join("\n"));
    }
    // The PUMA 560's published inertias are infeasible and accepted explicitly, and its
    // first link's mass is not published (massless with inertia); nothing else.
    let m = load_model(&root().join("models/puma560.toml")).unwrap();
    for w in &m.warnings {
        assert!(
            w.message.contains("accept_infeasible_inertia = true")
                || w.message.starts_with("massless link"),
            "{}",
            render_warning(w)
        );
    }
}

#[test]
fn warnings_can_be_silenced() {
    let read = |f: &str| std::fs::read_to_string(root().join("tests/bad_models").join(f)).unwrap();
    let silenced = [
        (
            "warn_com_far_outside_link.toml",
            (
                "name = \"nozzle\"",
                "name = \"nozzle\"\naccept_com_outside_link = true",
            ),
        ),
        (
            "warn_singular_mass_matrix.toml",
            (
                "convention = \"standard\"",
                "convention = \"standard\"\naccept_singular_mass_matrix = true",
            ),
        ),
    ];
    for (file, (from, to)) in silenced {
        let text = read(file).replacen(from, to, 1);
        let m = parse_model(&text, file).unwrap();
        assert!(m.warnings.is_empty(), "{file}: {:?}", m.warnings);
    }
    // A file may raise the joint limit for itself.
    let text = read("chain_too_long_default.toml").replacen(
        "convention = \"standard\"",
        "convention = \"standard\"\nmax_joints = 33",
        1,
    );
    let options = fcm_codegen::model::LoadOptions {
        check_mass_matrix: false,
        ..Default::default()
    };
    assert!(fcm_codegen::model::parse_model_with(&text, "long.toml", &options).is_ok());
}

#[test]
fn cli_renders_the_same_diagnostic() {
    let bad = "tests/bad_models/dimension_length_for_angle.toml";
    let expected = render(bad, &std::fs::read_to_string(root().join(bad)).unwrap());
    for args in [
        &["derive", "--model", bad][..],
        &["emit", "--model", bad],
        &["eval", "--model", bad, "--q", "0,0"],
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_fcm"))
            .args(args)
            .current_dir(root())
            .output()
            .unwrap();
        assert!(!out.status.success());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim_end(), expected.trim_end(), "fcm {args:?}");
        assert!(!stderr.contains("panicked"));
    }
    // Warnings too, and the command still succeeds.
    let warn = "tests/bad_models/warn_massless_link_with_inertia.toml";
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fcm"))
        .args(["emit", "--stats", "--model", warn])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let expected = render(warn, &std::fs::read_to_string(root().join(warn)).unwrap());
    assert_eq!(stderr.trim_end(), expected.trim_end());
}
