//! Compiler-style rendering of the loader's [`ModelError`]s and [`ModelWarning`]s: the
//! reason, the file, line and column, the offending line with a caret span labelled with
//! the field path, and notes saying how to fix or silence it.
//!
//! ```
//! use fcm_model::{parse_model, render_error};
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
//! The same text appears in `fcm derive/emit/eval/simulate`, for scenario files, and when a
//! build script running `fcm_codegen::Config::compile` fails. The output
//! uses ASCII only and no colours, so that it reads the same in a terminal, in cargo's
//! build-script output and in a CI log; it is bounded in size whatever the input:
//!
//! - the source line is shown in a window of at most [`SNIPPET_WIDTH`] columns around the
//!   span, elided with `...` on either side, and the caret run is at most
//!   [`MAX_CARETS`] long (the header still gives the true column);
//! - tabs are shown as four spaces; other control characters (NUL, CR, DEL, ...), Unicode
//!   line and paragraph separators and invisible format characters (zero-width spaces,
//!   bidirectional overrides, the byte-order mark) are shown as Rust escapes (`\u{0}`), so
//!   that the caret line always has something to point at and what is shown is what is
//!   there;
//! - the reason and the notes are cut at [`MAX_MESSAGE_LEN`] characters each.
//!
//! A message's first line is the reason; each further line of [`ModelError::message`] (such
//! as `help: set ...`) becomes a note under the snippet.

use unicode_width::UnicodeWidthChar;

use crate::load::{ModelError, ModelWarning};

/// The widest source-line window a diagnostic shows, in terminal columns.
pub const SNIPPET_WIDTH: usize = 160;

/// The longest caret run under a span; longer spans end in `...`.
pub const MAX_CARETS: usize = 150;

/// The longest reason or note, in characters; longer ones end in `...`.
pub const MAX_MESSAGE_LEN: usize = 400;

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

/// `text` with control characters escaped, cut at `max` characters.
pub fn visible(text: &str, max: usize) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == max {
            out.push_str("...");
            break;
        }
        if needs_escape(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Characters a terminal would not show as themselves: control characters, line and
/// paragraph separators, and the invisible format characters (zero-width spaces and
/// joiners, the byte-order mark, soft hyphen, and the bidirectional overrides that could
/// reorder what the line appears to say).
fn needs_escape(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{ad}'
                | '\u{61c}'
                | '\u{180e}'
                | '\u{200b}'..='\u{200f}'
                | '\u{2028}'..='\u{202e}'
                | '\u{2060}'..='\u{2069}'
                | '\u{feff}'
                | '\u{fff9}'..='\u{fffb}'
                | '\u{e0000}'..='\u{e007f}'
        )
}

/// A source line prepared for display: the visible text and the caret run under the span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Snippet {
    /// The line as shown (escaped, elided).
    pub text: String,
    /// Columns before the first caret.
    pub caret_column: usize,
    /// The caret run, e.g. `^^^` or `^^^...`.
    pub carets: String,
}

/// Prepares `line` (the offending source line) for display with a caret under the span
/// that starts at the 1-based character `column` and is `span_len` bytes long (clipped to
/// the line, at least one caret). See the module docs for the rules.
pub fn snippet(line: &str, column: usize, span_len: usize) -> Snippet {
    // Two passes over the line and nothing per character kept, so that a 16 MiB line costs
    // no more than itself: first the columns of the span, then the window's text.
    let cells = || {
        line.chars()
            .filter(|c| *c != '\n')
            .map(|c| (c, cell_width(c)))
    };
    let start = column.saturating_sub(1);
    let (mut caret_start, mut caret_end, mut total) = (0, 0, 0);
    let (mut bytes, mut in_span) = (0usize, false);
    for (i, (c, w)) in cells().enumerate() {
        if i == start {
            caret_start = total;
            in_span = true;
        }
        if in_span {
            if bytes >= span_len.max(1) {
                in_span = false;
            } else {
                bytes += c.len_utf8();
            }
        }
        total += w;
        if in_span {
            caret_end = total;
        }
    }
    if start >= cells().count() {
        caret_start = total;
        caret_end = total;
    }
    let mut width = caret_end.saturating_sub(caret_start).max(1);
    let long_span = width > MAX_CARETS;
    if long_span {
        width = MAX_CARETS;
    }
    // The window of columns shown, widened to whole cells.
    let (mut from, mut to) = (0, total);
    if total > SNIPPET_WIDTH {
        from = caret_start.saturating_sub(SNIPPET_WIDTH / 3);
        to = (from + SNIPPET_WIDTH).min(total);
        from = to.saturating_sub(SNIPPET_WIDTH).min(from);
    }
    let mut text = String::new();
    let (mut at, mut shown_from) = (0, None);
    for (c, w) in cells() {
        if at >= from && at + w <= to {
            shown_from.get_or_insert(at);
            push_cell(&mut text, c);
        }
        at += w;
    }
    let shown_from = shown_from.unwrap_or(from);
    let mut out = String::with_capacity(text.len() + 6);
    if shown_from > 0 {
        out.push_str("...");
    }
    out.push_str(&text);
    if to < total {
        out.push_str("...");
    }
    let shift = if shown_from > 0 { 3 } else { 0 };
    let mut carets = "^".repeat(width);
    if long_span {
        carets.push_str("...");
    }
    Snippet {
        text: out,
        caret_column: caret_start.saturating_sub(shown_from) + shift,
        carets,
    }
}

