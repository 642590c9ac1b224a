//! Dotted key paths into a TOML document (`plant.pole_mass`, `disturbance[0].initial.theta`):
//! the one home of the keys `[batch] vary` and `[[environment]] set` take.

use toml::{Table, Value};

/// One segment of a key path: `name` or `name[index]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    /// Table key.
    pub key: String,
    /// Array index, if any.
    pub index: Option<usize>,
}

/// Why a dotted key path cannot be parsed or set.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyPathError {
    /// The path is empty.
    #[error("empty key path")]
    Empty,
    /// `name[index` without `]`.
    #[error("{part:?}: expected name[index] with a closing bracket")]
    Unclosed {
        /// The segment.
        part: String,
    },
    /// The index is not a number.
    #[error("{part:?}: the index {index:?} is not a number >= 0")]
    BadIndex {
        /// The segment.
        part: String,
        /// The index text.
        index: String,
    },
    /// A key with other characters.
    #[error("{part:?}: expected a key of letters, digits, '_' or '-'")]
    BadKey {
        /// The segment.
        part: String,
    },
    /// The path goes through a value that is not a table.
    #[error("{at} is not a table in the file")]
    NotTable {
        /// Where.
        at: String,
    },
    /// An index into a value that is not an array.
    #[error("{at} is not an array in the file")]
    NotArray {
        /// Where.
        at: String,
    },
    /// An index past the array's end.
    #[error("{at}[{index}]: the file has {len} element(s) in {at}")]
    NoElement {
        /// Where.
        at: String,
        /// The index.
        index: usize,
        /// The array's length.
        len: usize,
    },
    /// An index into a key the file does not have.
    #[error("the file has no {at}")]
    Missing {
        /// Where.
        at: String,
    },
}

/// Parses a dotted key path such as `disturbance[0].initial.theta`.
pub fn parse_path(path: &str) -> Result<Vec<Segment>, KeyPathError> {
    if path.trim().is_empty() {
        return Err(KeyPathError::Empty);
    }
    path.split('.')
        .map(|part| {
            let (key, index) = match part.split_once('[') {
                None => (part, None),
                Some((k, rest)) => {
                    let digits = rest
                        .strip_suffix(']')
                        .ok_or_else(|| KeyPathError::Unclosed {
                            part: part.to_string(),
                        })?;
                    let i = digits
                        .parse::<usize>()
                        .map_err(|_| KeyPathError::BadIndex {
                            part: part.to_string(),
                            index: digits.to_string(),
                        })?;
                    (k, Some(i))
                }
            };
            let ok = !key.is_empty()
                && key
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !ok {
                return Err(KeyPathError::BadKey {
                    part: part.to_string(),
                });
            }
            Ok(Segment {
                key: key.to_string(),
                index,
            })
        })
        .collect()
}

/// Sets `value` at a dotted key path in a TOML document. Tables on the way are created where
/// missing; array elements must exist. What the key means is checked by validating the result.
pub fn set_path(doc: &mut Table, path: &str, value: Value) -> Result<(), KeyPathError> {
    let segs = parse_path(path)?;
    let (last, init) = segs.split_last().ok_or(KeyPathError::Empty)?;
    let mut table = doc;
    let mut here = String::new();
    for s in init {
        if !here.is_empty() {
            here.push('.');
        }
        here.push_str(&s.key);
        let entry = match s.index {
            None => table
                .entry(s.key.clone())
                .or_insert_with(|| Value::Table(Table::new())),
            Some(i) => {
                let v = element(table, s, &here)?;
                here.push_str(&format!("[{i}]"));
                v
            }
        };
        table = match entry {
            Value::Table(t) => t,
            _ => return Err(KeyPathError::NotTable { at: here }),
        };
    }
    if !here.is_empty() {
        here.push('.');
    }
    here.push_str(&last.key);
    match last.index {
        None => {
            table.insert(last.key.clone(), value);
        }
        Some(_) => *element(table, last, &here)? = value,
    }
    Ok(())
}

/// The array element `table[s.key][s.index]`, which must exist.
fn element<'t>(
    table: &'t mut Table,
    s: &Segment,
    here: &str,
) -> Result<&'t mut Value, KeyPathError> {
    let index = s.index.unwrap_or(0);
    let at = here.to_string();
    match table.get_mut(&s.key) {
        Some(Value::Array(a)) => {
            let len = a.len();
            a.get_mut(index)
                .ok_or(KeyPathError::NoElement { at, index, len })
        }
        Some(_) => Err(KeyPathError::NotArray { at }),
        None => Err(KeyPathError::Missing { at }),
    }
}
