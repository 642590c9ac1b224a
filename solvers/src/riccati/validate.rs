//! Input checks shared by [`super::care`] and [`super::dare`]: shapes, finiteness, symmetry and
//! definiteness of the weights. Everything a user can get wrong is reported here, before work.

use nalgebra::{Cholesky, DMatrix, Dyn};

use super::dense::{max_abs, symmetric_eigenvalues, symmetrise};
use super::{RiccatiError, RiccatiSettings};

/// Validated Riccati data: symmetrised weights and the Cholesky factor of `R`.
pub(crate) struct Prepared {
    /// Symmetrised `Q`.
    pub q: DMatrix<f64>,
    /// Symmetrised `R`.
    pub r: DMatrix<f64>,
    /// Cholesky factor of `R`.
    pub r_chol: Cholesky<f64, Dyn>,
}

/// Checks that `m` has `rows x cols` entries; `name` and `why` build the message.
pub(crate) fn check_shape(
    m: &DMatrix<f64>,
    name: &str,
    rows: usize,
    cols: usize,
    why: &str,
) -> Result<(), RiccatiError> {
    if m.shape() == (rows, cols) {
        Ok(())
    } else {
        Err(RiccatiError::DimensionMismatch {
            what: format!(
                "{name} must be {rows}x{cols} {why}, got {}x{}",
                m.nrows(),
                m.ncols()
            ),
        })
    }
}

/// Checks that `A` is square and non-empty and `B` has as many rows with at least one column.
pub(crate) fn check_pair(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> Result<(usize, usize), RiccatiError> {
    let n = a.nrows();
    if n == 0 || a.ncols() != n {
        return Err(RiccatiError::DimensionMismatch {
            what: format!(
                "A must be square and non-empty, got {}x{}",
                a.nrows(),
                a.ncols()
            ),
        });
    }
    if b.nrows() != n || b.ncols() == 0 {
        return Err(RiccatiError::DimensionMismatch {
            what: format!(
                "B must have {n} rows (like A) and at least one column, got {}x{}",
                b.nrows(),
                b.ncols()
            ),
        });
    }
    check_finite(a, "A")?;
    check_finite(b, "B")?;
    Ok((n, b.ncols()))
}

/// Returns [`RiccatiError::NonFinite`] if `m` has a NaN or infinite entry.
pub(crate) fn check_finite(m: &DMatrix<f64>, matrix: &'static str) -> Result<(), RiccatiError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(RiccatiError::NonFinite { matrix })
    }
}

/// `max |M - M^T| / max |M|` (0 for the zero matrix).
fn asymmetry(m: &DMatrix<f64>) -> f64 {
    let scale = max_abs(m);
    if scale == 0.0 {
        return 0.0;
    }
    let n = m.nrows();
    let mut worst = 0.0_f64;
    for j in 0..n {
        for i in 0..j {
            worst = worst.max((m[(i, j)] - m[(j, i)]).abs());
        }
    }
    worst / scale
}

/// Validates `(A, B, Q, R)` for a CARE or DARE.
pub(crate) fn check_inputs(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &RiccatiSettings,
) -> Result<Prepared, RiccatiError> {
    settings.validate()?;
    let (n, m) = check_pair(a, b)?;
    check_shape(q, "Q", n, n, "(like A)")?;
    check_shape(r, "R", m, m, "(B has that many columns)")?;
    check_finite(q, "Q")?;
    check_finite(r, "R")?;

    let asym = asymmetry(q);
    if asym > settings.symmetry_tolerance {
        return Err(RiccatiError::QNotSymmetric { asymmetry: asym });
    }
    let asym = asymmetry(r);
    if asym > settings.symmetry_tolerance {
        return Err(RiccatiError::RNotSymmetric { asymmetry: asym });
    }
    let q = symmetrise(q);
    let r = symmetrise(r);

    let ev = symmetric_eigenvalues(&q, "symmetric eigenvalue decomposition of Q")?;
    let (lo, hi) = (ev[0], ev[n - 1]);
    if !settings.allow_indefinite_q
        && lo < -settings.definiteness_tolerance * lo.abs().max(hi.abs())
    {
        return Err(RiccatiError::QNotPositiveSemidefinite { min_eigenvalue: lo });
    }
    let ev = symmetric_eigenvalues(&r, "symmetric eigenvalue decomposition of R")?;
    let (lo, hi) = (ev[0], ev[m - 1]);
    if lo <= settings.definiteness_tolerance * hi.abs() || lo <= 0.0 {
        return Err(RiccatiError::RNotPositiveDefinite { min_eigenvalue: lo });
    }
    let r_chol = Cholesky::new(r.clone())
        .ok_or(RiccatiError::RNotPositiveDefinite { min_eigenvalue: lo })?;
    Ok(Prepared { q, r, r_chol })
}
