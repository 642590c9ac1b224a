//! Dense kernels shared by the Riccati solvers: LU inversion with `log |det|`, least squares,
//! symmetric eigenvalues, real Schur forms (via [`super::schur`]) and conversions between nalgebra and faer.
//!
//! Small matrices (the paper's 4-state plant gives an 8 x 8 Hamiltonian) stay in nalgebra or a
//! plain in-place LU, where call overhead dominates; from [`FAER_MIN_DIM`] on, the blocked,
//! vectorised factorisations of faer pay for the copies.

use faer::linalg::solvers::{DenseSolveCore, SolveLstsqCore};
use faer::{Mat, Side};
use nalgebra::DMatrix;
use num_complex::Complex64;

use super::RiccatiError;

/// Dimension from which the faer factorisations are used instead of the small kernels.
pub(crate) const FAER_MIN_DIM: usize = 40;

/// Copies a nalgebra matrix into a faer matrix.
pub(crate) fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Copies a faer matrix view into a nalgebra matrix.
pub(crate) fn from_faer(m: faer::MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Inverse of a square matrix and `log |det|`; `None` when the matrix is singular to working
/// precision (a zero pivot or a non-finite result).
pub(crate) fn inverse_logdet(m: &DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
    let n = m.nrows();
    if n >= FAER_MIN_DIM {
        let lu = to_faer(m).partial_piv_lu();
        let u = lu.U();
        let mut logdet = 0.0;
        for i in 0..n {
            let p = u[(i, i)].abs();
            if p == 0.0 || !p.is_finite() {
                return None;
            }
            logdet += p.ln();
        }
        let inv = from_faer(lu.inverse().as_ref());
        inv.iter().all(|v| v.is_finite()).then_some((inv, logdet))
    } else {
        small_inverse_logdet(m.clone())
    }
}

/// In-place LU with partial pivoting followed by the inverse; for small matrices, on
/// column-major slices (no bounds checks in the inner loops).
fn small_inverse_logdet(m: DMatrix<f64>) -> Option<(DMatrix<f64>, f64)> {
    let n = m.nrows();
    let mut lu = m;
    let a = lu.as_mut_slice();
    let mut perm: Vec<usize> = (0..n).collect();
    // log |det| as a scaled running product, one `ln` at the end.
    let (mut prod, mut log_extra) = (1.0_f64, 0.0_f64);
    for k in 0..n {
        let col_k = &a[k * n..(k + 1) * n];
        let (mut piv, mut best) = (k, col_k[k].abs());
        for (i, v) in col_k.iter().enumerate().skip(k + 1) {
            if v.abs() > best {
                piv = i;
                best = v.abs();
            }
        }
        if best == 0.0 || !best.is_finite() {
            return None;
        }
        prod *= best;
        if !(1e-100..=1e100).contains(&prod) {
            log_extra += prod.ln();
            prod = 1.0;
        }
        if piv != k {
            for j in 0..n {
                a.swap(j * n + k, j * n + piv);
            }
            perm.swap(k, piv);
        }
        let d = a[k * n + k];
        for v in &mut a[k * n + k + 1..(k + 1) * n] {
            *v /= d;
        }
        let (left, right) = a.split_at_mut((k + 1) * n);
        let lcol = &left[k * n + k + 1..(k + 1) * n];
        for col in right.chunks_exact_mut(n) {
            let ukj = col[k];
            if ukj != 0.0 {
                for (c, l) in col[k + 1..].iter_mut().zip(lcol) {
                    *c -= l * ukj;
                }
            }
        }
    }
    let logdet = log_extra + prod.ln();
    // P A = L U, so column perm[c] of A^{-1} is U^{-1} L^{-1} e_c.
    let mut out = DMatrix::<f64>::zeros(n, n);
    let mut x = vec![0.0; n];
    // Reciprocal pivots: one division each instead of one per solve (they dominate at n = 8).
    let inv_diag: Vec<f64> = (0..n).map(|k| 1.0 / a[k * n + k]).collect();
    for (c, &p) in perm.iter().enumerate() {
        x.iter_mut().for_each(|v| *v = 0.0);
        x[c] = 1.0;
        // Forward substitution with unit L, column-oriented (x[..c] stays zero).
        for k in c..n {
            let xk = x[k];
            if xk != 0.0 {
                for (xi, l) in x[k + 1..].iter_mut().zip(&a[k * n + k + 1..(k + 1) * n]) {
                    *xi -= l * xk;
                }
            }
        }
        // Back substitution with U, column-oriented.
        for k in (0..n).rev() {
            let xk = x[k] * inv_diag[k];
            x[k] = xk;
            if xk != 0.0 {
                for (xi, u) in x[..k].iter_mut().zip(&a[k * n..k * n + k]) {
                    *xi -= u * xk;
                }
            }
        }
        out.column_mut(p).copy_from_slice(&x);
    }
    out.iter().all(|v| v.is_finite()).then_some((out, logdet))
}

/// Least-squares solution of the overdetermined system `m x = rhs` (full column rank assumed);
/// `None` when the triangular factor is singular.
pub(crate) fn lstsq(m: &DMatrix<f64>, rhs: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let cols = m.ncols();
    let x = if cols >= FAER_MIN_DIM {
        let qr = to_faer(m).qr();
        let mut b = to_faer(rhs);
        qr.solve_lstsq_in_place_with_conj(faer::Conj::No, b.as_mut());
        from_faer(b.as_ref().subrows(0, cols))
    } else {
        let qr = m.clone().qr();
        let qtb = qr.q().transpose() * rhs;
        let r = qr.r();
        r.solve_upper_triangular(&qtb.rows(0, cols).into_owned())?
    };
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Eigenvalues of a symmetric matrix in increasing order.
pub(crate) fn symmetric_eigenvalues(
    m: &DMatrix<f64>,
    what: &'static str,
) -> Result<Vec<f64>, RiccatiError> {
    let n = m.nrows();
    let mut ev = if n >= FAER_MIN_DIM {
        to_faer(m)
            .self_adjoint_eigenvalues(Side::Lower)
            .map_err(|_| RiccatiError::DecompositionFailed { what })?
    } else {
        nalgebra::SymmetricEigen::try_new(m.clone(), f64::EPSILON, 100 * n.max(10))
            .ok_or(RiccatiError::DecompositionFailed { what })?
            .eigenvalues
            .iter()
            .copied()
            .collect()
    };
    ev.sort_by(f64::total_cmp);
    Ok(ev)
}

/// Real Schur form `m = U T U^T` with standardised 2 x 2 blocks (our `dlahqr` port, capped; see
/// [`super::schur`]); nalgebra's `Schur::try_new` gives up on matrices with many equal
/// eigenvalues.
pub(crate) fn real_schur(
    m: &DMatrix<f64>,
    what: &'static str,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RiccatiError> {
    super::schur::real_schur(m.clone()).map_err(|_| RiccatiError::DecompositionFailed { what })
}

/// Eigenvalues of a quasi-upper-triangular real Schur factor, sorted by (re, im).
pub(crate) fn schur_eigenvalues(t: &DMatrix<f64>) -> Vec<Complex64> {
    let n = t.nrows();
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    while k < n {
        if k + 1 < n && t[(k + 1, k)] != 0.0 {
            let (a, b, c, d) = (t[(k, k)], t[(k, k + 1)], t[(k + 1, k)], t[(k + 1, k + 1)]);
            let mean = 0.5 * (a + d);
            let disc = 0.25 * (a - d) * (a - d) + b * c;
            if disc < 0.0 {
                let im = (-disc).sqrt();
                out.push(Complex64::new(mean, -im));
                out.push(Complex64::new(mean, im));
            } else {
                let s = disc.sqrt();
                out.push(Complex64::new(mean - s, 0.0));
                out.push(Complex64::new(mean + s, 0.0));
            }
            k += 2;
        } else {
            out.push(Complex64::new(t[(k, k)], 0.0));
            k += 1;
        }
    }
    sort_eigenvalues(&mut out);
    out
}

/// Eigenvalues of a square matrix sorted by (re, im) ([`crate::eigen::eigenvalues`]).
pub(crate) fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<Complex64>, RiccatiError> {
    crate::eigen::eigenvalues(m).map_err(|_| RiccatiError::DecompositionFailed {
        what: "eigenvalues of A - BK",
    })
}

/// Sorts eigenvalues by real part, then imaginary part.
pub(crate) fn sort_eigenvalues(v: &mut [Complex64]) {
    v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
}

/// Largest absolute entry.
pub(crate) fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()))
}

