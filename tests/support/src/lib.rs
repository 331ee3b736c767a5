//! Generated modules of the models the integration tests check, one module per model file.
#![allow(clippy::all)]
#![allow(missing_docs)]

pub use fcm_runtime::Real;

/// The models whose equations and generated code are snapshotted: `(module, path relative
/// to the workspace root)`.
pub const MODEL_FILES: [(&str, &str); 3] = [
    ("fcm", "models/fcm.toml"),
    ("rrr_modified", "tests/models/rrr_modified.toml"),
    ("stanford_like", "tests/models/stanford_like.toml"),
];

/// Every generated module and its model file (the `_recursive` modules are the same models
/// derived with `Method::Recursive`).
pub const MODULES: [(&str, &str); 8] = [
    ("fcm", "models/fcm.toml"),
    ("rrr_modified", "tests/models/rrr_modified.toml"),
    ("stanford_like", "tests/models/stanford_like.toml"),
    ("puma560", "models/puma560.toml"),
    ("panda", "models/panda.toml"),
    ("fcm_recursive", "models/fcm.toml"),
    ("rrr_modified_recursive", "tests/models/rrr_modified.toml"),
    ("stanford_like_recursive", "tests/models/stanford_like.toml"),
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

pub mod puma560 {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/puma560.rs"));
}

pub mod panda {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/panda.rs"));
}

pub mod fcm_recursive {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/fcm_recursive.rs"));
}

pub mod rrr_modified_recursive {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/rrr_modified_recursive.rs"));
}

pub mod stanford_like_recursive {
    use crate::Real;
    include!(concat!(env!("OUT_DIR"), "/stanford_like_recursive.rs"));
}
