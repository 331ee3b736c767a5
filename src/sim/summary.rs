//! The summary table: per experiment and joint, the computed figures next to the paper's.

use super::trace::Trace;

/// The summary as Markdown.
pub fn summary_markdown(traces: &[Trace]) -> String {
    let _ = traces;
    String::new()
}
