//! Compiles every model the integration tests check into `OUT_DIR/<name>.rs`.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    use fcm_symbolic::Method::{Auto, Recursive};
    let models = [
        ("fcm", "../../models/fcm.toml", Auto),
        ("rrr_modified", "../models/rrr_modified.toml", Auto),
        ("stanford_like", "../models/stanford_like.toml", Auto),
        ("puma560", "../../models/puma560.toml", Auto),
        ("panda", "../../models/panda.toml", Auto),
        // the recursive formulation on the short chains too (Auto picks Lagrangian there)
        ("fcm_recursive", "../../models/fcm.toml", Recursive),
        (
            "rrr_modified_recursive",
            "../models/rrr_modified.toml",
            Recursive,
        ),
        (
            "stanford_like_recursive",
            "../models/stanford_like.toml",
            Recursive,
        ),
    ];
    for (name, path, method) in models {
        let path = root.join(path);
        println!("cargo:rerun-if-changed={}", path.display());
        let result = fcm_codegen::Config::new()
            .model(&path)
            .method(method)
            .file_name(&format!("{name}.rs"))
            .compile();
        if let Err(e) = result {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
