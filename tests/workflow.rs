//! Edit, review, green: a user edits `models/fcm.toml` (a mass, a length, a centre of mass),
//! reviews the changed snapshots and accepts them, and the tests of their model pass.
//!
//! The tests that read the user's model at run time (the snapshots, the printed-equation
//! round trip, the command line's `derive` and `emit`) are compiled into this binary too, and
//! [`an_edited_model_ends_green`] runs them again in a child process of this same binary
//! (no second build) with `FCM_MODEL` naming an edited copy and insta accepting every
//! changed snapshot into a scratch copy of `tests/snapshots`. Then exactly the edited
//! model's snapshots must have changed. (The tests of the compiled-in model, e.g. the
//! simulator's, need a rebuild with `FCM_MODEL` set and are not rerun here; they check only
//! what holds for any model, and tests/physics.rs checks every compiled model.)
// each included test file declares its own `mod common`
#![allow(clippy::duplicate_mod)]

#[path = "cli.rs"]
mod cli;
#[path = "printed_equations.rs"]
mod printed_equations;
#[path = "snapshots.rs"]
mod snapshots;

use std::path::{Path, PathBuf};
use std::process::Command;

/// The user's edit: the last link heavier, the last joint's `a` longer, that link's centre
/// of mass moved (each to a value it does not have already), as a TOML rewrite, so that it
/// applies to whatever model the user has.
fn edit(text: &str) -> String {
    let mut doc: toml::Table = text.parse().expect("the user's model is TOML");
    let mut set = |table: &str, key: &str, values: [toml::Value; 2]| {
        let items = doc[table].as_array_mut().expect("an array of tables");
        let item = items.last_mut().unwrap().as_table_mut().unwrap();
        let new = if item.get(key) == Some(&values[0]) {
            values[1].clone()
        } else {
            values[0].clone()
        };
        item.insert(key.into(), new);
    };
    let s = |x: &str| toml::Value::String(x.into());
    let list = |x: &str| toml::Value::Array(vec![s(x), s("0 mm"), s("0 mm")]);
    set("links", "mass", [s("5.2 kg"), s("5.3 kg")]);
    set("joints", "a", [s("300 mm"), s("310 mm")]);
    set("links", "com", [list("-150 mm"), list("-160 mm")]);
    toml::to_string(&doc).expect("TOML")
}

/// The files of `dir` (the snapshots, and any pending `.snap.new` left by a failed run).
fn snapshot_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".snap") || n.ends_with(".snap.new"))
        .collect();
    names.sort();
    names
}

#[test]
fn an_edited_model_ends_green() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scratch = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("workflow");
    let _ = std::fs::remove_dir_all(&scratch);
    let snapshots = scratch.join("snapshots");
    std::fs::create_dir_all(&snapshots).unwrap();

    let text = std::fs::read_to_string(fcm_test_models::user_model()).unwrap();
    let model = scratch.join("fcm.toml");
    std::fs::write(&model, edit(&text)).unwrap();

    let original = root.join("tests/snapshots");
    for name in snapshot_files(&original) {
        if name.ends_with(".snap") {
            std::fs::copy(original.join(&name), snapshots.join(&name)).unwrap();
        }
    }

    // Review and accept: rerun the tests of the user's model with every changed snapshot
    // accepted (`cargo insta test --accept`, into the scratch folder).
    let mut child = Command::new(std::env::current_exe().unwrap());
    child
        .args([
            "snapshots::",
            "printed_equations::",
            "cli::derive_formats_parse",
            "cli::emit_is_identical_across_processes_and_matches_the_library",
            "--test-threads=2",
        ])
        .env("FCM_MODEL", &model)
        .env("FCM_SNAPSHOT_DIR", &snapshots)
        .env("INSTA_UPDATE", "always")
        .env_remove("INSTA_FORCE_PASS")
        .env_remove("INSTA_WORKSPACE_ROOT");
    let out = child.output().expect("rerun this test binary");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "the edited model's tests fail:\n{log}"
    );
    assert!(log.contains("test result: ok. 6 passed"), "{log}");

    // Exactly the edited model's snapshots changed (both formulations), nothing else, and
    // all were accepted (no pending `.snap.new`).
    let accepted = snapshot_files(&snapshots);
    assert!(
        accepted.iter().all(|n| n.ends_with(".snap")),
        "{accepted:?}"
    );
    let before: Vec<String> = snapshot_files(&original)
        .into_iter()
        .filter(|n| n.ends_with(".snap"))
        .collect();
    assert_eq!(accepted, before);
    for name in before {
        let before = std::fs::read_to_string(original.join(&name)).unwrap();
        let after = std::fs::read_to_string(snapshots.join(&name)).unwrap();
        let edited = [
            "fcm_equations.snap",
            "fcm_generated.snap",
            "fcm_recursive_equations.snap",
            "fcm_recursive_generated.snap",
        ]
        .contains(&name.as_str());
        // (the symbolic equations change only if the edit changes which parameters vanish)
        if name != "fcm_equations_symbolic.snap" {
            assert_eq!(
                before != after,
                edited,
                "{name}: changed = {}",
                before != after
            );
        }
    }
}