/// `(m + m^T) / 2`.
pub(crate) fn symmetrise(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Spectral norm of a symmetric matrix (largest |eigenvalue|) by power iteration: a lower
/// bound, stopped at 1e-4 relative change or 30 steps, which is plenty for an indicator.
pub(crate) fn sym_norm2(m: &DMatrix<f64>) -> f64 {
    power_norm(m.nrows(), |v, w| w.gemv(1.0, m, v, 0.0))
}

/// Spectral norm of a general matrix by power iteration on `M^T M` (as [`sym_norm2`]).
pub(crate) fn norm2(m: &DMatrix<f64>) -> f64 {
    let mut tmp = nalgebra::DVector::<f64>::zeros(m.nrows());
    power_norm(m.ncols(), |v, w| {
        tmp.gemv(1.0, m, v, 0.0);
        w.gemv_tr(1.0, m, &tmp, 0.0);
    })
    .sqrt()
}

/// Power iteration with the operator `apply(v, w): w = Op v`; returns the dominant |eigenvalue|.
fn power_norm(
    n: usize,
    mut apply: impl FnMut(&nalgebra::DVector<f64>, &mut nalgebra::DVector<f64>),
) -> f64 {
    if n == 0 {
        return 0.0;
    }
    // A fixed, slightly uneven start vector, so that symmetry does not hide the top direction.
    let mut v = nalgebra::DVector::<f64>::from_fn(n, |i, _| 1.0 + 0.01 * ((i * 7919 % 101) as f64));
    v /= v.norm();
    let mut w = nalgebra::DVector::<f64>::zeros(n);
    let mut lambda = 0.0;
    for _ in 0..30 {
        apply(&v, &mut w);
        let nw = w.norm();
        if nw == 0.0 || !nw.is_finite() {
            return nw;
        }
        let previous = lambda;
        lambda = nw;
        v.copy_from(&w);
        v /= nw;
        if (lambda - previous).abs() <= 1e-4 * lambda {
            break;
        }
    }
    lambda
}
