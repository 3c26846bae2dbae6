//! Names of one kind (unique, well formed) and references to them.

use super::{Scope, Validator};
use crate::diag::{did_you_mean, Source};
use crate::model::MarkerRef;
use crate::spec::Name;
use std::collections::HashMap;

/// Longest name in bytes (the usual file-name limit; the same as
/// `clonk_h5::MAX_NAME_BYTES`).
pub const MAX_NAME_BYTES: usize = 200;

/// Whether a name can stand unchanged in an HDF5 link name and in a file
/// name, where names go (`run/sensors/<name>`, `spectrogram_<name>.png`):
/// no `/`, `\` or control character, at most [`MAX_NAME_BYTES`] bytes.
/// The rule of `clonk_h5::check_name`, replicated here because the model
/// crate does not depend on the HDF5 crate; `.`, white space and empty
/// names are refused by `Validator::names` already.
pub fn check_path_name(name: &str) -> Result<(), String> {
    if name.len() > MAX_NAME_BYTES {
        return Err(format!(
            "the name is {} bytes long, more than the {MAX_NAME_BYTES} a file name may have",
            name.len()
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|c| matches!(c, '/' | '\\') || c.is_control())
    {
        let shown = match c {
            '/' => "`/`".to_string(),
            '\\' => "`\\`".to_string(),
            c => format!("the control character U+{:04X}", c as u32),
        };
        return Err(format!(
            "names may not contain {shown}: names become HDF5 paths (`run/sensors/<name>`) and file names"
        ));
    }
    Ok(())
}

/// Names of one kind: unique, and looked up with a suggestion.
pub(super) struct Names<'a> {
    kind: &'static str,
    pub(super) index: HashMap<&'a str, usize>,
    order: Vec<&'a str>,
}

impl<'a> Names<'a> {
    fn new(kind: &'static str) -> Self {
        Names {
            kind,
            index: HashMap::new(),
            order: Vec::new(),
        }
    }
}

impl Validator {
    /// The names of one kind in file order; an empty, malformed or
    /// duplicate name is reported (and a duplicate left out).
    pub(super) fn names<'a>(
        &mut self,
        src: &Source,
        kind: &'static str,
        names: impl Iterator<Item = &'a Name>,
    ) -> Names<'a> {
        let mut n = Names::new(kind);
        for name in names {
            let s = name.get_ref().as_str();
            if s.is_empty() {
                self.err(src, &name.span(), format!("{kind} ``"), "the name is empty");
                continue;
            }
            if s.contains('.') || s.contains(char::is_whitespace) {
                self.err(
                    src,
                    &name.span(),
                    format!("{kind} `{s}`"),
                    "names may not contain `.` or spaces (`part.marker` refers to a marker)",
                );
            } else if let Err(why) = check_path_name(s) {
                self.err(src, &name.span(), format!("{kind} `{s}`"), why);
            }
            if n.index.contains_key(s) {
                self.err(
                    src,
                    &name.span(),
                    format!("{kind} `{s}`"),
                    format!("duplicate name: another {kind} is already called `{s}`"),
                );
                continue;
            }
            n.index.insert(s, n.order.len());
            n.order.push(s);
        }
        n
    }

    /// Looks a reference up; reports an unknown name with a suggestion.
    pub(super) fn resolve(
        &mut self,
        src: &Source,
        names: &Names,
        owner: &str,
        role: &str,
        r: &Name,
    ) -> Option<usize> {
        let s = r.get_ref().as_str();
        if let Some(&i) = names.index.get(s) {
            return Some(i);
        }
        let hint = match did_you_mean(s, names.order.iter().copied()) {
            Some(c) => format!("; did you mean `{c}`?"),
            None => String::new(),
        };
        self.err(
            src,
            &r.span(),
            owner.to_string(),
            format!(
                "{role} refers to {} `{s}`, which does not exist{hint}",
                names.kind
            ),
        );
        None
    }

    /// Resolves `"part"` (the part frame) or `"part.marker"`.
    pub(super) fn marker_ref(
        &mut self,
        s: &Scope,
        owner: &str,
        role: &str,
        r: &Name,
    ) -> Option<MarkerRef> {
        let (src, parts) = (s.src, &s.names.parts);
        let text = r.get_ref().as_str();
        let (pname, mname) = match text.split_once('.') {
            Some((p, m)) => (p, Some(m)),
            None => (text, None),
        };
        let Some(&pi) = parts.index.get(pname) else {
            let hint = did_you_mean(pname, parts.order.iter().copied())
                .map(|c| format!("; did you mean `{c}`?"))
                .unwrap_or_default();
            self.err(
                src,
                &r.span(),
                owner.to_string(),
                format!("{role} refers to part `{pname}`, which does not exist{hint}"),
            );
            return None;
        };
        let Some(m) = mname else {
            return Some(MarkerRef {
                part: pi,
                marker: None,
            });
        };
        let markers = &s.file.parts[pi].markers;
        match markers.iter().position(|mk| mk.name.get_ref() == m) {
            Some(mi) => Some(MarkerRef {
                part: pi,
                marker: Some(mi),
            }),
            None => {
                let hint = did_you_mean(m, markers.iter().map(|mk| mk.name.get_ref().as_str()))
                    .map(|c| format!("; did you mean `{pname}.{c}`?"))
                    .unwrap_or_default();
                self.err(
                    src,
                    &r.span(),
                    owner.to_string(),
                    format!("{role} refers to marker `{m}` of part `{pname}`, which has no such marker{hint}"),
                );
                None
            }
        }
    }
}
