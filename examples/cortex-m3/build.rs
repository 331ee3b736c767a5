//! Puts `memory.x` where cortex-m-rt's `link.x` finds it; names the target for the report.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).expect("write memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    let target = env::var("TARGET").expect("TARGET");
    println!("cargo:rustc-env=FCM_FW_TARGET={target}");
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
