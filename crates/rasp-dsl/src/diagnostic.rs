//! Diagnostics: every problem found in a model, with spans, rendered by ariadne.

use std::fmt::{self, Write as _};

use ariadne::{Color, Config, IndexType, Label as AriadneLabel, Report, ReportKind, Source};

use crate::model::Span;

/// A secondary span with its own short message ("first declared here").
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Label {
    /// Where the label points.
    pub span: Span,
    /// What the label says.
    pub message: String,
}

/// Whether a diagnostic rejects the model or only warns about it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Severity {
    /// The model is invalid.
    #[default]
    Error,
    /// The model is valid, but something deserves attention.
    Warning,
}

/// One error (or warning) in a model, pointing at the source text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The primary span (underlined).
    pub span: Span,
    /// The headline, e.g. "unknown name `x5`".
    pub message: String,
    /// Text under the primary span; empty for none.
    pub primary_label: String,
    /// Secondary spans.
    pub labels: Vec<Label>,
    /// A hint on how to fix the problem.
    pub help: Option<String>,
}

impl Diagnostic {
    /// A diagnostic with a headline at a span.
    pub fn new(span: Span, message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Error,
            span,
            message: message.into(),
            primary_label: String::new(),
            labels: Vec::new(),
            help: None,
        }
    }

    /// A warning with a headline at a span.
    pub fn warning(span: Span, message: impl Into<String>) -> Self {
        Self {
            severity: Severity::Warning,
            ..Self::new(span, message)
        }
    }

    /// Sets the text under the primary span.
    pub fn with_primary(mut self, text: impl Into<String>) -> Self {
        self.primary_label = text.into();
        self
    }

    /// Adds a secondary label.
    pub fn with_label(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
        });
        self
    }

    /// Sets the help text.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// 1-based line and column (in characters) of the start of the primary
    /// span, as underlined (an empty span at the very end of the text is
    /// shown on its last character).
    pub fn line_col(&self, source: &str) -> (usize, usize) {
        line_col(source, visible_range(source, self.span).start)
    }
}

/// 1-based line and column (in characters) of a byte offset; offsets past
/// the end or inside a character are clamped to a valid position.
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let offset = floor_char_boundary(source, offset);
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let mut column = before[line_start..].chars().count() + 1;
    // A byte-order mark is not a character anyone sees.
    if line == 1 && source.starts_with('\u{FEFF}') && column > 1 {
        column -= 1;
    }
    (line, column)
}

fn floor_char_boundary(source: &str, offset: usize) -> usize {
    let mut offset = offset.min(source.len());
    while !source.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

fn ceil_char_boundary(source: &str, offset: usize) -> usize {
    let mut offset = offset.min(source.len());
    while !source.is_char_boundary(offset) {
        offset += 1;
    }
    offset
}

/// All errors of one model, in source order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Diagnostics {
    items: Vec<Diagnostic>,
}

/// Most diagnostics kept for one file; a note says how many more there were.
pub const MAX_DIAGNOSTICS: usize = 100;

impl Diagnostics {
    /// Wraps a list, sorting it by position, dropping exact duplicates and
    /// keeping at most [`MAX_DIAGNOSTICS`].
    pub fn from_vec(mut items: Vec<Diagnostic>) -> Self {
        items.sort_by_key(|d| (d.span.start, d.span.end));
        items.dedup();
        if items.len() > MAX_DIAGNOSTICS {
            let more = items.len() - MAX_DIAGNOSTICS;
            items.truncate(MAX_DIAGNOSTICS);
            let span = items.last().map(|d| d.span).unwrap_or_default();
            items.push(
                Diagnostic::new(span, format!("{more} more errors not shown"))
                    .with_primary("the last error shown")
                    .with_help("fix the errors above first"),
            );
        }
        Self { items }
    }

