//! Puts `memory.x` where cortex-m-rt's `link.x` finds it; names the target for the report.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).expect("write memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    let target = env::var("TARGET").expect("TARGET");
    println!("cargo:rustc-env=FCM_FW_TARGET={target}");
    // feature `libgcc-float`: link the toolchain's libgcc ahead of compiler-builtins, so that
    // its hand-written Thumb-2 soft-float routines (__aeabi_fadd, ...) are the ones used
    if env::var_os("CARGO_FEATURE_LIBGCC_FLOAT").is_some() {
        let cpu = if target.starts_with("thumbv7em") {
            "-mcpu=cortex-m4"
        } else {
            "-mcpu=cortex-m3"
        };
        let float = if target.ends_with("eabihf") {
            "-mfloat-abi=hard"
        } else {
            "-mfloat-abi=soft"
        };
        let path = std::process::Command::new("arm-none-eabi-gcc")
            .args([cpu, "-mthumb", float, "-print-libgcc-file-name"])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()));
        match path {
            Some(lib) if lib.is_file() => {
                println!(
                    "cargo:rustc-link-search=native={}",
                    lib.parent().unwrap().display()
                );
                println!("cargo:rustc-link-lib=static=gcc");
            }
            _ => {
                eprintln!("feature libgcc-float needs arm-none-eabi-gcc (apt-get install gcc-arm-none-eabi)");
                std::process::exit(1);
            }
        }
    }
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
