//! Continuous-time Lyapunov equation `A^T X + X A + C = 0` by the Bartels-Stewart algorithm.
//!
//! R. H. Bartels and G. W. Stewart, "Solution of the matrix equation AX + XB = C",
//! Comm. ACM 15(9), 1972. With the real Schur form `A = U T U^T` (`T` quasi-upper-triangular,
//! 1 x 1 and 2 x 2 diagonal blocks) the equation becomes `T^T Y + Y T = -U^T C U`, which is
//! solved block by block in O(n^3) operations, each block being a Sylvester equation of size at
//! most 2 x 2 solved by Gaussian elimination with partial pivoting; then `X = U Y U^T`. The
//! equation has a unique solution iff no two eigenvalues of `A` sum to zero.

use nalgebra::DMatrix;
use num_complex::Complex64;

use super::RiccatiError;
use super::dense::{real_schur, schur_eigenvalues};

/// Solves `A^T X + X A + C = 0` for `X`.
///
/// `A` and `C` must be square of the same size and finite; `C` need not be symmetric (if it is,
/// so is `X`, and the symmetric structure halves the work). The solution is unique iff no two
/// eigenvalues of `A` sum to zero; otherwise [`RiccatiError::SingularLyapunov`] names such a pair.
/// For a stable `A` and `C >= 0` the solution is the Gramian-like `X = int_0^inf e^{A^T t} C e^{A t} dt`.
///
/// ```
/// use nalgebra::dmatrix;
/// let a = dmatrix![-1.0, 0.0; 0.0, -2.0];
/// let x = solvers::riccati::lyapunov(&a, &dmatrix![2.0, 0.0; 0.0, 4.0]).unwrap();
/// assert!((x[(0, 0)] - 1.0).abs() < 1e-14 && (x[(1, 1)] - 1.0).abs() < 1e-14);
/// ```
pub fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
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
    let symmetric = (0..n).all(|j| (0..j).all(|i| c[(i, j)] == c[(j, i)]));
    lyapunov_schur(&u, &t, c, symmetric)
}

/// Solves `A^T X + X A + C = 0` given the real Schur form `A = U T U^T`. With `symmetric`, `C`
/// is taken to be symmetric and only its lower triangle drives the result, which is symmetric.
pub(crate) fn lyapunov_schur(
    u: &DMatrix<f64>,
    t: &DMatrix<f64>,
    c: &DMatrix<f64>,
    symmetric: bool,
) -> Result<DMatrix<f64>, RiccatiError> {
    let y = lyapunov_quasi_triangular(t, -(u.transpose() * c * u), symmetric)?;
    let x = u * y * u.transpose();
    Ok(if symmetric {
        (&x + x.transpose()) * 0.5
    } else {
        x
    })
}

/// Solves `T^T Y + Y T = M` for quasi-upper-triangular `T`; `M` is passed in `y` and
/// overwritten block by block with `Y`. With `symmetric`, `M` is taken to be symmetric (its
/// lower triangle drives the result) and so is `Y`.
pub(crate) fn lyapunov_quasi_triangular(
    t: &DMatrix<f64>,
    mut y: DMatrix<f64>,
    symmetric: bool,
) -> Result<DMatrix<f64>, RiccatiError> {
    let n = t.nrows();
    let blocks = diagonal_blocks(t);
    let tnorm = t
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let ts = t.as_slice();
    for (bj, &(j0, q)) in blocks.iter().enumerate() {
        let first_i = if symmetric { bj } else { 0 };
        for &(i0, p) in &blocks[first_i..] {
            // rhs(r, c) = -C~(r, c) - sum_{k<i0} T(k, r) Y(k, c) - sum_{k<j0} Y(r, k) T(k, c)
            let mut rhs = [0.0; 4];
            for b in 0..q {
                let cc = j0 + b;
                for a in 0..p {
                    let r = i0 + a;
                    let mut s = y[(r, cc)];
                    {
                        let tcol = &ts[r * n..r * n + i0];
                        let ycol = &y.as_slice()[cc * n..cc * n + i0];
                        s -= dot(tcol, ycol);
                    }
                    if symmetric {
                        // Y(r, k) = Y(k, r) for the computed part (k < j0).
                        let ycol = &y.as_slice()[r * n..r * n + j0];
                        let tcol = &ts[cc * n..cc * n + j0];
                        s -= dot(ycol, tcol);
                    } else {
                        for k in 0..j0 {
                            s -= y[(r, k)] * ts[cc * n + k];
                        }
                    }
                    rhs[a + p * b] = s;
                }
            }
            // (I_q (x) T_ii^T + T_jj^T (x) I_p) vec Z = vec rhs
            let dim = p * q;
            let mut m = [[0.0; 4]; 4];
            for b in 0..q {
                for a in 0..p {
                    let row = a + p * b;
                    for a2 in 0..p {
                        m[row][a2 + p * b] += t[(i0 + a2, i0 + a)];
                    }
                    for b2 in 0..q {
                        m[row][a + p * b2] += t[(j0 + b2, j0 + b)];
                    }
                }
            }
            let z = solve_small(&mut m, &mut rhs, dim, 8.0 * f64::EPSILON * tnorm).ok_or_else(
                || {
                    let ev = |k0: usize, len: usize| -> Complex64 {
                        schur_eigenvalues(&t.view((k0, k0), (len, len)).into_owned())[len - 1]
                    };
                    RiccatiError::SingularLyapunov {
                        lambda: ev(i0, p),
                        mu: ev(j0, q),
                    }
                },
            )?;
            for b in 0..q {
                for a in 0..p {
                    y[(i0 + a, j0 + b)] = z[a + p * b];
                    if symmetric {
                        y[(j0 + b, i0 + a)] = z[a + p * b];
                    }
                }
            }
        }
    }
    Ok(y)
}

