//! URDF files (in progress).
#![allow(clippy::result_large_err)]
use crate::{LoadOptions, Model, ModelError};
/// Parses a URDF (not yet: always an error).
pub fn parse_urdf(
    text: &str,
    source_name: &str,
    _options: &LoadOptions,
) -> Result<Model, ModelError> {
    Err(ModelError::at(
        source_name,
        text,
        0..0,
        "",
        "URDF files are not read yet",
    ))
}
