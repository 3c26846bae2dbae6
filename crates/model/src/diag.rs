//! Diagnostics that point into model files: file, line, column and item.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// One problem found in a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub file: PathBuf,
    /// 1-based line; 0 when the problem has no position.
    pub line: usize,
    /// 1-based column (characters).
    pub col: usize,
    /// The item concerned, e.g. ``joint `u2` ``; empty for file-level problems.
    pub item: String,
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.col)?;
        }
        if self.item.is_empty() {
            write!(f, ": {}", self.message)
        } else {
            write!(f, ": {}: {}", self.item, self.message)
        }
    }
}

/// A source file's text with the means to turn byte offsets into lines.
#[derive(Clone, Debug)]
pub struct Source {
    pub path: PathBuf,
    pub text: String,
    line_starts: Vec<usize>,
}

impl Source {
    pub fn new(path: &Path, text: String) -> Source {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Source {
            path: path.to_path_buf(),
            text,
            line_starts,
        }
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let start = self.line_starts[line - 1];
        let col = self.text[start..offset].chars().count() + 1;
        (line, col)
    }

    /// A diagnostic at `span` (its start) about `item`.
    pub fn at(
        &self,
        span: &Range<usize>,
        item: impl Into<String>,
        message: impl Into<String>,
    ) -> Diagnostic {
        let (line, col) = if span.is_empty() && span.start == 0 {
            (0, 0)
        } else {
            self.line_col(span.start)
        };
        Diagnostic {
            file: self.path.clone(),
            line,
            col,
            item: item.into(),
            message: message.into(),
        }
    }
}

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read: missing, not a regular file (a
    /// device such as `/dev/zero`), over the size limit, or not UTF-8.
    #[error("{}: cannot read: {reason}", file.display())]
    Read { file: PathBuf, reason: String },
    /// The file is not valid TOML or does not have the model's shape.
    #[error("{0}")]
    Syntax(Diagnostic),
    /// The file parsed but breaks validation rules; all problems found.
    #[error("{}", join(.0))]
    Invalid(Vec<Diagnostic>),
}

impl LoadError {
    /// All diagnostics of the error (one for I/O and syntax errors).
    pub fn diagnostics(&self) -> Vec<Diagnostic> {
        match self {
            LoadError::Read { file, reason } => vec![Diagnostic {
                file: file.clone(),
                line: 0,
                col: 0,
                item: String::new(),
                message: format!("cannot read: {reason}"),
            }],
            LoadError::Syntax(d) => vec![d.clone()],
            LoadError::Invalid(ds) => ds.clone(),
        }
    }
}

fn join(ds: &[Diagnostic]) -> String {
    ds.iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The closest of `candidates` to `name`, if close enough to suggest.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let mut best: Option<(&str, f64)> = None;
    for c in candidates {
        let score = strsim::normalized_damerau_levenshtein(name, c);
        if score > best.map(|b| b.1).unwrap_or(0.0) {
            best = Some((c, score));
        }
    }
    best.filter(|&(_, s)| s >= 0.6).map(|(c, _)| c)
}
