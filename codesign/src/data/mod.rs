//! Loading recorded data: a small CSV reader with errors that name the line and column.
//!
//! The format is a header row of column names followed by rows of numbers, comma-separated;
//! whitespace around fields, a UTF-8 byte-order mark, `\r\n` line ends, blank lines and header
//! names in double quotes are accepted. Every cell must be a finite number.
//!
//! ```
//! use codesign::data::Table;
//! let t = Table::parse("t,q\n0.0,1.0\n0.1,0.5\n").unwrap();
//! assert_eq!(t.column("q").unwrap(), &[1.0, 0.5]);
//! assert!(t.column("qdot").is_err());
//! ```

use std::fmt;
use std::path::Path;

/// Why a table cannot be loaded or a column used. Lines are 1-based file lines (the header is
/// line 1).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    /// The file cannot be read.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The file is not text (NUL bytes or invalid UTF-8).
    #[error("not a CSV text file: binary data at byte {offset}")]
    NotText {
        /// Byte offset of the first non-text byte.
        offset: usize,
    },
    /// There is no header row.
    #[error("the file is empty: no header row")]
    Empty,
    /// A header name is empty.
    #[error("line 1: column {index} has an empty name")]
    EmptyName {
        /// 1-based column position.
        index: usize,
    },
    /// A header name appears twice.
    #[error("line 1: column '{name}' appears twice")]
    DuplicateColumn {
        /// The name.
        name: String,
    },
    /// The header is followed by no data.
    #[error("no data rows after the header")]
    NoRows,
    /// A row has the wrong number of fields.
    #[error("line {line}: {found} fields, the header has {expected}")]
    Ragged {
        /// File line.
        line: usize,
        /// Fields in the header.
        expected: usize,
        /// Fields in this row.
        found: usize,
    },
    /// A cell is not a number.
    #[error("line {line}, column '{column}': '{text}' is not a number")]
    BadNumber {
        /// File line.
        line: usize,
        /// Column name.
        column: String,
        /// The cell.
        text: String,
    },
    /// A cell is NaN or infinite.
    #[error("line {line}, column '{column}': '{text}' is not finite")]
    NonFinite {
        /// File line.
        line: usize,
        /// Column name.
        column: String,
        /// The cell.
        text: String,
    },
    /// A requested column is absent.
    #[error("no column '{name}' (columns: {available})")]
    MissingColumn {
        /// The requested name.
        name: String,
        /// The header, comma-separated.
        available: String,
    },
    /// A time column does not strictly increase.
    #[error("line {line}, column '{column}': time {value} does not increase (previous {previous})")]
    TimeNotIncreasing {
        /// File line.
        line: usize,
        /// Column name.
        column: String,
        /// The value.
        value: f64,
        /// The value on the previous data row.
        previous: f64,
    },
}

/// A numeric table read from CSV, stored by column.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    lines: Vec<usize>,
}

fn unquote(s: &str) -> &str {
    let s = s.trim();
    if s.len() >= 2 && s.starts_with('"') && s.ends_with('"') {
        &s[1..s.len() - 1]
    } else {
        s
    }
}

