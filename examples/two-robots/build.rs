//! Compiles both robots into `OUT_DIR`, one module each, as any crate of your own would.

fn main() {
    for (model, module) in [
        ("../../models/fcm.toml", "cannon"),
        ("models/arm3.toml", "arm"),
    ] {
        // `compile` prints `cargo:rerun-if-changed` for the model and its warnings.
        if let Err(e) = fcm_codegen::Config::new()
            .model(model)
            .module(module)
            .compile()
        {
            eprint!("{}", fcm_codegen::render_compile_error(&e));
            std::process::exit(1);
        }
    }
}
