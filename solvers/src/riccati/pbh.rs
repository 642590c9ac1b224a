//! Popov-Belevitch-Hautus stabilisability tests, also used to explain a Riccati failure.
//!
//! `(A, B)` is stabilisable iff `rank [A - lambda I, B] = n` for every eigenvalue `lambda` of
//! `A` that is not asymptotically stable. The rank is decided on the smallest singular value of
//! the complex `n x (n + m)` matrix, relative to `||[A, B]||_F`.

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::RiccatiError;
use super::schur::RealSchur;
use super::validate::{check_finite, check_square};

/// PBH test for continuous time: every eigenvalue of `A` with `Re(lambda) >= -tol max(||A||_F, 1)`
/// must be controllable, `sigma_min([A - lambda I, B]) > tol ||[A, B]||_F`.
///
/// Returns [`RiccatiError::NotStabilisable`] with the offending mode (the one with the smallest
/// relative singular value if there are several), or a shape/finiteness error.
///
/// ```
/// use nalgebra::DMatrix;
/// use solvers::riccati::{is_stabilisable, RiccatiError};
/// // The second state is unstable and not driven by the input.
/// let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 2.0]);
/// let b = DMatrix::from_column_slice(2, 1, &[1.0, 0.0]);
/// assert!(matches!(is_stabilisable(&a, &b, 1e-8), Err(RiccatiError::NotStabilisable { .. })));
/// let b = DMatrix::from_column_slice(2, 1, &[1.0, 1.0]);
/// assert!(is_stabilisable(&a, &b, 1e-8).is_ok());
/// ```
pub fn is_stabilisable(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> Result<(), RiccatiError> {
    match uncontrollable_unstable_mode(a, b, tol, false)? {
        Some(eigenvalue) => Err(RiccatiError::NotStabilisable { eigenvalue }),
        None => Ok(()),
    }
}

/// PBH test for discrete time: every eigenvalue of `A` with `|lambda| >= 1 - tol` must be
/// controllable in the sense of [`is_stabilisable`].
pub fn is_stabilisable_discrete(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    tol: f64,
) -> Result<(), RiccatiError> {
    match uncontrollable_unstable_mode(a, b, tol, true)? {
        Some(eigenvalue) => Err(RiccatiError::NotStabilisable { eigenvalue }),
        None => Ok(()),
    }
}

/// The error for a Riccati solve that produced no stabilising solution: the uncontrollable
/// unstable mode if the PBH test finds one, otherwise `reason`.
pub(crate) fn diagnose(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    tol: f64,
    discrete: bool,
    reason: String,
) -> RiccatiError {
    match uncontrollable_unstable_mode(a, b, tol, discrete) {
        Ok(Some(eigenvalue)) => RiccatiError::NotStabilisable { eigenvalue },
        Ok(None) => RiccatiError::NoStabilisingSolution { reason },
        Err(e) => e,
    }
}

fn uncontrollable_unstable_mode(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    tol: f64,
    discrete: bool,
) -> Result<Option<Complex64>, RiccatiError> {
    let n = check_square(a, "A")?;
    if b.nrows() != n {
        return Err(RiccatiError::DimensionMismatch {
            what: format!(
                "B is {}x{}, expected {n} rows (rows of A)",
                b.nrows(),
                b.ncols()
            ),
        });
    }
    check_finite(b, "B")?;
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(RiccatiError::InvalidSettings {
            what: format!("PBH tolerance must be finite and >= 0, got {tol}"),
        });
    }
    let m = b.ncols();
    let anorm = a.norm();
    let scale = (anorm * anorm + b.norm_squared())
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let eigenvalues = RealSchur::new(a.clone())?.eigenvalues();
    let mut worst: Option<(f64, Complex64)> = None;
    for &lambda in eigenvalues.iter().filter(|l| l.im >= 0.0) {
        let unstable = if discrete {
            lambda.norm() >= 1.0 - tol
        } else {
            lambda.re >= -tol * anorm.max(1.0)
        };
        if !unstable {
            continue;
        }
        let pencil = DMatrix::<Complex64>::from_fn(n, n + m, |i, j| {
            if j < n {
                Complex64::new(a[(i, j)], 0.0)
                    - if i == j {
                        lambda
                    } else {
                        Complex64::new(0.0, 0.0)
                    }
            } else {
                Complex64::new(b[(i, j - n)], 0.0)
            }
        });
        let svd = pencil
            .try_svd(false, false, f64::EPSILON, 100 * (n + m))
            .ok_or(RiccatiError::NoConvergence {
                stage: "PBH singular values",
                iterations: 100 * (n + m),
            })?;
        let smin = svd
            .singular_values
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            / scale;
        if smin <= tol && worst.is_none_or(|(s, _)| smin < s) {
            worst = Some((smin, lambda));
        }
    }
    Ok(worst.map(|(_, l)| l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marginal_uncontrollable_mode_is_found() {
        // Integrator not reached by the input: eigenvalue 0 is not asymptotically stable.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        let err = is_stabilisable(&a, &b, 1e-8).unwrap_err();
        let RiccatiError::NotStabilisable { eigenvalue } = err else {
            panic!("{err:?}")
        };
        assert!(eigenvalue.norm() < 1e-12);
        // In discrete time 0 is stable and the boundary mode -1 is controllable.
        assert!(is_stabilisable_discrete(&a, &b, 1e-8).is_ok());
        let a = DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 3.0]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        assert!(is_stabilisable_discrete(&a, &b, 1e-8).is_ok());
    }

    #[test]
    fn complex_uncontrollable_pair() {
        // Unstable oscillator (0.1 +- 2i) decoupled from the input.
        let a = DMatrix::from_row_slice(3, 3, &[0.1, 2.0, 0.0, -2.0, 0.1, 0.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_column_slice(3, 1, &[0.0, 0.0, 1.0]);
        let RiccatiError::NotStabilisable { eigenvalue } =
            is_stabilisable(&a, &b, 1e-8).unwrap_err()
        else {
            panic!()
        };
        assert!((eigenvalue - Complex64::new(0.1, 2.0)).norm() < 1e-10);
    }
}
