//! Tells the tests which external tools this machine has, so that a test that needs one is
//! reported as *ignored* (with the install command) where it is missing, instead of
//! passing without having run: `cfg(fcm_has_qemu)` for `qemu-system-arm`,
//! `cfg(fcm_has_arm_gcc)` for `arm-none-eabi-gcc` (tests/firmware.rs). CI installs both.
//!
//! It reruns when `PATH` or a folder on it changes (an install adds a file there).

use std::path::Path;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(fcm_has_qemu)");
    println!("cargo::rustc-check-cfg=cfg(fcm_has_arm_gcc)");
    println!("cargo::rerun-if-env-changed=PATH");
    println!("cargo::rerun-if-changed=build.rs");
    let path = std::env::var_os("PATH").unwrap_or_default();
    let dirs: Vec<_> = std::env::split_paths(&path)
        .filter(|d| d.is_dir())
        .collect();
    for d in &dirs {
        // Only folders that exist: a missing one would make cargo rerun this every build.
        println!("cargo::rerun-if-changed={}", d.display());
    }
    let has = |tool: &str| dirs.iter().any(|d| is_executable(&d.join(tool)));
    if has("qemu-system-arm") {
        println!("cargo::rustc-cfg=fcm_has_qemu");
    }
    if has("arm-none-eabi-gcc") {
        println!("cargo::rustc-cfg=fcm_has_arm_gcc");
    }
}

fn is_executable(p: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        p.metadata()
            .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    }
    #[cfg(not(unix))]
    {
        p.is_file()
    }
}
