//! An interrupted `fcm simulate` never leaves a damaged output: every file in the output
//! folder is either the previous run's or the complete new one (fcm-model/src/files.rs).
//!
//! A first run writes the "old" outputs (1 s); a reference run the "new" ones (2 s, so
//! every file differs). Then the 2 s run is started again over a copy of the old outputs
//! and stopped with SIGINT or SIGKILL: before it writes anything, right after it has
//! replaced its first file (in the middle of writing), and at fractions of its run time.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn simulate(out: &Path, duration: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fcm"));
    c.current_dir(root())
        .args([
            "simulate",
            "--experiment",
            "pd_jet",
            "--experiment",
            "smc_jet",
        ])
        .args(["--duration", duration, "--out"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

/// The visible files of `dir` and their contents.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect()
}

fn fresh(dir: &Path) -> PathBuf {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    dir.to_path_buf()
}

#[derive(Clone, Copy, Debug)]
enum Moment {
    /// After this fraction of the reference run's wall time.
    Fraction(f64),
    /// As soon as the first output file has been replaced.
    FirstFileReplaced,
}

#[test]
fn interrupted_runs_leave_old_or_complete_new_files() {
    let base = std::env::temp_dir().join(format!("fcm-interrupt-{}", std::process::id()));
    let old_dir = fresh(&base.join("old"));
    assert!(simulate(&old_dir, "1 s").status().unwrap().success());
    let new_dir = fresh(&base.join("new"));
    let start = Instant::now();
    assert!(simulate(&new_dir, "2 s").status().unwrap().success());
    let run_time = start.elapsed();
    let (old, new) = (contents(&old_dir), contents(&new_dir));
    assert_eq!(
        old.keys().collect::<Vec<_>>(),
        new.keys().collect::<Vec<_>>()
    );
    assert!(old.len() >= 5, "{:?}", old.keys());
    for (name, bytes) in &old {
        assert_ne!(bytes, &new[name], "{name}: the two runs must differ");
    }

    let mut outcomes = Vec::new();
    let mut mid_write = 0;
    for signal in ["INT", "KILL"] {
        for moment in [
            Moment::Fraction(0.05),
            Moment::FirstFileReplaced,
            Moment::Fraction(0.5),
            Moment::Fraction(0.8),
            Moment::Fraction(0.95),
        ] {
            let dir = fresh(&base.join("run"));
            for (name, bytes) in &old {
                std::fs::write(dir.join(name), bytes).unwrap();
            }
            let mut child = simulate(&dir, "2 s").spawn().unwrap();
            let t0 = Instant::now();
            match moment {
                Moment::Fraction(f) => std::thread::sleep(run_time.mul_f64(f)),
                Moment::FirstFileReplaced => {
                    while t0.elapsed() < run_time * 4
                        && contents(&dir).iter().all(|(n, b)| *b == old[n])
                    {
                        std::thread::sleep(Duration::from_micros(200));
                    }
                }
            }
            let killed = Command::new("kill")
                .args([format!("-{signal}"), child.id().to_string()])
                .status()
                .unwrap();
            let status = child.wait().unwrap();
            let now = contents(&dir);
            assert_eq!(
                now.keys().collect::<Vec<_>>(),
                old.keys().collect::<Vec<_>>(),
                "SIG{signal} at {moment:?}: files appeared or vanished"
            );
            let mut replaced = 0;
            for (name, bytes) in &now {
                if *bytes == new[name] {
                    replaced += 1;
                } else {
                    assert_eq!(
                        *bytes, old[name],
                        "SIG{signal} at {moment:?}: {name} is neither the old nor the new file"
                    );
                }
            }
            if 0 < replaced && replaced < now.len() {
                mid_write += 1;
            }
            outcomes.push(format!(
                "SIG{signal} at {moment:?}: {replaced}/{} files replaced (kill {}, exit {status})",
                now.len(),
                if killed.success() { "sent" } else { "too late" }
            ));
        }
    }
    println!("{}", outcomes.join("\n"));
    // A complete run afterwards removes what the killed ones left behind.
    let dir = base.join("run");
    assert!(simulate(&dir, "2 s").status().unwrap().success());
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "temporary files left behind: {left:?}");
    // The moments must have hit the writing phase at least once, or the test proved little.
    assert!(
        mid_write > 0,
        "no interruption landed while files were being written:\n{}",
        outcomes.join("\n")
    );
    std::fs::remove_dir_all(&base).ok();
}
