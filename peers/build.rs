//! Compiles the Panda read from its URDF (fingers locked, tip `panda_hand`) for the harness;
//! the other models come from the test-model crate.

use std::path::PathBuf;

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let urdf = root.join("../tests/fixtures/urdf/panda.urdf");
    let result = fcm_codegen::Config::new()
        .model(&urdf)
        .tip("panda_hand")
        .cargo_warnings(false)
        .module("panda_urdf")
        .compile();
    if let Err(e) = result {
        eprint!("{}", fcm_codegen::render_compile_error(&e));
        std::process::exit(1);
    }
}
