//! Diagnostics: what is wrong, where (file, line, column), rendered with
//! `codespan-reporting` for people and available as plain records for tools and tests.

use crate::source::{LineColumn, SourceFile, Span};
use codespan_reporting::diagnostic as cs;
use codespan_reporting::files::SimpleFiles;
use codespan_reporting::term;
use std::fmt;
use std::sync::Arc;

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The input is accepted, but probably not what was meant.
    Warning,
    /// The input is invalid.
    Error,
}

/// A secondary location shown with a diagnostic ("declared here").
#[derive(Debug, Clone)]
pub struct Label {
    /// The file the label points into.
    pub file: Arc<SourceFile>,
    /// What it points at.
    pub span: Span,
    /// Text shown next to it.
    pub message: String,
}

/// One problem found in an input file.
#[derive(Debug, Clone)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// What is wrong, in one sentence.
    pub message: String,
    /// The file of the offending token.
    pub file: Arc<SourceFile>,
    /// The offending token.
    pub span: Span,
    /// Short text under the caret (may be empty).
    pub primary_label: String,
    /// Related locations.
    pub labels: Vec<Label>,
    /// Hints and explanations shown after the source excerpt.
    pub notes: Vec<String>,
}

/// A diagnostic reduced to plain data: what tests assert and `--json` prints.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct DiagnosticRecord {
    /// File name as given to the parser.
    pub file: String,
    /// 1-based line of the offending token.
    pub line: usize,
    /// 1-based column (characters) of the offending token.
    pub column: usize,
    /// `error` or `warning`.
    pub severity: Severity,
    /// The message.
    pub message: String,
}

impl Diagnostic {
    /// An error at `span` of `file`.
    pub fn error(file: &Arc<SourceFile>, span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Error,
            message: message.into(),
            file: Arc::clone(file),
            span,
            primary_label: String::new(),
            labels: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// A warning at `span` of `file`.
    pub fn warning(file: &Arc<SourceFile>, span: Span, message: impl Into<String>) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(file, span, message)
        }
    }

    /// Set the text shown under the caret.
    pub fn with_primary_label(mut self, text: impl Into<String>) -> Self {
        self.primary_label = text.into();
        self
    }

    /// Add a related location.
    pub fn with_label(
        mut self,
        file: &Arc<SourceFile>,
        span: Span,
        text: impl Into<String>,
    ) -> Self {
        self.labels.push(Label {
            file: Arc::clone(file),
            span,
            message: text.into(),
        });
        self
    }

    /// Add a note or hint.
    pub fn with_note(mut self, text: impl Into<String>) -> Self {
        self.notes.push(text.into());
        self
    }

    /// Line and column (1-based) of the offending token.
    pub fn position(&self) -> LineColumn {
        self.file.line_column(self.span.start)
    }

    /// The diagnostic as plain data.
    pub fn record(&self) -> DiagnosticRecord {
        let LineColumn { line, column } = self.position();
        DiagnosticRecord {
            file: self.file.name().to_owned(),
            line,
            column,
            severity: self.severity,
            message: self.message.clone(),
        }
    }
}

impl fmt::Display for Diagnostic {
    /// `file:line:column: severity: message` on one line.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let LineColumn { line, column } = self.position();
        let severity = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(
            f,
            "{}:{line}:{column}: {severity}: {}",
            self.file.name(),
            self.message
        )
    }
}

/// An ordered collection of diagnostics, possibly from several files.
#[derive(Debug, Clone, Default)]
pub struct Diagnostics {
    items: Vec<Diagnostic>,
}

impl Diagnostics {
    /// No diagnostics.
    pub fn new() -> Self {
        Diagnostics::default()
    }

    /// Add one.
    pub fn push(&mut self, diagnostic: Diagnostic) {
        self.items.push(diagnostic);
    }

    /// Add one and return it for further decoration.
    pub(crate) fn push_mut(&mut self, diagnostic: Diagnostic) -> &mut Diagnostic {
        let index = self.items.len();
        self.items.push(diagnostic);
        &mut self.items[index]
    }

