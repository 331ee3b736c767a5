//! Compiles every model the integration tests check into `OUT_DIR/<name>.rs`, and writes
//! `OUT_DIR/modules.rs`: which model file (absolute path) each module was compiled from.
//!
//! The user's model (modules `fcm` and `fcm_recursive`) is `models/fcm.toml`, or the file
//! named by `FCM_MODEL` (relative paths from the workspace root), as for fcm-runtime's build
//! script, so that `FCM_MODEL=... cargo test` checks one model throughout.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let workspace = root.join("../..");
    println!("cargo:rerun-if-env-changed=FCM_MODEL");
    let user = match std::env::var_os("FCM_MODEL") {
        Some(p) => workspace.join(PathBuf::from(p)),
        None => workspace.join("models/fcm.toml"),
    };
    use fcm_dynamics::Method::{Auto, Recursive};
    let models = [
        ("fcm", user.clone(), Auto),
        (
            "rrr_modified",
            workspace.join("tests/models/rrr_modified.toml"),
            Auto,
        ),
        (
            "stanford_like",
            workspace.join("tests/models/stanford_like.toml"),
            Auto,
        ),
        ("puma560", workspace.join("models/puma560.toml"), Auto),
        ("panda", workspace.join("models/panda.toml"), Auto),
        // the recursive formulation on the short chains too (Auto picks Lagrangian there)
        ("fcm_recursive", user, Recursive),
        (
            "rrr_modified_recursive",
            workspace.join("tests/models/rrr_modified.toml"),
            Recursive,
        ),
        (
            "stanford_like_recursive",
            workspace.join("tests/models/stanford_like.toml"),
            Recursive,
        ),
        // the paper's model, frozen: for the tests of the paper's numbers
        (
            "fcm_paper",
            workspace.join("tests/models/fcm_paper.toml"),
            Auto,
        ),
    ];
    let mut table = String::from(
        "/// Every generated module: `(module, model file it was compiled from, recursive)`.\n\
         pub const MODULES: [(&str, &str, bool); 9] = [\n",
    );
    for (name, path, method) in &models {
        let path = path.canonicalize().unwrap_or_else(|_| path.clone());
        println!("cargo:rerun-if-changed={}", path.display());
        let result = fcm_codegen::Config::new()
            .model(&path)
            .method(*method)
            // the test models' accepted oddities (the PUMA's massless link) are known
            .cargo_warnings(false)
            .file_name(&format!("{name}.rs"))
            .compile();
        if let Err(e) = result {
            eprintln!("{e}");
            std::process::exit(1);
        }
        table.push_str(&format!(
            "    ({name:?}, {:?}, {}),\n",
            path.display().to_string(),
            matches!(method, Recursive)
        ));
    }
    table.push_str("];\n");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    if let Err(e) = std::fs::write(out.join("modules.rs"), table) {
        eprintln!("cannot write modules.rs: {e}");
        std::process::exit(1);
    }
}
