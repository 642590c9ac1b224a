//! The Popov-Belevitch-Hautus (PBH) test: `(A, B)` is stabilisable iff
//! `rank [A - lambda I, B] = n` for every eigenvalue `lambda` of `A` that is not asymptotically
//! stable (`Re lambda >= 0` in continuous time, `|lambda| >= 1` in discrete time).

use faer::Mat;
use nalgebra::DMatrix;
use num_complex::Complex64;

use super::RiccatiError;
use super::dense::sort_eigenvalues;
use super::validate::check_pair;

/// PBH test of continuous-time stabilisability of `(A, B)`.
///
/// An eigenvalue `lambda` of `A` counts as not asymptotically stable when
/// `Re lambda >= -tol * max(1, ||A||_F)`, and its mode as uncontrollable when the smallest
/// singular value of `[A - lambda I, B]` is at most `tol * ||[A, B]||_F`. A typical `tol` is
/// `1e-8`. Returns `Ok(())` when stabilisable, [`RiccatiError::NotStabilisable`] with the
/// offending eigenvalue (largest real part first) otherwise, and input errors for bad shapes,
/// non-finite entries or a negative `tol`.
///
/// ```
/// use nalgebra::dmatrix;
/// use solvers::riccati::is_stabilisable;
/// // The second state is unstable and no input reaches it.
/// let a = dmatrix![-1.0, 0.0; 0.0, 1.0];
/// assert!(is_stabilisable(&a, &dmatrix![1.0; 0.0], 1e-8).is_err());
/// assert!(is_stabilisable(&a, &dmatrix![0.0; 1.0], 1e-8).is_ok());
/// ```
pub fn is_stabilisable(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> Result<(), RiccatiError> {
    let anorm = a.norm().max(1.0);
    pbh(a, b, tol, |l| l.re >= -tol * anorm)
}

/// PBH test of discrete-time stabilisability of `(A, B)`: as [`is_stabilisable`], with an
/// eigenvalue counting as not asymptotically stable when `|lambda| >= 1 - tol`.
pub fn is_stabilisable_discrete(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    tol: f64,
) -> Result<(), RiccatiError> {
    pbh(a, b, tol, |l| l.norm() >= 1.0 - tol)
}

/// The PBH test on the eigenvalues that `unstable` selects.
fn pbh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    tol: f64,
    unstable: impl Fn(Complex64) -> bool,
) -> Result<(), RiccatiError> {
    let (n, m) = check_pair(a, b)?;
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(RiccatiError::InvalidSettings {
            field: "tol",
            message: format!("must be finite and >= 0, got {tol}"),
        });
    }
    let fa = Mat::from_fn(n, n, |i, j| a[(i, j)]);
    let mut ev = fa
        .eigenvalues()
        .map_err(|_| RiccatiError::DecompositionFailed {
            what: "eigenvalue decomposition of A",
        })?;
    sort_eigenvalues(&mut ev);
    let scale = (a.norm_squared() + b.norm_squared())
        .sqrt()
        .max(f64::MIN_POSITIVE);
    // Most unstable first; a conjugate pair is tested once.
    for &l in ev.iter().rev().filter(|l| l.im >= 0.0 && unstable(**l)) {
        let pencil = Mat::<Complex64>::from_fn(n, n + m, |i, j| {
            if j < n {
                let d = if i == j { l } else { Complex64::new(0.0, 0.0) };
                Complex64::new(a[(i, j)], 0.0) - d
            } else {
                Complex64::new(b[(i, j - n)], 0.0)
            }
        });
        let sv = pencil
            .singular_values()
            .map_err(|_| RiccatiError::DecompositionFailed {
                what: "SVD of the PBH matrix [A - lambda I, B]",
            })?;
        let smin = sv.get(n - 1).copied().unwrap_or(0.0);
        if smin <= tol * scale {
            return Err(RiccatiError::NotStabilisable { eigenvalue: l });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    #[test]
    fn uncontrollable_complex_pair_is_found() {
        // An unstable oscillator (0.1 +- 2i) decoupled from the input.
        let a = dmatrix![0.1, 2.0, 0.0; -2.0, 0.1, 0.0; 0.0, 0.0, -1.0];
        let b = dmatrix![0.0; 0.0; 1.0];
        match is_stabilisable(&a, &b, 1e-8) {
            Err(RiccatiError::NotStabilisable { eigenvalue }) => {
                assert!(
                    (eigenvalue - Complex64::new(0.1, 2.0)).norm() < 1e-12,
                    "{eigenvalue}"
                )
            }
            other => panic!("{other:?}"),
        }
        // Stable uncontrollable modes are fine.
        let a2 = dmatrix![-0.1, 2.0, 0.0; -2.0, -0.1, 0.0; 0.0, 0.0, 1.0];
        assert!(is_stabilisable(&a2, &b, 1e-8).is_ok());
    }

    #[test]
    fn discrete_test_uses_the_unit_circle() {
        let a = dmatrix![0.5, 0.0; 0.0, 1.5];
        let b = dmatrix![1.0; 0.0];
        assert!(matches!(
            is_stabilisable_discrete(&a, &b, 1e-8),
            Err(RiccatiError::NotStabilisable { .. })
        ));
        // In continuous time both modes are unstable, and the second is uncontrollable.
        assert!(is_stabilisable(&a, &b, 1e-8).is_err());
        assert!(is_stabilisable_discrete(&a, &dmatrix![0.0; 1.0], 1e-8).is_ok());
    }
}