/// Terminal columns of `c` as shown: four for a tab, its escape's length for an invisible
/// character, else its Unicode width (at least one).
fn cell_width(c: char) -> usize {
    if c == '\t' {
        4
    } else if needs_escape(c) {
        c.escape_default().count()
    } else {
        c.width().unwrap_or(1).max(1)
    }
}

fn push_cell(out: &mut String, c: char) {
    if c == '\t' {
        out.push_str("    ");
    } else if needs_escape(c) {
        out.extend(c.escape_default());
    } else {
        out.push(c);
    }
}

/// Renders a located diagnostic.
pub fn render(d: Located<'_>) -> String {
    let mut lines = d.message.lines();
    let reason = visible(lines.next().unwrap_or("").trim(), MAX_MESSAGE_LEN);
    let mut notes: Vec<String> = lines
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(|l| visible(l, MAX_MESSAGE_LEN))
        .collect();
    let severity = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    let file = visible(d.file, MAX_MESSAGE_LEN);
    let mut out = format!("{severity}: {reason}\n");
    let (Some(text), true) = (d.source_text, d.line > 0) else {
        // No location (e.g. the file could not be read): the reason and the file.
        let where_ = if d.field.is_empty() {
            format!("in {file}")
        } else {
            format!("in `{}` of {file}", visible(d.field, MAX_MESSAGE_LEN))
        };
        notes.insert(0, where_);
        for n in notes {
            out.push_str(&format!(" = {n}\n"));
        }
        return out;
    };
    let gutter = d.line.to_string();
    let pad = " ".repeat(gutter.len() + 1);
    let s = snippet(text, d.column, d.span_len);
    let label = if d.field.is_empty() {
        String::new()
    } else {
        format!(" {}", visible(d.field, MAX_MESSAGE_LEN))
    };
    out.push_str(&format!("{pad}--> {file}:{}:{}\n", d.line, d.column));
    out.push_str(&format!("{pad}|\n"));
    out.push_str(format!("{gutter} | {}", s.text).trim_end());
    out.push('\n');
    out.push_str(&format!(
        "{pad}| {}{}{label}\n",
        " ".repeat(s.caret_column),
        s.carets
    ));
    if !notes.is_empty() {
        out.push_str(&format!("{pad}|\n"));
        for n in notes {
            out.push_str(&format!("{pad}= {n}\n"));
        }
    }
    out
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

    #[test]
    fn long_lines_are_elided_around_the_span() {
        let line = format!("kp = [{}]", "1, ".repeat(10_000_000));
        let s = snippet(&line, 20_000_000, 5);
        assert!(s.text.len() <= SNIPPET_WIDTH + 6, "{}", s.text.len());
        assert!(s.text.starts_with("...") && s.text.ends_with("..."));
        // The caret still points at the span's first character.
        let shown: Vec<char> = s.text.chars().collect();
        assert_eq!(shown[s.caret_column], line.chars().nth(19_999_999).unwrap());
        let whole = snippet(&line, 1, line.len());
        assert_eq!(whole.carets.len(), MAX_CARETS + 3);
    }

    #[test]
    fn carets_line_up_after_wide_cells_in_a_long_line() {
        for filler in ["\t", "\u{0}", "\u{7c73}", "a"] {
            let line = format!("k = [{}\"bad\"]", filler.repeat(2_000));
            let column = line.chars().position(|c| c == '"').unwrap() + 1;
            let s = snippet(&line, column, 5);
            // the characters of the text from the caret's column on
            let mut col = 0;
            let shown: String = s
                .text
                .chars()
                .skip_while(|c| {
                    let before = col < s.caret_column;
                    col += c.width().unwrap_or(1);
                    before
                })
                .take(5)
                .collect();
            assert_eq!(shown, "\"bad\"", "{filler:?}: {:?}", s.text);
            assert!(s.text.len() <= 4 * SNIPPET_WIDTH, "{filler:?}");
        }
    }

    #[test]
    fn control_characters_are_visible() {
        let s = snippet("name = \"a\u{0}b\"", 10, 1);
        assert_eq!(s.text, "name = \"a\\u{0}b\"");
        assert_eq!((s.caret_column, s.carets.as_str()), (9, "^^^^^"));
        let r = render(Located {
            severity: Severity::Error,
            file: "x\ny.toml",
            line: 1,
            column: 1,
            span_len: 1,
            field: "",
            message: "bad\u{1b}[31m",
            source_text: Some("\u{0}"),
        });
        assert!(!r.contains('\u{1b}') && !r.contains('\u{0}'), "{r}");
        assert_eq!(r.lines().count(), 5, "{r}");
    }
}
