//! Discrete-time Lyapunov (Stein) equation `A^T X A - X + C = 0` by the Bartels-Stewart
//! approach on a real Schur form (Barraud, "A numerical algorithm to solve A^T X A - X = Q",
//! IEEE Trans. Automat. Control 22(5), 1977).
//!
//! With `A = U T U^T`, the equation becomes `T^T Y T - Y = -U^T C U`. Writing `W = Y T`, block
//! column `j` of the solution follows from the already known columns through
//! `V = Y(:, <j) T(<j, j)`: for each block row `i`,
//! `T_ii^T Y_ij T_jj - Y_ij = -C_ij - T_ii^T V_i - sum_{k<i} T_ki^T (V_k + Y_kj T_jj)`,
//! a Kronecker system of size at most 4. O(n^3) operations overall. The solution is unique iff
//! no product of two eigenvalues of `A` equals one.

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::RiccatiError;
use super::dense::{real_schur, schur_eigenvalues};
use super::lyapunov::{diagonal_blocks, solve_small};

/// Solves the Stein equation `A^T X A - X + C = 0` for `X`.
///
/// `A` and `C` must be square of the same size and finite. The solution is unique iff no two
/// eigenvalues of `A` (the same one twice included) have product one; otherwise
/// [`RiccatiError::SingularStein`] names such a pair. For a Schur-stable `A` (spectral radius
/// below one) it is `X = sum_k (A^T)^k C A^k`.
///
/// ```
/// use nalgebra::dmatrix;
/// // a^2 x - x + c = 0 with a = 0.5, c = 3: x = 4.
/// let x = solvers::riccati::stein(&dmatrix![0.5], &dmatrix![3.0]).unwrap();
/// assert!((x[(0, 0)] - 4.0).abs() < 1e-14);
/// ```
pub fn stein(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(RiccatiError::DimensionMismatch {
            what: format!("A must be square, got {}x{}", a.nrows(), a.ncols()),
        });
    }
    if c.shape() != (n, n) {
        return Err(RiccatiError::DimensionMismatch {
            what: format!("C must be {n}x{n} like A, got {}x{}", c.nrows(), c.ncols()),
        });
    }
    if a.iter().any(|v| !v.is_finite()) {
        return Err(RiccatiError::NonFinite { matrix: "A" });
    }
    if c.iter().any(|v| !v.is_finite()) {
        return Err(RiccatiError::NonFinite { matrix: "C" });
    }
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let (u, t) = real_schur(a, "real Schur decomposition of A")?;
    stein_schur(&u, &t, c)
}

/// Solves `A^T X A - X + C = 0` given the real Schur form `A = U T U^T`.
pub(crate) fn stein_schur(
    u: &DMatrix<f64>,
    t: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<DMatrix<f64>, RiccatiError> {
    let n = t.nrows();
    let ct = u.transpose() * c * u;
    let mut y = DMatrix::<f64>::zeros(n, n);
    let blocks = diagonal_blocks(t);
    let tnorm = t.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(1.0);
    for &(j0, q) in &blocks {
        // V = Y(:, <j) T(<j, j) and W = V + Y(:, j) T_jj as the rows of column block j fill in.
        let mut w = if j0 > 0 {
            y.columns(0, j0) * t.view((0, j0), (j0, q))
        } else {
            DMatrix::zeros(n, q)
        };
        let tjj = t.view((j0, j0), (q, q)).into_owned();
        for &(i0, p) in &blocks {
            let tii = t.view((i0, i0), (p, p));
            // rhs = -C_ij - T_ii^T V_i - sum_{k<i} T_ki^T W_k
            let mut r = -ct.view((i0, j0), (p, q)) - tii.transpose() * w.rows(i0, p);
            if i0 > 0 {
                r -= t.view((0, i0), (i0, p)).transpose() * w.rows(0, i0);
            }
            let mut rhs = [0.0; 4];
            let mut m = [[0.0; 4]; 4];
            for b in 0..q {
                for a in 0..p {
                    let row = a + p * b;
                    rhs[row] = r[(a, b)];
                    for b2 in 0..q {
                        for a2 in 0..p {
                            m[row][a2 + p * b2] = tjj[(b2, b)] * tii[(a2, a)];
                        }
                    }
                    m[row][row] -= 1.0;
                }
            }
            let z = solve_small(&mut m, &mut rhs, p * q, 8.0 * f64::EPSILON * tnorm * tnorm)
                .ok_or_else(|| {
                    let ev = |k0: usize, len: usize| -> Complex64 {
                        schur_eigenvalues(&t.view((k0, k0), (len, len)).into_owned())[len - 1]
                    };
                    RiccatiError::SingularStein {
                        lambda: ev(i0, p),
                        mu: ev(j0, q),
                    }
                })?;
            for b in 0..q {
                for a in 0..p {
                    y[(i0 + a, j0 + b)] = z[a + p * b];
                }
            }
            let yij = y.view((i0, j0), (p, q)).into_owned();
            let mut wi = w.rows_mut(i0, p);
            wi += yij * &tjj;
        }
    }
    Ok(u * y * u.transpose())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    fn residual(a: &DMatrix<f64>, c: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
        (a.transpose() * x * a - x + c).norm() / (a.norm().powi(2) * x.norm() + x.norm() + c.norm())
    }

    #[test]
    fn matches_the_series_for_a_stable_nonnormal_matrix() {
        let a = dmatrix![0.5, 0.4, 2.0; -0.4, 0.5, 0.1; 0.0, 0.0, -0.3];
        let c = dmatrix![1.0, 0.2, 0.0; 0.2, 2.0, 0.5; 0.0, 0.5, 1.0];
        let x = stein(&a, &c).unwrap();
        assert!(residual(&a, &c, &x) < 1e-15, "{}", residual(&a, &c, &x));
        // X = sum_k (A^T)^k C A^k, summed until it has converged.
        let mut series = DMatrix::zeros(3, 3);
        let mut term = c.clone();
        for _ in 0..400 {
            series += &term;
            term = a.transpose() * term * &a;
        }
        assert!((&x - series).amax() < 1e-12 * x.amax());
    }

    #[test]
    fn nonsymmetric_rhs_and_unstable_a() {
        // Unique solution as long as no eigenvalue product is 1 (eigenvalues 2, 0.3, -3).
        let a = dmatrix![2.0, 1.0, 0.0; 0.0, 0.3, 1.0; 0.0, 0.0, -3.0];
        let c = dmatrix![1.0, 2.0, 3.0; 0.0, 1.0, 0.0; -1.0, 0.0, 2.0];
        let x = stein(&a, &c).unwrap();
        assert!(residual(&a, &c, &x) < 1e-15);
    }

    #[test]
    fn reciprocal_eigenvalues_are_singular() {
        let a = dmatrix![2.0, 1.0; 0.0, 0.5];
        assert!(matches!(
            stein(&a, &DMatrix::identity(2, 2)),
            Err(RiccatiError::SingularStein { .. })
        ));
    }
}
