//! Eigenvalues of real square matrices, for stability tests and frequency bands: faer's QR
//! algorithm (blocked Hessenberg reduction, multishift QR) from 40 x 40 on, the capped real Schur
//! form of [`crate::riccati`] (a port of LAPACK's `dlahqr`) below, where call overhead dominates.
//!
//! Both are iteration-capped, so a matrix the QR algorithm cannot reduce (or a non-finite one) is
//! an [`EigenError`], never an endless loop: nalgebra 0.34's `complex_eigenvalues` has no cap.
//! At 300 x 300 faer takes ~40 ms here, nalgebra's unblocked `complex_eigenvalues` ~0.4 s.

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::riccati::dense::{FAER_MIN_DIM, schur_eigenvalues, sort_eigenvalues, to_faer};

/// The eigenvalue iteration failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EigenError {
    /// The matrix is not square.
    #[error("eigenvalues: the matrix is {rows}x{cols}, not square")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// A NaN or infinite entry.
    #[error("eigenvalues: the matrix has a non-finite entry")]
    NonFinite,
    /// The QR iteration did not converge within its cap.
    #[error("eigenvalues: the QR iteration did not converge")]
    NoConvergence,
}

/// Eigenvalues of a real square matrix, sorted by real part, then imaginary part (a complex
/// pair as `re - i im`, `re + i im`).
///
/// ```
/// use nalgebra::dmatrix;
/// // x'' = -x - 0.2 x': eigenvalues -0.1 -+ i sqrt(0.99)
/// let ev = solvers::eigen::eigenvalues(&dmatrix![0.0, 1.0; -1.0, -0.2]).unwrap();
/// assert!((ev[0].re + 0.1).abs() < 1e-14 && (ev[1].im - 0.99f64.sqrt()).abs() < 1e-14);
/// ```
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex64>, EigenError> {
    let (rows, cols) = m.shape();
    if rows != cols {
        return Err(EigenError::NotSquare { rows, cols });
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(EigenError::NonFinite);
    }
    if rows >= FAER_MIN_DIM {
        let mut ev = to_faer(m)
            .eigenvalues()
            .map_err(|_| EigenError::NoConvergence)?;
        if ev.iter().any(|e| !(e.re.is_finite() && e.im.is_finite())) {
            return Err(EigenError::NoConvergence);
        }
        sort_eigenvalues(&mut ev);
        Ok(ev)
    } else {
        let (_, t) =
            crate::riccati::schur::real_schur(m.clone()).map_err(|_| EigenError::NoConvergence)?;
        Ok(schur_eigenvalues(&t))
    }
}

/// The spectral abscissa `max Re(lambda)`: `< 0` for a stable continuous-time matrix
/// (`-inf` for an empty one).
pub fn spectral_abscissa(m: &DMatrix<f64>) -> Result<f64, EigenError> {
    Ok(eigenvalues(m)?
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// The spectral radius `max |lambda|`: `< 1` for a stable discrete-time matrix (0 for an empty
/// one).
pub fn spectral_radius(m: &DMatrix<f64>) -> Result<f64, EigenError> {
    Ok(eigenvalues(m)?.iter().map(|e| e.norm()).fold(0.0, f64::max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    /// A block-diagonal matrix with known eigenvalues, mixed by an orthogonal similarity (a
    /// product of Givens rotations), at any size.
    fn known(n: usize) -> (DMatrix<f64>, Vec<Complex64>) {
        let mut d = DMatrix::zeros(n, n);
        let mut want = Vec::new();
        let mut i = 0;
        while i < n {
            let re = -0.1 - 0.37 * i as f64;
            if i + 1 < n && i % 3 == 0 {
                let im = 0.5 + 0.11 * i as f64;
                d[(i, i)] = re;
                d[(i + 1, i + 1)] = re;
                d[(i, i + 1)] = im;
                d[(i + 1, i)] = -im;
                want.push(Complex64::new(re, -im));
                want.push(Complex64::new(re, im));
                i += 2;
            } else {
                d[(i, i)] = re;
                want.push(Complex64::new(re, 0.0));
                i += 1;
            }
        }
        let mut q = DMatrix::<f64>::identity(n, n);
        for k in 0..n.saturating_sub(1) {
            let (c, s) = (0.3 * k as f64 + 0.2).sin_cos();
            let mut g = DMatrix::<f64>::identity(n, n);
            g[(k, k)] = c;
            g[(k + 1, k + 1)] = c;
            g[(k, k + 1)] = -s;
            g[(k + 1, k)] = s;
            q = &q * g;
        }
        sort_eigenvalues(&mut want);
        (&q * d * q.transpose(), want)
    }

    #[test]
    fn eigenvalues_of_known_spectra_at_small_and_large_sizes() {
        for n in [1, 2, 5, 12, 39, 40, 64, 150] {
            let (m, want) = known(n);
            let got = eigenvalues(&m).unwrap();
            assert_eq!(got.len(), n);
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g - w).norm() < 1e-10 * (1.0 + w.norm()),
                    "n = {n}: {g} vs {w}"
                );
            }
            let sa = spectral_abscissa(&m).unwrap();
            assert!((sa + 0.1).abs() < 1e-10, "n = {n}: {sa}");
            let rho = spectral_radius(&m).unwrap();
            let want_rho = want.iter().map(|e| e.norm()).fold(0.0, f64::max);
            assert!((rho - want_rho).abs() < 1e-9 * want_rho, "n = {n}");
        }
    }

    #[test]
    fn structured_matrices_with_repeated_eigenvalues_converge() {
        // 0.2 I plus a rank-one part: the case nalgebra's Schur gives up on (riccati::schur)
        for n in [10, 45] {
            let m = DMatrix::from_fn(n, n, |i, j| {
                let v = 0.01 * ((i + 1) * (j + 2)) as f64;
                if i == j { 0.2 + v } else { v }
            });
            let ev = eigenvalues(&m).unwrap();
            let ones = ev.iter().filter(|e| (e.re - 0.2).abs() < 1e-10).count();
            assert!(ones >= n - 2, "n = {n}: {ones} of {n} at 0.2");
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(
            eigenvalues(&DMatrix::zeros(2, 3)),
            Err(EigenError::NotSquare { rows: 2, cols: 3 })
        );
        assert_eq!(
            eigenvalues(&dmatrix![1.0, f64::NAN; 0.0, 1.0]),
            Err(EigenError::NonFinite)
        );
        assert_eq!(eigenvalues(&DMatrix::zeros(0, 0)), Ok(vec![]));
        assert_eq!(
            spectral_abscissa(&DMatrix::zeros(0, 0)),
            Ok(f64::NEG_INFINITY)
        );
    }
}
