//! Compiles every model the integration tests check into `OUT_DIR/<name>.rs`.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let models = [
        ("fcm", root.join("../../models/fcm.toml")),
        ("rrr_modified", root.join("../models/rrr_modified.toml")),
        ("stanford_like", root.join("../models/stanford_like.toml")),
    ];
    for (name, path) in models {
        println!("cargo:rerun-if-changed={}", path.display());
        let result = fcm_codegen::Config::new()
            .model(&path)
            .file_name(&format!("{name}.rs"))
            .compile();
        if let Err(e) = result {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
