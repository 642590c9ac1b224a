//! Errors in problem files, with the file, line, column and key path.

use std::fmt;
use std::ops::Range;

/// A problem-file error: where (file, line, column), which key, and what was expected.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemError {
    /// File name as given by the user (or `<embedded>`).
    pub file: String,
    /// 1-based line and column, when known.
    pub location: Option<(usize, usize)>,
    /// Dotted key path (`plant.a`, `study[1].parameter.bounds`), when known.
    pub key: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for ProblemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some((l, c)) = self.location {
            write!(f, ":{l}:{c}")?;
        }
        write!(f, ": ")?;
        if let Some(k) = &self.key {
            write!(f, "{k}: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for ProblemError {}

/// Source text with its name, for turning byte spans into locations.
#[derive(Debug, Clone)]
pub struct Source<'a> {
    /// File name for messages.
    pub name: &'a str,
    /// The text.
    pub text: &'a str,
}

impl<'a> Source<'a> {
    /// 1-based (line, column) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before
            .rsplit('\n')
            .next()
            .map(|s| s.chars().count())
            .unwrap_or(0)
            + 1;
        (line, col)
    }

    /// An error at a span.
    pub fn at(
        &self,
        span: Range<usize>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> ProblemError {
        ProblemError {
            file: self.name.to_string(),
            location: Some(self.line_col(span.start)),
            key: Some(key.into()),
            message: message.into(),
        }
    }

    /// An error with a key but no location (a missing key: located at its table if found).
    pub fn key(&self, key: impl Into<String>, message: impl Into<String>) -> ProblemError {
        let key = key.into();
        let location = self.find_table(&key).map(|o| self.line_col(o));
        ProblemError {
            file: self.name.to_string(),
            location,
            key: Some(key),
            message: message.into(),
        }
    }

    /// An error about the whole file.
    pub fn file(&self, message: impl Into<String>) -> ProblemError {
        ProblemError {
            file: self.name.to_string(),
            location: None,
            key: None,
            message: message.into(),
        }
    }

    /// Offset of the `[table]` header that holds `key` (the part before the last dot).
    fn find_table(&self, key: &str) -> Option<usize> {
        let table = key.rsplit_once('.').map(|(t, _)| t).unwrap_or(key);
        let table = table.split('[').next().unwrap_or(table);
        let mut off = 0;
        for line in self.text.split_inclusive('\n') {
            let t = line.trim();
            if t == format!("[{table}]") || t == format!("[[{table}]]") {
                return Some(off);
            }
            off += line.len();
        }
        None
    }

    /// The dotted key path at a byte offset: the enclosing `[table]` / `[[array]]` header (with
    /// the array index) and the key on that line.
    pub fn key_path_at(&self, offset: usize) -> Option<String> {
        let mut table: Option<String> = None;
        let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
        let mut off = 0;
        let mut key_here = None;
        for line in self.text.split_inclusive('\n') {
            let start = off;
            off += line.len();
            let t = line.trim();
            if let Some(name) = t.strip_prefix("[[").and_then(|s| s.split("]]").next()) {
                let name = name.trim().to_string();
                let c = counts.entry(name.clone()).or_insert(0);
                table = Some(format!("{name}[{}]", *c));
                *c += 1;
            } else if let Some(name) = t.strip_prefix('[').and_then(|s| s.split(']').next())
                && !t.starts_with("[[")
            {
                table = Some(name.trim().to_string());
            }
            if offset >= start && offset < off.max(start + 1) {
                if let Some((k, _)) = t.split_once('=') {
                    let k = k.trim().trim_matches('"');
                    if !k.is_empty() && !k.starts_with('[') {
                        key_here = Some(k.to_string());
                    }
                }
                break;
            }
        }
        match (table, key_here) {
            (Some(t), Some(k)) => Some(format!("{t}.{k}")),
            (Some(t), None) => Some(t),
            (None, Some(k)) => Some(k),
            (None, None) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locations_and_key_paths() {
        let text = "name = \"x\"\n[plant]\nkind = \"state_space\"\na = 1\n[[study]]\ndof = \"p\"\n[[study]]\ndof = \"q\"\n";
        let s = Source {
            name: "f.toml",
            text,
        };
        let off = text.find("a = 1").unwrap();
        assert_eq!(s.line_col(off), (4, 1));
        assert_eq!(s.key_path_at(off).as_deref(), Some("plant.a"));
        let off2 = text.rfind("dof").unwrap();
        assert_eq!(s.key_path_at(off2).as_deref(), Some("study[1].dof"));
        assert_eq!(s.key_path_at(0).as_deref(), Some("name"));
    }
}
