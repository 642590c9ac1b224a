//! Turning `MatrixSpec` values into checked matrices, with located errors.

use nalgebra::DMatrix;
use toml::Spanned;

use super::error::{ProblemError, Source};
use super::spec::MatrixSpec;

/// Most rows and most columns of a matrix in a problem file (states of a `state_space` plant,
/// DoFs of a `mechanical` one, inputs): [`crate::plant::MAX_STATES`], the most states a plant
/// may have (the plant's own limits, inputs included, are checked once it is built). Checked
/// before anything is allocated.
pub const MAX_DIM: usize = crate::plant::MAX_STATES;

/// How a flat list is read where a matrix is expected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flat {
    /// A diagonal (weights).
    Diagonal,
    /// A column vector (an input matrix with one input).
    Column,
    /// A row vector (a gain with one input).
    Row,
}

fn finite_check(src: &Source<'_>, m: &Spanned<MatrixSpec>, key: &str) -> Result<(), ProblemError> {
    let bad = |r: usize, c: usize| {
        Err(src.at(
            m.span(),
            key,
            format!(
                "row {r}, column {c} is not a finite number (NaN or inf): expected finite values"
            ),
        ))
    };
    match m.get_ref() {
        MatrixSpec::Scalar(v) if !v.is_finite() => bad(1, 1),
        MatrixSpec::Flat(v) => match v.iter().position(|x| !x.is_finite()) {
            Some(j) => bad(1, j + 1),
            None => Ok(()),
        },
        MatrixSpec::Rows(rows) => {
            for (i, r) in rows.iter().enumerate() {
                if let Some(j) = r.iter().position(|x| !x.is_finite()) {
                    return bad(i + 1, j + 1);
                }
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Checks that the matrix [`matrix`] would build has at most [`MAX_DIM`] rows and columns.
fn dim_check(
    src: &Source<'_>,
    m: &Spanned<MatrixSpec>,
    key: &str,
    shape: (Option<usize>, Option<usize>),
    flat: Flat,
) -> Result<(), ProblemError> {
    let (r, c) = match m.get_ref() {
        MatrixSpec::Scalar(_) => {
            let n = shape.0.or(shape.1).unwrap_or(1);
            (n, n)
        }
        MatrixSpec::Flat(v) => match flat {
            Flat::Diagonal => (v.len(), v.len()),
            Flat::Column => (v.len(), 1),
            Flat::Row => (1, v.len()),
        },
        MatrixSpec::Rows(rows) => (rows.len(), rows.first().map_or(0, Vec::len)),
    };
    if r <= MAX_DIM && c <= MAX_DIM {
        return Ok(());
    }
    Err(src.at(
        m.span(),
        key,
        format!("is {r}x{c}: at most {MAX_DIM} rows and {MAX_DIM} columns are supported"),
    ))
}

/// Reads a matrix. `shape` is the expected `(rows, cols)` where known (`None` entries are free);
/// `flat` says how a flat list is read; a scalar is `s I` for square expected shapes, else 1x1.
pub fn matrix(
    src: &Source<'_>,
    m: &Spanned<MatrixSpec>,
    key: &str,
    shape: (Option<usize>, Option<usize>),
    flat: Flat,
) -> Result<DMatrix<f64>, ProblemError> {
    finite_check(src, m, key)?;
    dim_check(src, m, key, shape, flat)?;
    let out = match m.get_ref() {
        MatrixSpec::Scalar(s) => match shape {
            (Some(r), Some(c)) if r == c => DMatrix::identity(r, r) * *s,
            (Some(1), _) | (_, Some(1)) | (None, None) => DMatrix::from_element(1, 1, *s),
            (Some(r), Some(c)) => {
                return Err(src.at(
                    m.span(),
                    key,
                    format!("got a scalar, expected a {r}x{c} matrix"),
                ));
            }
            (Some(r), None) | (None, Some(r)) => DMatrix::identity(r, r) * *s,
        },
        MatrixSpec::Flat(v) => {
            if v.is_empty() {
                return Err(src.at(m.span(), key, "is empty: expected at least one value"));
            }
            match flat {
                Flat::Diagonal => DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(v)),
                Flat::Column => DMatrix::from_column_slice(v.len(), 1, v),
                Flat::Row => DMatrix::from_row_slice(1, v.len(), v),
            }
        }
        MatrixSpec::Rows(rows) => {
            if rows.is_empty() || rows[0].is_empty() {
                return Err(src.at(
                    m.span(),
                    key,
                    "is empty: expected at least one row with values",
                ));
            }
            let c = rows[0].len();
            for (i, r) in rows.iter().enumerate() {
                if r.len() != c {
                    return Err(src.at(
                        m.span(),
                        key,
                        format!(
                            "row {} has {} columns, expected {c} (as row 1)",
                            i + 1,
                            r.len()
                        ),
                    ));
                }
            }
            let mut out = DMatrix::zeros(rows.len(), c);
            for (i, r) in rows.iter().enumerate() {
                for (j, v) in r.iter().enumerate() {
                    out[(i, j)] = *v;
                }
            }
            out
        }
    };
    let (er, ec) = shape;
    let (r, c) = out.shape();
    let fits = er.is_none_or(|x| x == r) && ec.is_none_or(|x| x == c);
    if !fits {
        let want = format!(
            "{}x{}",
            er.map(|x| x.to_string()).unwrap_or_else(|| "any".into()),
            ec.map(|x| x.to_string()).unwrap_or_else(|| "any".into())
        );
        let what = match (er, ec) {
            (Some(x), _) if x != r => format!("has {r} rows, expected {x}"),
            (_, Some(x)) => format!("has {c} columns, expected {x}"),
            _ => String::new(),
        };
        return Err(src.at(
            m.span(),
            key,
            format!("{what} (got {r}x{c}, expected {want})"),
        ));
    }
    Ok(out)
}

/// Reads a vector of `n` values (a scalar is repeated).
pub fn vector(
    src: &Source<'_>,
    m: &Spanned<MatrixSpec>,
    key: &str,
    n: usize,
) -> Result<Vec<f64>, ProblemError> {
    finite_check(src, m, key)?;
    match m.get_ref() {
        MatrixSpec::Scalar(s) => Ok(vec![*s; n]),
        MatrixSpec::Flat(v) if v.len() == n => Ok(v.clone()),
        MatrixSpec::Flat(v) => Err(src.at(
            m.span(),
            key,
            format!("has {} values, expected {n}", v.len()),
        )),
        MatrixSpec::Rows(_) => Err(src.at(
            m.span(),
            key,
            format!("expected a number or a list of {n} numbers"),
        )),
    }
}

/// Checks a spanned number is finite and satisfies `ok`.
pub fn number(
    src: &Source<'_>,
    v: &Spanned<f64>,
    key: &str,
    ok: impl Fn(f64) -> bool,
    expected: &str,
) -> Result<f64, ProblemError> {
    let x = *v.get_ref();
    if !x.is_finite() {
        return Err(src.at(
            v.span(),
            key,
            format!("is {x}, expected a finite number {expected}"),
        ));
    }
    if !ok(x) {
        return Err(src.at(v.span(), key, format!("is {x}, expected {expected}")));
    }
    Ok(x)
}

/// Checks a spanned integer against a range.
pub fn count(
    src: &Source<'_>,
    v: &Spanned<i64>,
    key: &str,
    lo: i64,
    hi: i64,
) -> Result<usize, ProblemError> {
    let x = *v.get_ref();
    if x < lo || x > hi {
        return Err(src.at(
            v.span(),
            key,
            format!("is {x}, expected an integer in [{lo}, {hi}]"),
        ));
    }
    Ok(x as usize)
}
