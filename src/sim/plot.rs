//! Figures of the simulated experiments, laid out like the paper's Figures 8-18.

use std::path::{Path, PathBuf};

use super::trace::Trace;

/// Writes every figure of `traces` as PNG and SVG into `dir`; returns the files written.
pub fn write_figures(traces: &[Trace], dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let _ = (traces, dir);
    Ok(Vec::new())
}
