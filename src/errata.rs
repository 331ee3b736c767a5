//! `fcm errata`: where the paper's appendix disagrees with the derivation.

use crate::cli::Failure;

/// Arguments of `fcm errata`.
#[derive(Debug, clap::Args)]
pub struct ErrataArgs {
    /// The model file.
    #[arg(long, default_value = "models/fcm.toml")]
    pub model: std::path::PathBuf,
}

/// Runs `fcm errata`.
pub fn run(args: ErrataArgs) -> Result<String, Failure> {
    let _ = args;
    Err(Failure("fcm errata: not built yet".into()))
}
