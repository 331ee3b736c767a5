//! Generated modules of the models the integration tests check, one module per model file.
#![allow(clippy::all)]
#![allow(missing_docs)]

pub use fcm_runtime::Real;

/// Path of each model file, relative to the workspace root.
pub const MODEL_FILES: [(&str, &str); 3] = [
    ("fcm", "models/fcm.toml"),
    ("rrr_modified", "tests/models/rrr_modified.toml"),
    ("stanford_like", "tests/models/stanford_like.toml"),
];

pub mod fcm {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/fcm.rs"));
}

pub mod rrr_modified {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/rrr_modified.rs"));
}

pub mod stanford_like {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/stanford_like.rs"));
}
