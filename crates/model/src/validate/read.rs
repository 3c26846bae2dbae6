//! Reading a TOML file into its serde type, with syntax errors located.

use crate::diag::{Diagnostic, LoadError, Source};
use serde::de::DeserializeOwned;
use std::path::Path;

/// Reads and parses a TOML file into `T`; a parse error points into it.
pub(crate) fn read_toml<T: DeserializeOwned>(path: &Path) -> Result<(T, Source), LoadError> {
    let text = std::fs::read_to_string(path).map_err(|e| LoadError::Io {
        file: path.to_path_buf(),
        source: e,
    })?;
    let src = Source::new(path, text);
    match toml::from_str::<T>(&src.text) {
        Ok(v) => Ok((v, src)),
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            let (line, col) = if span == (0..0) {
                (0, 0)
            } else {
                src.line_col(span.start)
            };
            Err(LoadError::Syntax(Diagnostic {
                file: path.to_path_buf(),
                line,
                col,
                item: enclosing_item(&src.text, line),
                message: e.message().trim().to_string(),
            }))
        }
    }
}

/// The item around a line, for syntax errors that serde reports without
/// one: the nearest table header above it and the `name` given in that
/// table (``part `link` ``), or the header alone.
fn enclosing_item(text: &str, line: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    if line == 0 || line > lines.len() {
        return String::new();
    }
    let mut start = 0;
    let mut header = None;
    for i in (0..line).rev() {
        let l = lines[i].trim();
        if l.starts_with('[') {
            header = Some(l.trim_matches(|c| c == '[' || c == ']').to_string());
            start = i;
            break;
        }
    }
    let Some(header) = header else {
        return String::new();
    };
    let kind = header
        .rsplit('.')
        .next()
        .unwrap_or(&header)
        .replace('_', " ");
    let end = (start + 1..lines.len())
        .find(|&i| lines[i].trim().starts_with('['))
        .unwrap_or(lines.len());
    let name = lines[start + 1..end].iter().find_map(|l| {
        let (k, v) = l.split_once('=')?;
        (k.trim() == "name").then(|| v.trim().trim_matches('"').to_string())
    });
    match name {
        Some(n) => format!("{kind} `{n}`"),
        None => format!("[{header}]"),
    }
}