/// The diagonal blocks `(start, size)` of a quasi-upper-triangular matrix.
pub(crate) fn diagonal_blocks(t: &DMatrix<f64>) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)] != 0.0 {
            out.push((k, 2));
            k += 2;
        } else {
            out.push((k, 1));
            k += 1;
        }
    }
    out
}

/// Dot product of two equal-length slices.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves the `dim x dim` system (`dim <= 4`) in place by Gaussian elimination with partial
/// pivoting; `None` when a pivot is below `tiny`.
pub(crate) fn solve_small(
    m: &mut [[f64; 4]; 4],
    rhs: &mut [f64; 4],
    dim: usize,
    tiny: f64,
) -> Option<[f64; 4]> {
    for k in 0..dim {
        let mut piv = k;
        for i in k + 1..dim {
            if m[i][k].abs() > m[piv][k].abs() {
                piv = i;
            }
        }
        if m[piv][k].abs() <= tiny || !m[piv][k].is_finite() {
            return None;
        }
        m.swap(k, piv);
        rhs.swap(k, piv);
        let (top, bottom) = m.split_at_mut(k + 1);
        let pivot_row = &top[k];
        for (i, row) in bottom.iter_mut().enumerate().take(dim - k - 1) {
            let f = row[k] / pivot_row[k];
            for (v, p) in row[k..dim].iter_mut().zip(&pivot_row[k..dim]) {
                *v -= f * p;
            }
            rhs[k + 1 + i] -= f * rhs[k];
        }
    }
    let mut x = [0.0; 4];
    for i in (0..dim).rev() {
        let mut s = rhs[i];
        for j in i + 1..dim {
            s -= m[i][j] * x[j];
        }
        x[i] = s / m[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    fn residual(a: &DMatrix<f64>, c: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
        (a.transpose() * x + x * a + c).norm() / (2.0 * a.norm() * x.norm() + c.norm())
    }

    #[test]
    fn scalar_closed_form() {
        // 2 a x + c = 0
        let x = lyapunov(&dmatrix![-3.0], &dmatrix![1.5]).unwrap();
        assert!((x[(0, 0)] - 0.25).abs() < 1e-15);
    }

    #[test]
    fn complex_pair_and_nonsymmetric_rhs() {
        // A with eigenvalues -1 +- 2i and a real one, non-normal.
        let a = dmatrix![-1.0, 2.0, 5.0; -2.0, -1.0, 0.3; 0.0, 0.0, -0.5];
        let c = dmatrix![1.0, 2.0, 0.0; -1.0, 3.0, 1.0; 0.5, 0.0, 2.0];
        let x = lyapunov(&a, &c).unwrap();
        assert!(residual(&a, &c, &x) < 1e-14, "{}", residual(&a, &c, &x));
        let cs = &c + c.transpose();
        let xs = lyapunov(&a, &cs).unwrap();
        assert!(residual(&a, &cs, &xs) < 1e-14);
        assert!((&xs - xs.transpose()).amax() < 1e-14);
    }

    #[test]
    fn larger_nonnormal_stable_matrix() {
        // A deterministic pseudo-random 40 x 40 matrix shifted to be stable, with many complex
        // pairs; symmetric and general right-hand sides.
        let n = 40;
        let mut state = 12345_u64;
        let mut next = move || {
            state = (1_664_525 * state + 1_013_904_223) % (1 << 32);
            2.0 * state as f64 / 4_294_967_296.0 - 1.0
        };
        let mut a = DMatrix::from_fn(n, n, |_, _| 0.0);
        for v in a.iter_mut() {
            *v = next();
        }
        let a = a - DMatrix::identity(n, n) * 4.0;
        let c = DMatrix::from_fn(n, n, |i, j| ((i * j) % 7) as f64 - 3.0);
        let cs = &c + c.transpose();
        for (rhs, sym) in [(&c, false), (&cs, true)] {
            let x = lyapunov(&a, rhs).unwrap();
            let r = residual(&a, rhs, &x);
            assert!(r < 1e-14, "symmetric {sym}: {r:e}");
        }
    }

    #[test]
    fn singular_equation_is_an_error() {
        // Eigenvalues 1 and -1 sum to zero.
        let a = dmatrix![1.0, 3.0; 0.0, -1.0];
        let e = lyapunov(&a, &DMatrix::identity(2, 2)).unwrap_err();
        assert!(matches!(e, RiccatiError::SingularLyapunov { .. }), "{e}");
    }
}
