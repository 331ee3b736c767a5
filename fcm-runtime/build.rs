//! Runs the code generator on the model: `../models/fcm.toml`, or the file named by the
//! `FCM_MODEL` environment variable (relative paths are taken from this crate's directory).

use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    println!("cargo:rerun-if-env-changed=FCM_MODEL");
    let model = match std::env::var_os("FCM_MODEL") {
        Some(p) => manifest.join(PathBuf::from(p)),
        None => manifest.join("../models/fcm.toml"),
    };
    println!("cargo:rerun-if-changed={}", model.display());
    match fcm_codegen::Config::new().model(&model).compile() {
        Ok(compiled) => {
            // The same rendering as the CLI's, one cargo warning line per line.
            for w in &compiled.warnings {
                for line in fcm_codegen::render_warning(w).lines() {
                    println!("cargo:warning={line}");
                }
            }
        }
        Err(e) => {
            // Cargo shows a failing build script's stderr; the previous output stays as it was.
            // Exit (no panic, so no backtrace) with the located diagnostic.
            eprint!("{}", fcm_codegen::render_compile_error(&e));
            eprintln!("error: fcm could not compile the model {}", model.display());
            std::process::exit(1);
        }
    }
}
