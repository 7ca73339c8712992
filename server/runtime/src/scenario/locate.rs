//! Locating a field of a TOML document: [`FieldPath`] (`controllable[2].epsilon_m`) and
//! [`Locator`], which turns a path, a byte offset or a TOML error into a [`Located`] error
//! at file:line:column (shared with timeline files).
//!
//! Owns TOML field location only. Must not know the scenario's schema or rules.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::error::{Error, Located};

/// A path into the TOML document, e.g. `controllable[2].epsilon_m`.
#[derive(Clone, Debug, Default)]
pub(crate) struct FieldPath(Vec<Seg>);

#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

impl FieldPath {
    pub(crate) fn key(&self, k: &str) -> FieldPath {
        let mut p = self.clone();
        p.0.push(Seg::Key(k.to_string()));
        p
    }
    pub(crate) fn index(&self, i: usize) -> FieldPath {
        let mut p = self.clone();
        p.0.push(Seg::Index(i));
        p
    }
    pub(crate) fn root(k: &str) -> FieldPath {
        FieldPath::default().key(k)
    }
    pub(super) fn display(&self) -> String {
        let mut s = String::new();
        for seg in &self.0 {
            match seg {
                Seg::Key(k) => {
                    if !s.is_empty() {
                        s.push('.');
                    }
                    s.push_str(k);
                }
                Seg::Index(i) => s.push_str(&format!("[{i}]")),
            }
        }
        s
    }

    /// Byte offset of the value at this path (or of its deepest existing ancestor).
    fn offset(&self, doc: &Spanned<DeTable<'_>>) -> Option<usize> {
        let mut best = doc.span().start;
        let mut table: Option<&DeTable<'_>> = Some(doc.get_ref());
        let mut array: Option<&[Spanned<DeValue<'_>>]> = None;
        for seg in &self.0 {
            let value = match seg {
                Seg::Key(k) => {
                    table.and_then(|t| t.iter().find(|(key, _)| key.get_ref() == k).map(|(_, v)| v))
                }
                Seg::Index(i) => array.and_then(|a| a.get(*i)),
            };
            let Some(v) = value else { break };
            best = v.span().start;
            table = None;
            array = None;
            match v.get_ref() {
                DeValue::Table(t) => table = Some(t),
                DeValue::Array(a) => array = Some(a),
                _ => {}
            }
        }
        Some(best)
    }
}

/// Collects the context needed to turn a field path into a [`Located`] error.
pub(crate) struct Locator<'a> {
    pub(crate) file: &'a str,
    pub(crate) src: &'a str,
    doc: Option<Spanned<DeTable<'a>>>,
}

impl<'a> Locator<'a> {
    pub(crate) fn new(file: &'a str, src: &'a str) -> Locator<'a> {
        Locator {
            file,
            src,
            doc: DeTable::parse(src).ok(),
        }
    }

    pub(crate) fn err(&self, path: &FieldPath, message: impl Into<String>) -> Error {
        let off = self.doc.as_ref().and_then(|d| path.offset(d));
        Error::File(Located::at(
            self.file,
            self.src,
            off,
            &path.display(),
            message,
        ))
    }

    pub(crate) fn at_offset(
        &self,
        off: usize,
        path: &FieldPath,
        message: impl Into<String>,
    ) -> Error {
        Error::File(Located::at(
            self.file,
            self.src,
            Some(off),
            &path.display(),
            message,
        ))
    }

    /// A serde/TOML error at its span.
    pub(crate) fn toml(&self, e: &toml::de::Error) -> Error {
        let off = e.span().map(|s| s.start);
        Error::File(Located::at(
            self.file,
            self.src,
            off,
            "",
            e.message().trim().to_string(),
        ))
    }
}
