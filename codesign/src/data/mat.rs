//! MATLAB v5 `.mat` files (MATLAB's `save -v7` and `-v6`, Octave's `-mat7-binary`,
//! `scipy.io.savemat`), read by this module (format: MathWorks, "MAT-File Format", 2023).
//!
//! Why not the `matfile` crate: 0.5 prints to stderr on compressed-data errors, reports errors as
//! a bare nom `ErrorKind` without the variable or offset, and cannot say which variables were
//! skipped; the format is small enough to read here with every error located.
//!
//! Every real numeric array (double, single, integer, logical) becomes channels: a vector
//! (`1 x N` or `N x 1`) or a scalar a channel named like the variable; an `r x c` matrix with
//! `r >= c` one channel per column, `name:1` .. `name:c` (so `data:2` is the second column),
//! and a wide matrix (`r < c`) one channel per row, `name:1` .. `name:r`. Complex arrays give
//! their real part, marked unusable. Cell, struct, char, sparse and object variables, and arrays
//! of more than two dimensions, are skipped and listed in the notes. Compressed variables
//! (`miCOMPRESSED`, zlib) are inflated with `flate2`. v7.3 (HDF5) and v4 files get an error that
//! says to save with `-v7`.

use std::io::Read;

use super::{BadCell, Channel, DataError, Format, Locator, Recording};

const HDF5_MAGIC: &[u8] = b"\x89HDF\r\n\x1a\n";
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;
/// The most bytes one compressed variable may inflate to.
const MAX_INFLATED: u64 = 1 << 31;

/// Whether bytes look like a MATLAB file of any version (or HDF5, as v7.3 is).
pub(crate) fn looks_like_mat(bytes: &[u8]) -> bool {
    bytes.starts_with(b"MATLAB ")
        || bytes.starts_with(HDF5_MAGIC)
        || bytes.get(512..520) == Some(HDF5_MAGIC)
}

/// Why a variable of a MATLAB file cannot be read (the caller adds the variable's position).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub(crate) enum MatError {
    /// The data ends inside a field.
    #[error("truncated{}", wanted.map(|n| format!(" ({n} bytes wanted)")).unwrap_or_default())]
    Truncated {
        /// Bytes wanted, where known.
        wanted: Option<usize>,
    },
    /// A small data element that claims more than 4 bytes.
    #[error("small data element of {0} bytes (at most 4)")]
    SmallElement(usize),
    /// A data element longer than the rest of the file.
    #[error("a data element of {n} bytes runs past the end ({left} left)")]
    PastEnd {
        /// Its declared length.
        n: usize,
        /// Bytes left.
        left: usize,
    },
    /// Numeric data of a type that is no number type.
    #[error("numeric data of type {0} (not a number type)")]
    NumberType(u32),
    /// A required sub-element of an array is missing.
    #[error("{0} missing")]
    Missing(&'static str),
    /// Dimensions whose product overflows.
    #[error("variable '{name}': dimensions {shape} overflow")]
    Overflow {
        /// The variable.
        name: String,
        /// Its dimensions (`r x c`).
        shape: String,
    },
    /// A variable's data that does not fill its dimensions.
    #[error("variable '{name}': {got} values for a {shape} array")]
    Count {
        /// The variable.
        name: String,
        /// Values found.
        got: usize,
        /// Its dimensions.
        shape: String,
    },
    /// An error inside a named variable.
    #[error("variable '{name}': {source}")]
    InVariable {
        /// The variable.
        name: String,
        /// What is wrong.
        source: Box<MatError>,
    },
    /// zlib refused a compressed variable.
    #[error("compressed variable cannot be inflated: {0}")]
    Inflate(String),
    /// A compressed variable past [`MAX_INFLATED`].
    #[error("compressed variable inflates to over 2 GiB")]
    TooLarge,
}

struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    big: bool,
}

impl<'a> Cursor<'a> {
    fn u32(&mut self) -> Result<u32, MatError> {
        let s = self
            .b
            .get(self.pos..self.pos + 4)
            .ok_or(MatError::Truncated { wanted: Some(4) })?;
        self.pos += 4;
        let a = [s[0], s[1], s[2], s[3]];
        Ok(if self.big {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        })
    }

