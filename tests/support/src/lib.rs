//! Generated modules of the models the integration tests check, one module per model file.
#![allow(clippy::all)]
#![allow(missing_docs)]

pub use fcm_runtime::Real;

use std::path::{Path, PathBuf};

include!(concat!(env!("OUT_DIR"), "/modules.rs"));

/// A generated result flattened row-major to `f64`.
pub trait Flat {
    /// The entries.
    fn flat(&self) -> Vec<f64>;
}

impl Flat for f32 {
    fn flat(&self) -> Vec<f64> {
        vec![f64::from(*self)]
    }
}

impl Flat for f64 {
    fn flat(&self) -> Vec<f64> {
        vec![*self]
    }
}

impl<T: Flat, const K: usize> Flat for [T; K] {
    fn flat(&self) -> Vec<f64> {
        self.iter().flat_map(Flat::flat).collect()
    }
}

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The user's model file, as the tests that read it at run time find it: the file named by
/// `FCM_MODEL` (relative paths from the workspace root, as fcm-runtime's build script takes them), else
/// `models/fcm.toml`. Setting `FCM_MODEL` for a whole `cargo test` compiles and reads one
/// model throughout; setting it only when running already-built tests points just the tests
/// that read the model at run time elsewhere (tests/workflow.rs).
pub fn user_model() -> PathBuf {
    match std::env::var_os("FCM_MODEL") {
        Some(p) => workspace().join(PathBuf::from(p)),
        None => workspace().join("models/fcm.toml"),
    }
}

/// Every model of the repository, as `(name, file)`: the user's model as `fcm`
/// ([`user_model`]), then every other `models/*.toml` and `tests/models/*.toml` by name
/// (`models/scenarios.toml` holds the simulator's experiments, not a model).
pub fn model_files() -> Vec<(String, PathBuf)> {
    let mut out = vec![("fcm".to_string(), user_model())];
    for dir in ["models", "tests/models"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(workspace().join(dir))
            .unwrap_or_else(|e| panic!("{dir}: {e}"))
            .map(|e| e.expect("directory entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for f in files {
            let name = f
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            // the user's model comes first; scenarios and drive-train files (`*.drives.toml`)
            // are not models
            if dir == "models" && (name == "fcm" || name == "scenarios")
                || name.ends_with(".drives")
            {
                continue;
            }
            out.push((name, f));
        }
    }
    out
}

pub mod fcm {
    fcm_runtime::include_model!("fcm");
    include!(concat!(env!("OUT_DIR"), "/fcm_outputs.rs"));
}

pub mod rrr_modified {
    fcm_runtime::include_model!("rrr_modified");
    include!(concat!(env!("OUT_DIR"), "/rrr_modified_outputs.rs"));
}

pub mod stanford_like {
    fcm_runtime::include_model!("stanford_like");
    include!(concat!(env!("OUT_DIR"), "/stanford_like_outputs.rs"));
}

pub mod drives {
    fcm_runtime::include_model!("drives");
    include!(concat!(env!("OUT_DIR"), "/drives_outputs.rs"));
}

pub mod puma560 {
    fcm_runtime::include_model!("puma560");
    include!(concat!(env!("OUT_DIR"), "/puma560_outputs.rs"));
}

pub mod panda {
    fcm_runtime::include_model!("panda");
    include!(concat!(env!("OUT_DIR"), "/panda_outputs.rs"));
}

pub mod fcm_recursive {
    fcm_runtime::include_model!("fcm_recursive");
    include!(concat!(env!("OUT_DIR"), "/fcm_recursive_outputs.rs"));
}

pub mod rrr_modified_recursive {
    fcm_runtime::include_model!("rrr_modified_recursive");
    include!(concat!(
        env!("OUT_DIR"),
        "/rrr_modified_recursive_outputs.rs"
    ));
}

pub mod stanford_like_recursive {
    fcm_runtime::include_model!("stanford_like_recursive");
    include!(concat!(
        env!("OUT_DIR"),
        "/stanford_like_recursive_outputs.rs"
    ));
}

pub mod ur5 {
    fcm_runtime::include_model!("ur5");
    include!(concat!(env!("OUT_DIR"), "/ur5_outputs.rs"));
}

pub mod mixed {
    fcm_runtime::include_model!("mixed");
    include!(concat!(env!("OUT_DIR"), "/mixed_outputs.rs"));
}

pub mod fcm_paper {
    fcm_runtime::include_model!("fcm_paper");
    include!(concat!(env!("OUT_DIR"), "/fcm_paper_outputs.rs"));
}

/// Invokes the caller's macro `$m` with every generated module the cross-checks, physics
/// and derivative tests run on: all but `fcm_paper`, the frozen copy of the user's model.
#[macro_export]
macro_rules! checked_models {
    ($m:ident) => {
        $m!(
            fcm,
            rrr_modified,
            stanford_like,
            puma560,
            panda,
            fcm_recursive,
            rrr_modified_recursive,
            stanford_like_recursive,
            ur5,
            mixed,
            drives
        );
    };
}