    /// Add all of `other`.
    pub fn extend(&mut self, other: Diagnostics) {
        self.items.extend(other.items);
    }

    /// True if any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.items.iter().any(|d| d.severity == Severity::Error)
    }

    /// True if there are none at all.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// How many there are.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// The diagnostics in the order they were found.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.items.iter()
    }

    /// Only the errors.
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.items.iter().filter(|d| d.severity == Severity::Error)
    }

    /// Every diagnostic as plain data.
    pub fn records(&self) -> Vec<DiagnosticRecord> {
        self.items.iter().map(Diagnostic::record).collect()
    }

    /// Sort by file, then position, keeping the order of equal positions.
    pub fn sort(&mut self) {
        self.items
            .sort_by_key(|d| (d.file.name().to_owned(), d.span.start));
    }

    /// Render every diagnostic as a human would want to read it: `file:line:column`, the
    /// source line and a caret under the offending token (rendered by codespan-reporting).
    pub fn render(&self) -> String {
        self.render_styled(false)
    }

    /// [`Diagnostics::render`] with ANSI colours (for a terminal).
    pub fn render_ansi(&self) -> String {
        self.render_styled(true)
    }

    fn render_styled(&self, color: bool) -> String {
        let mut files = SimpleFiles::new();
        let mut ids: Vec<(*const SourceFile, usize)> = Vec::new();
        let mut id_of = |file: &Arc<SourceFile>, files: &mut SimpleFiles<String, String>| {
            let key = Arc::as_ptr(file);
            if let Some((_, id)) = ids.iter().find(|(k, _)| *k == key) {
                return *id;
            }
            let id = files.add(file.name().to_owned(), file.text().to_owned());
            ids.push((key, id));
            id
        };
        let config = term::Config::default();
        let mut out = String::new();
        for d in &self.items {
            let primary = id_of(&d.file, &mut files);
            let mut labels = vec![
                cs::Label::primary(primary, clamp(&d.file, d.span)).with_message(&d.primary_label),
            ];
            for label in &d.labels {
                let id = id_of(&label.file, &mut files);
                labels.push(
                    cs::Label::secondary(id, clamp(&label.file, label.span))
                        .with_message(&label.message),
                );
            }
            let diagnostic = match d.severity {
                Severity::Error => cs::Diagnostic::error(),
                Severity::Warning => cs::Diagnostic::warning(),
            }
            .with_message(&d.message)
            .with_labels(labels)
            .with_notes(d.notes.clone());
            let rendered = if color {
                let mut buffer = term::termcolor::Buffer::ansi();
                term::emit_to_write_style(&mut buffer, &config, &files, &diagnostic)
                    .map(|()| String::from_utf8_lossy(buffer.as_slice()).into_owned())
            } else {
                term::emit_into_string(&config, &files, &diagnostic)
            };
            match rendered {
                Ok(text) => out.push_str(&text),
                // The renderer only fails on spans outside the file, which `clamp` rules
                // out; fall back to the one-line form rather than lose the diagnostic.
                Err(_) => {
                    out.push_str(&d.to_string());
                    out.push('\n');
                }
            }
        }
        out
    }
}

/// Keep a span inside the text and on character boundaries, so rendering cannot fail.
fn clamp(file: &SourceFile, span: Span) -> std::ops::Range<usize> {
    let text = file.text();
    let mut start = span.start.min(text.len());
    while start > 0 && !text.is_char_boundary(start) {
        start -= 1;
    }
    let mut end = span.end.clamp(start, text.len());
    while end < text.len() && !text.is_char_boundary(end) {
        end += 1;
    }
    start..end
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for d in &self.items {
            writeln!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Self {
        Diagnostics { items: vec![d] }
    }
}

impl IntoIterator for Diagnostics {
    type Item = Diagnostic;
    type IntoIter = std::vec::IntoIter<Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.items.into_iter()
    }
}

impl<'a> IntoIterator for &'a Diagnostics {
    type Item = &'a Diagnostic;
    type IntoIter = std::slice::Iter<'a, Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.items.iter()
    }
}