    /// The next element's type and data (small-element form or not), the cursor moved past
    /// its padding.
    fn element(&mut self) -> Result<(u32, &'a [u8]), MatError> {
        let first = self.u32()?;
        if first >> 16 != 0 {
            let (ty, n) = (first & 0xffff, (first >> 16) as usize);
            if n > 4 {
                return Err(MatError::SmallElement(n));
            }
            let d = self
                .b
                .get(self.pos..self.pos + n)
                .ok_or(MatError::Truncated { wanted: None })?;
            self.pos += 4;
            return Ok((ty, d));
        }
        let n = self.u32()? as usize;
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| MatError::PastEnd {
                n,
                left: self.b.len() - self.pos,
            })?;
        let d = &self.b[self.pos..end];
        self.pos = if first == MI_COMPRESSED {
            end
        } else {
            end.div_ceil(8) * 8
        };
        Ok((first, d))
    }
}

fn numbers(ty: u32, d: &[u8], big: bool) -> Result<Vec<f64>, MatError> {
    macro_rules! conv {
        ($t:ty, $n:expr) => {
            d.chunks_exact($n)
                .map(|c| {
                    let a: [u8; $n] = c.try_into().unwrap_or([0; $n]);
                    (if big {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    }) as f64
                })
                .collect()
        };
    }
    Ok(match ty {
        1 => conv!(i8, 1),
        2 => conv!(u8, 1),
        3 => conv!(i16, 2),
        4 => conv!(u16, 2),
        5 => conv!(i32, 4),
        6 => conv!(u32, 4),
        7 => conv!(f32, 4),
        9 => conv!(f64, 8),
        12 => conv!(i64, 8),
        13 => conv!(u64, 8),
        other => return Err(MatError::NumberType(other)),
    })
}

fn class_name(c: u32) -> &'static str {
    match c {
        1 => "cell",
        2 => "struct",
        3 => "object",
        4 => "char",
        5 => "sparse",
        6 => "double",
        7 => "single",
        8..=15 => "integer",
        16 => "function",
        17 => "opaque",
        _ => "unknown class",
    }
}

/// What a top-level variable gave.
enum Var {
    Channels(Vec<Channel>),
    Skipped(String),
}

fn matrix(d: &[u8], big: bool) -> Result<(String, Var), MatError> {
    let mut c = Cursor { b: d, pos: 0, big };
    let (ty, flags) = c.element()?;
    if ty != 6 || flags.len() < 8 {
        return Err(MatError::Missing("array flags"));
    }
    let mut fc = Cursor {
        b: flags,
        pos: 0,
        big,
    };
    let word = fc.u32()?;
    let class = word & 0xff;
    let complex = word & 0x800 != 0;
    let (ty, dims) = c.element()?;
    if ty != 5 || dims.len() < 8 || dims.len() % 4 != 0 {
        return Err(MatError::Missing("dimensions"));
    }
    let mut dc = Cursor {
        b: dims,
        pos: 0,
        big,
    };
    let mut shape = Vec::new();
    for _ in 0..dims.len() / 4 {
        shape.push(dc.u32()? as i32);
    }
    let (ty, name) = c.element()?;
    if ty != 1 && ty != 2 {
        return Err(MatError::Missing("array name"));
    }
    let name = String::from_utf8_lossy(name).into_owned();
    let shape_text = shape
        .iter()
        .map(i32::to_string)
        .collect::<Vec<_>>()
        .join("x");
    if !(6..=15).contains(&class) {
        return Ok((
            name.clone(),
            Var::Skipped(format!("{name} ({}, {shape_text})", class_name(class))),
        ));
    }
    if shape.len() != 2 || shape.iter().any(|&s| s < 0) {
        return Ok((
            name.clone(),
            Var::Skipped(format!("{name} ({shape_text} array)")),
        ));
    }
    let (r, k) = (shape[0] as usize, shape[1] as usize);
    let count = r.checked_mul(k).ok_or_else(|| MatError::Overflow {
        name: name.clone(),
        shape: shape_text.clone(),
    })?;
    let inside = |e: MatError| MatError::InVariable {
        name: name.clone(),
        source: Box::new(e),
    };
    let (ty, real) = c.element().map_err(inside)?;
    let values = numbers(ty, real, big).map_err(inside)?;
    if values.len() != count {
        return Err(MatError::Count {
            name: name.clone(),
            got: values.len(),
            shape: shape_text,
        });
    }
    if count == 0 {
        return Ok((name.clone(), Var::Skipped(format!("{name} (empty)"))));
    }
    let series: Vec<(String, Vec<f64>)> = if r == 1 || k == 1 {
        vec![(name.clone(), values)]
    } else if r >= k {
        (0..k)
            .map(|j| {
                (
                    format!("{name}:{}", j + 1),
                    values[j * r..(j + 1) * r].to_vec(),
                )
            })
            .collect()
    } else {
        (0..r)
            .map(|i| {
                (
                    format!("{name}:{}", i + 1),
                    (0..k).map(|j| values[i + j * r]).collect(),
                )
            })
            .collect()
    };
    let channels = series
        .into_iter()
        .map(|(n, v)| {
            let bad = if complex {
                Some(BadCell {
                    row: 0,
                    problem: "complex values (only real data can be fitted)".into(),
                })
            } else {
                v.iter().position(|x| !x.is_finite()).map(|row| BadCell {
                    row,
                    problem: format!("{} is not finite", v[row]),
                })
            };
            Channel {
                name: n,
                label: None,
                unit: None,
                values: v,
                bad,
            }
        })
        .collect();
    Ok((name, Var::Channels(channels)))
}

