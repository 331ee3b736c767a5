//! Compiler-style rendering of the loader's [`ModelError`]s and [`ModelWarning`]s, with
//! [`codespan_reporting`]: the reason, the file, line and column, the offending line with a
//! caret span labelled with the field path, and notes saying how to fix or silence it.
//!
//! ```
//! use fcm_codegen::diagnostic::render_error;
//! use fcm_codegen::model::parse_model;
//!
//! let text = "[model]\nname = \"x\"\nconvention = \"standard\"\ngravity = [\"0 m/s^2\", \"0 m/s^2\", \"-9.81 m\"]\n";
//! let err = parse_model(text, "x.toml").unwrap_err();
//! assert_eq!(
//!     render_error(&err),
//!     "\
//! error: expected acceleration (m/s^2), got length (m)
//!   --> x.toml:4:34
//!   |
//! 4 | gravity = [\"0 m/s^2\", \"0 m/s^2\", \"-9.81 m\"]
//!   |                                  ^^^^^^^^^ model.gravity[2]
//! "
//! );
//! ```
//!
//! The same text appears in `fcm derive/emit/eval` and when a build script running
//! [`Config::compile`](crate::Config::compile) fails ([`render_compile_error`]). The output
//! uses ASCII only and no colours, so that it reads the same in a terminal, in cargo's
//! build-script output and in a CI log.
//!
//! A message's first line is the reason; each further line of [`ModelError::message`] (such
//! as `help: set ...`) becomes a note under the snippet.

use codespan_reporting::diagnostic::{Diagnostic, Label};
use codespan_reporting::files::SimpleFile;
use codespan_reporting::term::{self, Chars, Config};

use crate::compile::Error;
use crate::model::{ModelError, ModelWarning};

/// Whether a diagnostic rejects the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The model is rejected.
    Error,
    /// The model is accepted, but something looks wrong.
    Warning,
}

/// The located parts of a diagnostic, as [`ModelError`] and [`ModelWarning`] both carry them.
#[derive(Clone, Copy, Debug)]
pub struct Located<'a> {
    /// Error or warning.
    pub severity: Severity,
    /// The file name as given to the loader.
    pub file: &'a str,
    /// 1-based line, 0 if unknown.
    pub line: usize,
    /// 1-based column in characters, 0 if unknown.
    pub column: usize,
    /// Length of the offending key or value in bytes (clipped to its line when rendered).
    pub span_len: usize,
    /// The field path, e.g. `links[1].inertia.ixx`, or `""`.
    pub field: &'a str,
    /// The reason (first line), then notes (one per further line).
    pub message: &'a str,
    /// The offending source line.
    pub source_text: Option<&'a str>,
}

impl<'a> From<&'a ModelError> for Located<'a> {
    fn from(e: &'a ModelError) -> Located<'a> {
        Located {
            severity: Severity::Error,
            file: &e.file,
            line: e.line,
            column: e.column,
            span_len: e.span.as_ref().map_or(1, |s| s.end.saturating_sub(s.start)),
            field: &e.field,
            message: &e.message,
            source_text: e.source_text.as_deref(),
        }
    }
}

impl<'a> From<&'a ModelWarning> for Located<'a> {
    fn from(w: &'a ModelWarning) -> Located<'a> {
        Located {
            severity: Severity::Warning,
            file: &w.file,
            line: w.line,
            column: w.column,
            span_len: w.span.as_ref().map_or(1, |s| s.end.saturating_sub(s.start)),
            field: &w.field,
            message: &w.message,
            source_text: w.source_text.as_deref(),
        }
    }
}

/// Renders an error like a compiler does (ends with a newline).
pub fn render_error(e: &ModelError) -> String {
    render(Located::from(e))
}

/// Renders a warning like a compiler does (ends with a newline).
pub fn render_warning(w: &ModelWarning) -> String {
    render(Located::from(w))
}

/// Renders any error of [`Config::compile`](crate::Config::compile): a model error as
/// [`render_error`] does, other errors as one `error: ...` line.
pub fn render_compile_error(e: &Error) -> String {
    match e {
        Error::Model(m) => render_error(m),
        other => format!("error: {other}\n"),
    }
}

/// Renders a located diagnostic.
pub fn render(d: Located<'_>) -> String {
    let mut lines = d.message.lines();
    let reason = lines.next().unwrap_or("").trim();
    let mut notes: Vec<String> = lines
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect();
    let diagnostic = match d.severity {
        Severity::Error => Diagnostic::error(),
        Severity::Warning => Diagnostic::warning(),
    }
    .with_message(reason);

    let config = Config {
        chars: Chars::ascii(),
        ..Config::default()
    };
    let (Some(text), true) = (d.source_text, d.line > 0) else {
        // No location (e.g. the file could not be read): the reason and the file.
        let mut where_ = format!("in {}", d.file);
        if !d.field.is_empty() {
            where_ = format!("in `{}` of {}", d.field, d.file);
        }
        notes.insert(0, where_);
        let diagnostic = diagnostic.with_notes(notes);
        return emit(
            &config,
            &SimpleFile::new(d.file, String::new()),
            &diagnostic,
        );
    };
    // Only the offending line is known (and shown): place it on its own line number by
    // padding the source with empty lines, so that the header says `file:line:column`.
    let text: String = text.chars().filter(|c| *c != '\n' && *c != '\r').collect();
    let start = text
        .char_indices()
        .nth(d.column.saturating_sub(1))
        .map_or(text.len(), |(i, _)| i);
    let end = (start + d.span_len.max(1)).min(text.len());
    let mut end = end.max(start);
    while !text.is_char_boundary(end) {
        end += 1;
    }
    let padding = d.line - 1;
    let mut source = String::with_capacity(padding + text.len() + 1);
    source.extend(std::iter::repeat_n('\n', padding));
    source.push_str(&text);
    source.push('\n');
    let label = Label::primary((), padding + start..padding + end);
    let label = if d.field.is_empty() {
        label
    } else {
        label.with_message(d.field)
    };
    let diagnostic = diagnostic.with_labels(vec![label]).with_notes(notes);
    emit(&config, &SimpleFile::new(d.file, source), &diagnostic)
}

fn emit(config: &Config, file: &SimpleFile<&str, String>, d: &Diagnostic<()>) -> String {
    match term::emit_into_string(config, file, d) {
        Ok(s) => format!("{}\n", s.trim_end()),
        // Cannot happen with a single file that holds the span; never lose the message.
        Err(_) => format!(
            "{}: {}\n",
            match d.severity {
                codespan_reporting::diagnostic::Severity::Warning => "warning",
                _ => "error",
            },
            d.message
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_location() {
        let e = ModelError {
            file: "gone.toml".into(),
            line: 0,
            column: 0,
            span: None,
            field: String::new(),
            message: "cannot read the model file: No such file".into(),
            source_text: None,
        };
        assert_eq!(
            render_error(&e),
            "error: cannot read the model file: No such file\n = in gone.toml\n"
        );
    }

    #[test]
    fn span_past_the_line_and_notes() {
        let w = ModelWarning {
            file: "w.toml".into(),
            line: 12,
            column: 3,
            span: Some(100..400),
            field: "links[0].mass".into(),
            message: "massless\nhelp: set the mass".into(),
            source_text: Some("  mass = \"0 kg\"".into()),
        };
        let r = render_warning(&w);
        assert!(
            r.starts_with("warning: massless\n   --> w.toml:12:3\n"),
            "{r}"
        );
        assert!(r.contains("^^^^^^^^^^^^^ links[0].mass"), "{r}");
        assert!(r.contains("= help: set the mass"), "{r}");
    }
}
