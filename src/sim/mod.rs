//! The simulator: the paper's experiments on the generated model (`fcm simulate`).

pub mod plot;
pub mod summary;
pub mod trace;

use crate::cli::Failure;

/// Arguments of `fcm simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: std::path::PathBuf,
}

/// Runs `fcm simulate`.
pub fn run(args: SimulateArgs) -> Result<String, Failure> {
    let _ = args;
    Err(Failure("fcm simulate: not built yet".into()))
}