impl Table {
    /// Reads and parses a CSV file.
    pub fn read(path: &Path) -> Result<Table, DataError> {
        let bytes = std::fs::read(path).map_err(|e| DataError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Table::parse_bytes(&bytes)
    }

    /// Parses CSV bytes (rejecting binary data).
    pub fn parse_bytes(bytes: &[u8]) -> Result<Table, DataError> {
        if let Some(offset) = bytes.iter().position(|&b| b == 0) {
            return Err(DataError::NotText { offset });
        }
        let text = std::str::from_utf8(bytes).map_err(|e| DataError::NotText {
            offset: e.valid_up_to(),
        })?;
        Table::parse(text)
    }

    /// Parses CSV text.
    pub fn parse(text: &str) -> Result<Table, DataError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
        let header = loop {
            match lines.next() {
                Some((_, l)) if l.trim().is_empty() => continue,
                Some((n, l)) => break (n, l),
                None => return Err(DataError::Empty),
            }
        };
        let names: Vec<String> = header
            .1
            .split(',')
            .map(|s| unquote(s).to_string())
            .collect();
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(DataError::EmptyName { index: i + 1 });
            }
            if names[..i].contains(n) {
                return Err(DataError::DuplicateColumn { name: n.clone() });
            }
        }
        let k = names.len();
        let mut columns = vec![Vec::new(); k];
        let mut line_numbers = Vec::new();
        for (line, l) in lines {
            if l.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = l.split(',').collect();
            if fields.len() != k {
                return Err(DataError::Ragged {
                    line,
                    expected: k,
                    found: fields.len(),
                });
            }
            for (j, f) in fields.iter().enumerate() {
                let text = f.trim();
                let v: f64 = text.parse().map_err(|_| DataError::BadNumber {
                    line,
                    column: names[j].clone(),
                    text: text.to_string(),
                })?;
                if !v.is_finite() {
                    return Err(DataError::NonFinite {
                        line,
                        column: names[j].clone(),
                        text: text.to_string(),
                    });
                }
                columns[j].push(v);
            }
            line_numbers.push(line);
        }
        if line_numbers.is_empty() {
            return Err(DataError::NoRows);
        }
        Ok(Table {
            names,
            columns,
            lines: line_numbers,
        })
    }

    /// Column names in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.lines.len()
    }

    /// The file line of data row `i` (0-based).
    pub fn line_of(&self, i: usize) -> usize {
        self.lines.get(i).copied().unwrap_or(0)
    }

    /// Whether a column exists.
    pub fn has(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Result<&[f64], DataError> {
        match self.names.iter().position(|n| n == name) {
            Some(j) => Ok(&self.columns[j]),
            None => Err(DataError::MissingColumn {
                name: name.to_string(),
                available: self.names.join(", "),
            }),
        }
    }

    /// A column that must strictly increase (a time column).
    pub fn time_column(&self, name: &str) -> Result<&[f64], DataError> {
        let c = self.column(name)?;
        if let Some(i) = c.windows(2).position(|w| w[1] <= w[0]) {
            return Err(DataError::TimeNotIncreasing {
                line: self.lines[i + 1],
                column: name.to_string(),
                value: c[i + 1],
                previous: c[i],
            });
        }
        Ok(c)
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} rows x {} columns ({})",
            self.rows(),
            self.names.len(),
            self.names.join(", ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_with_quirks() {
        let t = Table::parse("\u{feff}\"t\", q \r\n0, 1\r\n\r\n1e-3,-2.5\n").unwrap();
        assert_eq!(t.names(), &["t".to_string(), "q".to_string()]);
        assert_eq!(t.column("t").unwrap(), &[0.0, 1e-3]);
        assert_eq!(t.rows(), 2);
        assert_eq!(t.line_of(1), 4);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = Table::parse("t,q\n0,1\n1,2,3\n").unwrap_err();
        assert_eq!(
            e,
            DataError::Ragged {
                line: 3,
                expected: 2,
                found: 3
            }
        );
        let e = Table::parse("t,q\n0,1\n1,abc\n").unwrap_err();
        assert!(e.to_string().contains("line 3, column 'q'"), "{e}");
        let e = Table::parse("t,q\n0,NaN\n").unwrap_err();
        assert!(matches!(e, DataError::NonFinite { line: 2, .. }));
        let e = Table::parse("t,q\n0,inf\n").unwrap_err();
        assert!(matches!(e, DataError::NonFinite { .. }));
        assert_eq!(Table::parse("").unwrap_err(), DataError::Empty);
        assert_eq!(Table::parse("t,q\n").unwrap_err(), DataError::NoRows);
        assert!(matches!(
            Table::parse("t,t\n1,2\n").unwrap_err(),
            DataError::DuplicateColumn { .. }
        ));
        assert!(matches!(
            Table::parse("t,,q\n1,2,3\n").unwrap_err(),
            DataError::EmptyName { index: 2 }
        ));
        assert!(matches!(
            Table::parse_bytes(b"t,q\n\x00\x01").unwrap_err(),
            DataError::NotText { offset: 4 }
        ));
        assert!(matches!(
            Table::parse_bytes(b"t,q\n\xff\xfe").unwrap_err(),
            DataError::NotText { .. }
        ));
        let t = Table::parse("t,q\n0,1\n0.1,2\n0.1,3\n").unwrap();
        let e = t.time_column("t").unwrap_err();
        assert!(
            matches!(e, DataError::TimeNotIncreasing { line: 4, .. }),
            "{e}"
        );
        assert!(
            t.column("x")
                .unwrap_err()
                .to_string()
                .contains("no column 'x' (columns: t, q)")
        );
    }
}