fn inflate(d: &[u8]) -> Result<Vec<u8>, MatError> {
    let mut out = Vec::new();
    flate2::read::ZlibDecoder::new(d)
        .take(MAX_INFLATED)
        .read_to_end(&mut out)
        .map_err(|e| MatError::Inflate(e.to_string()))?;
    if out.len() as u64 >= MAX_INFLATED {
        return Err(MatError::TooLarge);
    }
    Ok(out)
}

/// Parses a MATLAB v5 file (see the [module docs](self)).
pub fn parse(source: &str, bytes: &[u8]) -> Result<Recording, DataError> {
    let v73 = bytes.starts_with(b"MATLAB 7.3")
        || bytes.starts_with(HDF5_MAGIC)
        || bytes.get(512..520) == Some(HDF5_MAGIC);
    if v73 {
        return Err(DataError::MatVersion {
            found: "MATLAB v7.3 (HDF5) file".into(),
        });
    }
    if !bytes.starts_with(b"MATLAB ") || bytes.len() < 128 {
        return Err(DataError::MatVersion {
            found: "not a MATLAB v5 file (no 'MATLAB 5.0 MAT-file' header: v4 or another format)"
                .into(),
        });
    }
    let big = match &bytes[126..128] {
        b"IM" => false,
        b"MI" => true,
        other => {
            return Err(DataError::malformed(
                "byte 126",
                format!("endian indicator {other:?}, expected 'IM' or 'MI'"),
            ));
        }
    };
    let mut c = Cursor {
        b: bytes,
        pos: 128,
        big,
    };
    let (mut channels, mut skipped) = (Vec::new(), Vec::new());
    let mut compressed = false;
    let mut index = 0;
    while c.pos + 8 <= bytes.len() {
        let at = c.pos;
        index += 1;
        let (ty, d) = c.element().map_err(|e| {
            DataError::malformed(format!("variable {index} at byte {at}"), e.to_string())
        })?;
        let (inner, inside) = match ty {
            MI_MATRIX => (None, d),
            MI_COMPRESSED => {
                compressed = true;
                let buf = inflate(d).map_err(|e| {
                    DataError::malformed(format!("variable {index} at byte {at}"), e.to_string())
                })?;
                (Some(buf), &[][..])
            }
            other => {
                skipped.push(format!("a data element of type {other} at byte {at}"));
                continue;
            }
        };
        let result = match &inner {
            None => matrix(inside, big),
            Some(buf) => {
                let mut ic = Cursor {
                    b: buf,
                    pos: 0,
                    big,
                };
                match ic.element() {
                    Ok((MI_MATRIX, d)) => matrix(d, big),
                    Ok((other, _)) => Ok((
                        String::new(),
                        Var::Skipped(format!("a compressed element of type {other}")),
                    )),
                    Err(e) => Err(e),
                }
            }
        };
        let where_ = format!(
            "variable {index} at byte {at}{}",
            if inner.is_some() { " (compressed)" } else { "" }
        );
        match result.map_err(|e| DataError::malformed(where_, e.to_string()))? {
            (_, Var::Channels(cs)) => channels.extend(cs),
            (_, Var::Skipped(s)) => skipped.push(s),
        }
    }
    let mut notes = vec![format!(
        "MATLAB v5{}",
        if compressed { ", compressed" } else { "" }
    )];
    if !skipped.is_empty() {
        notes.push(format!("skipped: {}", skipped.join(", ")));
    }
    if channels.is_empty() {
        return Err(DataError::MissingChannel {
            kind: "variable",
            name: "(any numeric)".into(),
            available: if skipped.is_empty() {
                "none".into()
            } else {
                format!("only {}", skipped.join(", "))
            },
        });
    }
    Ok(Recording::new(
        source,
        Format::Mat { compressed },
        channels,
        Locator::Elements,
        notes,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A little-endian v5 file with the given (name, rows, cols, doubles) variables.
    fn mat(vars: &[(&str, u32, u32, &[f64])]) -> Vec<u8> {
        let mut b = b"MATLAB 5.0 MAT-file, test".to_vec();
        b.resize(124, b' ');
        b.extend([0x00, 0x01]);
        b.extend(b"IM");
        for (name, r, k, v) in vars {
            let mut e = Vec::new();
            let put = |e: &mut Vec<u8>, ty: u32, d: &[u8]| {
                e.extend(ty.to_le_bytes());
                e.extend((d.len() as u32).to_le_bytes());
                e.extend(d);
                while !e.len().is_multiple_of(8) {
                    e.push(0);
                }
            };
            put(&mut e, 6, &[6, 0, 0, 0, 0, 0, 0, 0]);
            let dims: Vec<u8> = [*r, *k].iter().flat_map(|x| x.to_le_bytes()).collect();
            put(&mut e, 5, &dims);
            put(&mut e, 1, name.as_bytes());
            let d: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
            put(&mut e, 9, &d);
            b.extend(MI_MATRIX.to_le_bytes());
            b.extend((e.len() as u32).to_le_bytes());
            b.extend(e);
        }
        b
    }

    #[test]
    fn vectors_and_matrix_columns() {
        let b = mat(&[
            ("t", 1, 3, &[0.0, 0.1, 0.2]),
            ("data", 3, 2, &[0.0, 0.1, 0.2, 5.0, 6.0, 7.0]),
            ("wide", 2, 3, &[1.0, 10.0, 2.0, 20.0, 3.0, 30.0]),
        ]);
        let r = parse("x.mat", &b).unwrap();
        let names: Vec<&str> = r.channels().iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            ["t", "data:1", "data:2", "wide:1", "wide:2"],
            "{names:?}"
        );
        assert_eq!(r.values(2).unwrap(), &[5.0, 6.0, 7.0]);
        assert_eq!(r.values(4).unwrap(), &[10.0, 20.0, 30.0]);
        assert_eq!(r.location(0, 2), "variable 't', element 3");
    }

    #[test]
    fn errors() {
        let b = mat(&[("t", 1, 3, &[0.0, 0.1, 0.2])]);
        let e = parse("x.mat", &b[..b.len() - 5]).unwrap_err();
        assert!(e.to_string().contains("variable 1 at byte 128"), "{e}");
        let e = parse("x.mat", b"MATLAB 7.3 MAT-file").unwrap_err();
        assert!(e.to_string().contains("save it with -v7"), "{e}");
        let e = parse("x.mat", b"\x00\x00\x00\x00garbage").unwrap_err();
        assert!(e.to_string().contains("not a MATLAB v5 file"), "{e}");
        let mut bad = mat(&[("t", 1, 3, &[0.0, 0.1, 0.2])]);
        let n = bad.len();
        bad[n - 8..].copy_from_slice(&f64::NAN.to_le_bytes());
        let r = parse("x.mat", &bad).unwrap();
        assert!(
            r.values(0)
                .unwrap_err()
                .to_string()
                .contains("variable 't', element 3")
        );
    }

    #[test]
    fn never_panics_on_garbage() {
        let base = mat(&[("t", 1, 4, &[0.0, 0.1, 0.2, 0.3]), ("q", 4, 1, &[1.0; 4])]);
        let mut x: u64 = 0x2545f4914f6cdd1d;
        for _ in 0..5000 {
            let mut b = base.clone();
            for _ in 0..3 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let i = 128 + (x % (b.len() as u64 - 128)) as usize;
                b[i] = (x >> 40) as u8;
            }
            let _ = parse("x.mat", &b);
        }
    }
}
