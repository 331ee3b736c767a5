//! `fcm errata`: the command-line face of [`fcm_paper::errata`].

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
    let a = fcm_paper::errata::analyse(&args.model).map_err(|e| Failure(e.0))?;
    Ok(fcm_paper::errata::render(&a))
}
