//! Writes the `Dynamics` trait and its nalgebra wrappers, generated from the output
//! registry, and compiles the default model into `OUT_DIR/fcm_model.rs`: `models/fcm.toml` of the
//! workspace, or the file named by the `FCM_MODEL` environment variable. A relative
//! `FCM_MODEL` is taken from the fcm workspace root (the parent of this crate, where
//! `models/` is), so `FCM_MODEL=models/puma560.toml cargo build` works from that root. A
//! URDF tree also needs `FCM_TIP=LINK` (and optionally `FCM_BASE=LINK`).

use std::path::PathBuf;

fn main() {
    // The model-independent API, from the output registry of the generator.
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap_or_default());
    for (file, text) in [
        ("dynamics_trait.rs", fcm_codegen::dynamics_trait()),
        ("nalgebra_api.rs", fcm_codegen::nalgebra_api()),
    ] {
        if let Err(e) = fcm_codegen::write_if_changed(&out.join(file), text.as_bytes()) {
            eprint!("{}", fcm_codegen::render_compile_error(&e));
            std::process::exit(1);
        }
    }
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    // A relative FCM_MODEL is taken from the fcm checkout's root (this crate's parent), the
    // same folder whatever package's build includes fcm-runtime (README, "Tests").
    let workspace = manifest.join("..");
    println!("cargo:rerun-if-env-changed=FCM_MODEL");
    let model = match std::env::var_os("FCM_MODEL") {
        Some(p) => workspace.join(PathBuf::from(p)),
        None => workspace.join("models/fcm.toml"),
    };
    // a URDF tree's chain: FCM_TIP (and FCM_BASE) name its end links
    println!("cargo:rerun-if-env-changed=FCM_TIP");
    println!("cargo:rerun-if-env-changed=FCM_BASE");
    let mut config = fcm_codegen::Config::new().model(&model);
    if let Some(tip) = std::env::var_os("FCM_TIP") {
        config = config.tip(&tip.to_string_lossy());
    }
    if let Some(base) = std::env::var_os("FCM_BASE") {
        config = config.base(&base.to_string_lossy());
    }
    // `compile` prints `rerun-if-changed` for the model and its warnings for cargo.
    if let Err(e) = config.compile() {
        // Cargo shows a failing build script's stderr; the previous output stays as it was.
        // Exit (no panic, so no backtrace) with the located diagnostic.
        eprint!("{}", fcm_codegen::render_compile_error(&e));
        eprintln!("error: fcm could not compile the model {}", model.display());
        std::process::exit(1);
    }
}
