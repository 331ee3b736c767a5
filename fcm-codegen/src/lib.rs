//! fcm-codegen: equations to straight-line, `no_std` Rust, and the build-script API.
//!
//! A build script compiles a model file into Rust that a `no_std` crate includes:
//!
//! ```no_run
//! // build.rs
//! fn main() {
//!     // prints cargo:rerun-if-changed for the model file itself, and its warnings
//!     if let Err(e) = fcm_codegen::Config::new().model("models/arm.toml").module("arm").compile() {
//!         eprint!("{}", fcm_codegen::render_compile_error(&e));
//!         std::process::exit(1);
//!     }
//! }
//! ```
//! and the crate (depending on `fcm-runtime`): `pub mod arm { fcm_runtime::include_model!("arm"); }`.
//!
//! The pipeline is `fcm_model` (TOML with units -> [`fcm_model::Chain`]) ->
//! `fcm_dynamics` (equations) -> `lower` (common subexpressions) -> `emit`
//! (straight-line Rust) -> [`generate()`] (module, header, formatting). [`print_outputs`]
//! writes the same programs as equations a person reviews (`fcm derive`), with the same
//! names.
#![warn(missing_docs)]
#![forbid(unsafe_code)]
// The crate docs show a whole `build.rs`, whose `main` is the point.
#![allow(clippy::needless_doctest_main)]

mod api;
mod compile;
mod emit;
mod generate;
mod lower;
mod print;

pub use fcm_model::{render_error, render_warning};

pub use api::{dynamics_trait, nalgebra_api};
pub use compile::{
    generate_model, generate_model_with, module_info, render_compile_error, write_if_changed,
    Compiled, Config, Error,
};
pub use emit::{Arg, Function, OpCounts, Shape};
pub use generate::{functions, generate, GeneratedCode, ModuleInfo};
pub use print::{print_outputs, Factor, Math, Printed, Term};