    /// The diagnostics in source order.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.items.iter()
    }

    /// Number of diagnostics.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether there is no diagnostic.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Renders every diagnostic with ariadne: file:line:column, the source
    /// line, the underlined span, labels and help.
    pub fn render(&self, source: &str, path: &str, color: bool) -> String {
        let mut out = Vec::new();
        // Indexing the lines once serves every diagnostic.
        let mut cache = (path, Source::from(source));
        for diagnostic in &self.items {
            render_one(diagnostic, source, path, color, &mut cache, &mut out);
        }
        String::from_utf8_lossy(&out).into_owned()
    }
}

impl<'a> IntoIterator for &'a Diagnostics {
    type Item = &'a Diagnostic;
    type IntoIter = std::slice::Iter<'a, Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.items.iter()
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.items.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{}", d.message)?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// Clamps a span to the source and widens an empty span to one character,
/// so that ariadne always has something to underline.
fn visible_range(source: &str, span: Span) -> std::ops::Range<usize> {
    let start = floor_char_boundary(source, span.start);
    let mut end = ceil_char_boundary(source, span.end.max(start));
    if end == start {
        end = source[start..]
            .chars()
            .next()
            .map_or(start, |c| start + c.len_utf8());
        if end == start {
            // At the very end of the text: point at the last character instead.
            if let Some(c) = source[..start].chars().next_back() {
                return start - c.len_utf8()..start;
            }
        }
    }
    start..end
}

fn render_one<'p>(
    d: &Diagnostic,
    source: &str,
    path: &'p str,
    color: bool,
    cache: &mut (&'p str, Source<&str>),
    out: &mut Vec<u8>,
) {
    let (line, column) = d.line_col(source);
    let mut out_header = format!("{path}:{line}:{column}: {}\n", d.message).into_bytes();
    if touches_long_line(source, d) {
        out.extend_from_slice(render_long(d, source, path).as_bytes());
        return;
    }
    if source.is_empty() {
        // ariadne has no line to show for an empty file; the header says it all.
        out.append(&mut out_header);
        if let Some(help) = &d.help {
            out.extend_from_slice(format!("  help: {help}\n").as_bytes());
        }
        return;
    }
    let config = Config::default()
        .with_color(color)
        .with_index_type(IndexType::Byte);
    let primary = visible_range(source, d.span);
    let kind = match d.severity {
        Severity::Error => ReportKind::Error,
        Severity::Warning => ReportKind::Warning,
    };
    let mut builder = Report::build(kind, (path, primary.clone()))
        .with_config(config)
        .with_message(format!("{path}:{line}:{column}: {}", d.message));
    // ariadne draws no underline for a label without text; a diagnostic
    // whose secondary labels already show the parts needs no primary one.
    if !d.primary_label.is_empty() || d.labels.is_empty() {
        let text = if d.primary_label.is_empty() {
            "here"
        } else {
            d.primary_label.as_str()
        };
        let mut label = AriadneLabel::new((path, primary))
            .with_order(0)
            .with_message(text);
        if color {
            label = label.with_color(Color::Red);
        }
        builder = builder.with_label(label);
    }
    for (i, l) in d.labels.iter().enumerate() {
        let mut label = AriadneLabel::new((path, visible_range(source, l.span)))
            .with_message(&l.message)
            .with_order(i as i32 + 1);
        if color {
            label = label.with_color(Color::Blue);
        }
        builder = builder.with_label(label);
    }
    if let Some(help) = &d.help {
        builder = builder.with_help(help);
    }
    if builder.finish().write(&mut *cache, &mut *out).is_err() {
        out.append(&mut out_header);
    }
}

/// Lines longer than this (in bytes) are shown as an excerpt around the span.
pub const MAX_SHOWN_LINE: usize = 500;

/// Characters of context shown on each side of a span on a long line.
const EXCERPT_CONTEXT: usize = 40;

/// Whether a span of the diagnostic lies on a line too long to echo whole.
fn touches_long_line(source: &str, d: &Diagnostic) -> bool {
    std::iter::once(d.span)
        .chain(d.labels.iter().map(|l| l.span))
        .any(|span| {
            let r = visible_range(source, span);
            let start = source[..r.start].rfind('\n').map_or(0, |i| i + 1);
            let end = source[r.start..]
                .find('\n')
                .map_or(source.len(), |i| r.start + i);
            end - start > MAX_SHOWN_LINE
        })
}

/// One span as `line | ...excerpt...` and an underline, at most a few
/// hundred characters whatever the length of the line.
fn excerpt(source: &str, span: Span, text: &str, out: &mut String) {
    let r = visible_range(source, span);
    let line_start = source[..r.start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = source[r.start..]
        .find('\n')
        .map_or(source.len(), |i| r.start + i);
    let (line, _) = line_col(source, r.start);
    let before: Vec<char> = source[line_start..r.start].chars().collect();
    let marked_end = r.end.min(line_end).max(r.start);
    let marked: Vec<char> = source[r.start..marked_end].chars().collect();
    let after: Vec<char> = source[marked_end..line_end].chars().collect();
    let shown_before = before.len().min(EXCERPT_CONTEXT);
    let shown_marked = marked.len().clamp(1, 2 * EXCERPT_CONTEXT);
    let shown_after = after.len().min(EXCERPT_CONTEXT);
    let mut shown = String::new();
    if shown_before < before.len() {
        shown.push_str("...");
    }
    let lead = shown.chars().count() + shown_before;
    shown.extend(&before[before.len() - shown_before..]);
    shown.extend(marked.iter().take(shown_marked));
    if shown_marked < marked.len() {
        shown.push_str("...");
    }
    shown.extend(&after[..shown_after]);
    if shown_after < after.len() {
        shown.push_str("...");
    }
    let width = line.to_string().len();
    let _ = writeln!(out, " {line:>width$} | {shown}");
    let underline = "^".repeat(shown_marked.min(marked.len().max(1)));
    let _ = writeln!(
        out,
        " {:>width$} | {}{underline} {text}",
        "",
        " ".repeat(lead)
    );
}

/// A diagnostic on a very long line, rendered without echoing the line.
fn render_long(d: &Diagnostic, source: &str, path: &str) -> String {
    let (line, column) = d.line_col(source);
    let kind = match d.severity {
        Severity::Error => "Error",
        Severity::Warning => "Warning",
    };
    let mut out = format!("{kind}: {path}:{line}:{column}: {}\n", d.message);
    let primary = if d.primary_label.is_empty() {
        "here"
    } else {
        d.primary_label.as_str()
    };
    excerpt(source, d.span, primary, &mut out);
    for l in &d.labels {
        excerpt(source, l.span, &l.message, &mut out);
    }
    let _ = writeln!(
        out,
        "   (line {line} is {} characters long; an excerpt is shown)",
        source
            .lines()
            .nth(line - 1)
            .map_or(0, |l| l.chars().count())
    );
    if let Some(help) = &d.help {
        let _ = writeln!(out, "   Help: {help}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(source: &str, offset: usize, expect: (usize, usize)) {
        assert_eq!(
            line_col(source, offset),
            expect,
            "offset {offset} in {source:?}"
        );
    }

    #[test]
    fn line_col_counts_lines_and_characters() {
        check("", 0, (1, 1));
        check("ab\ncd", 0, (1, 1));
        check("ab\ncd", 3, (2, 1));
        check("ab\ncd", 4, (2, 2));
        check("ab\ncd", 99, (2, 3));
        // "é" is two bytes: the column counts characters.
        check("é=1", 2, (1, 2));
        check("é=1", 1, (1, 1));
    }

    #[test]
    fn render_handles_empty_sources_and_spans_at_the_end() {
        let d = Diagnostics::from_vec(vec![Diagnostic::new(Span { start: 0, end: 0 }, "empty")]);
        assert!(d.render("", "m.rasp", false).contains("m.rasp:1:1: empty"));
        let d = Diagnostics::from_vec(vec![Diagnostic::new(Span { start: 3, end: 3 }, "eof")]);
        assert!(d.render("abc", "m.rasp", false).contains("m.rasp:1:3: eof"));
    }
}
