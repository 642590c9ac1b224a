//! Discrete-time algebraic Riccati equation: structure-preserving doubling, Newton-Hewer
//! refinement, and the accuracy indicator (see the module docs of [`super`]).
//!
//! SDA (E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, C.-S. Wang, "Structure-preserving algorithms for
//! periodic discrete-time algebraic Riccati equations", Int. J. Control 77(8), 2004): with
//! `A_0 = A`, `G_0 = B R^{-1} B^T`, `H_0 = Q` and `W_k = I + G_k H_k`,
//! `A_{k+1} = A_k W_k^{-1} A_k`, `G_{k+1} = G_k + A_k W_k^{-1} G_k A_k^T`,
//! `H_{k+1} = H_k + A_k^T H_k W_k^{-1} A_k`; `H_k` converges quadratically to the stabilising
//! `X` when the closed loop is strictly stable. Only LU solves of `n x n` systems are needed.

use nalgebra::DMatrix;

use super::care::classify_failure_discrete;
use super::dense::{real_schur, schur_eigenvalues, spd_norm2, symmetrise};
use super::error::fmt_complex;
use super::stein::stein_schur;
use super::validate::check_inputs;
use super::{RiccatiError, RiccatiInfo, RiccatiMethod, RiccatiSettings, RiccatiSolution};

/// Solves the discrete-time algebraic Riccati equation
/// `A^T X A - X - A^T X B (R + B^T X B)^{-1} B^T X A + Q = 0` for its stabilising solution and
/// returns the gain `K = (R + B^T X B)^{-1} B^T X A` (`u_k = -K x_k`, closed loop `A - B K`
/// with spectral radius below one).
///
/// Needs `A` `n x n`, `B` `n x m`, `Q = Q^T >= 0`, `R = R^T > 0`, all finite, `(A, B)`
/// stabilisable (discrete time) and no unobservable mode of `(Q, A)` on the unit circle.
/// Errors as for [`super::care`], with the PBH test in its discrete-time form.
///
/// ```
/// use nalgebra::dmatrix;
/// use solvers::riccati::{dare, RiccatiSettings};
/// // Scalar: x = a^2 x - a^2 b^2 x^2 / (r + b^2 x) + q with a = 2, b = q = r = 1:
/// // x^2 - 4 x - 1 = 0, x = 2 + sqrt 5.
/// let s = dare(&dmatrix![2.0], &dmatrix![1.0], &dmatrix![1.0], &dmatrix![1.0],
///              &RiccatiSettings::default()).unwrap();
/// assert!((s.x[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-12);
/// ```
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &RiccatiSettings,
) -> Result<RiccatiSolution, RiccatiError> {
    let p = check_inputs(a, b, q, r, settings)?;
    let n = a.nrows();
    let q = &p.q;
    let g = symmetrise(&(b * p.r_chol.solve(&b.transpose())));
    let fail = |e: RiccatiError| classify_failure_discrete(a, b, settings, e);

    let (x0, iterations) = doubling(a, &g, q, settings).map_err(fail)?;

    let mut it = Iterate::new(x0, a, b, q, &p.r);
    let initial_residual_rel = it.residual_rel;
    let mut refinement_steps = 0;
    let (u, t) = loop {
        let Some(ac) = it.ac.as_ref() else {
            return Err(fail(RiccatiError::NoStabilisingSolution {
                reason: "R + B^T X B is singular for the computed X".into(),
            }));
        };
        let (u, t) = real_schur(ac, "real Schur decomposition of the closed loop A - BK")?;
        if it.residual_rel <= settings.refinement_tolerance
            || refinement_steps >= settings.max_refinement_steps
        {
            break (u, t);
        }
        // Newton (Hewer) in correction form: Ac^T D Ac - D + Res(X) = 0, X <- X + D.
        let Ok(d) = stein_schur(&u, &t, &it.residual) else {
            break (u, t);
        };
        let next = Iterate::new(symmetrise(&(&it.x + d)), a, b, q, &p.r);
        if next.ac.is_some() && next.residual_rel.is_finite() && next.residual_rel < it.residual_rel
        {
            it = next;
            refinement_steps += 1;
        } else {
            break (u, t);
        }
    };

    let closed_loop_eigenvalues = schur_eigenvalues(&t);
    if let Some(worst) = closed_loop_eigenvalues
        .iter()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))
        .filter(|l| !(l.norm() < 1.0))
    {
        return Err(fail(RiccatiError::NoStabilisingSolution {
            reason: format!(
                "the computed closed loop A - BK has the eigenvalue {} (modulus {})",
                fmt_complex(worst),
                worst.norm()
            ),
        }));
    }

    // ||Omega^{-1}||_2 = ||Omega^{-1}(I)||_2 for Omega(Z) = Z - Ac^T Z Ac.
    let ac = it.ac.as_ref().expect("checked in the loop");
    let condition_estimate = match stein_schur(&u, &t, &DMatrix::identity(n, n)) {
        Ok(hl) => {
            let w = spd_norm2(&symmetrise(&hl));
            let xn = it.x.norm();
            let xac = (&it.x * ac).norm();
            if xn > 0.0 {
                w * (q.norm() + 2.0 * a.norm() * xac + g.norm() * xac * xac) / xn
            } else {
                2.0 * w * a.norm() * ac.norm()
            }
        }
        Err(_) => f64::INFINITY,
    };
    let error_estimate = condition_estimate * it.residual_rel.max(f64::EPSILON);
    Ok(RiccatiSolution {
        k: it.k,
        x: it.x,
        closed_loop_eigenvalues,
        residual_rel: it.residual_rel,
        info: RiccatiInfo {
            method: RiccatiMethod::Doubling,
            iterations,
            refinement_steps,
            initial_residual_rel,
            condition_estimate,
            error_estimate,
            ill_conditioned: !(error_estimate <= settings.ill_conditioned_threshold),
        },
    })
}

/// The doubling iteration; returns `H_k` (symmetrised) and the number of iterations.
fn doubling(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    settings: &RiccatiSettings,
) -> Result<(DMatrix<f64>, usize), RiccatiError> {
    let n = a.nrows();
    let (mut ak, mut gk, mut hk) = (a.clone(), g.clone(), q.clone());
    let mut last = f64::INFINITY;
    let singular = || RiccatiError::NoStabilisingSolution {
        reason: "the doubling iteration met a singular matrix I + G_k H_k".into(),
    };
    for k in 1..=settings.max_iterations {
        let w = DMatrix::<f64>::identity(n, n) + &gk * &hk;
        let lu = w.lu();
        // W^{-1} [A_k, G_k]
        let mut rhs = DMatrix::<f64>::zeros(n, 2 * n);
        rhs.columns_mut(0, n).copy_from(&ak);
        rhs.columns_mut(n, n).copy_from(&gk);
        let sol = lu.solve(&rhs).ok_or_else(singular)?;
        let (w_a, w_g) = (sol.columns(0, n), sol.columns(n, n));
        let h_next = symmetrise(&(&hk + ak.transpose() * &hk * w_a));
        let g_next = symmetrise(&(&gk + &ak * w_g * ak.transpose()));
        let a_next = &ak * w_a;
        if h_next
            .iter()
            .chain(g_next.iter())
            .chain(a_next.iter())
            .any(|v| !v.is_finite())
        {
            return Err(singular());
        }
        let change = norm1(&(&h_next - &hk)) / norm1(&h_next).max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        last = change;
        if change <= settings.tolerance {
            return Ok((hk, k));
        }
    }
    Err(RiccatiError::NoConvergence {
        method: "the doubling iteration",
        iterations: settings.max_iterations,
        last_change: last,
    })
}

/// Matrix 1-norm.
fn norm1(m: &DMatrix<f64>) -> f64 {
    m.column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// A candidate `X` with its gain, closed loop and DARE residual (`ac` is `None` when
/// `R + B^T X B` is singular).
struct Iterate {
    x: DMatrix<f64>,
    k: DMatrix<f64>,
    ac: Option<DMatrix<f64>>,
    residual: DMatrix<f64>,
    residual_rel: f64,
}

impl Iterate {
    fn new(
        x: DMatrix<f64>,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> Self {
        let xb = &x * b;
        let xa = &x * a;
        let s = symmetrise(&(r + b.transpose() * &xb));
        let k = s.lu().solve(&(b.transpose() * &xa));
        let Some(k) = k.filter(|k| k.iter().all(|v| v.is_finite())) else {
            let (n, m) = b.shape();
            return Self {
                x,
                k: DMatrix::zeros(m, n),
                ac: None,
                residual: DMatrix::zeros(n, n),
                residual_rel: f64::INFINITY,
            };
        };
        let atxa = a.transpose() * &xa;
        let atxbk = (a.transpose() * xb) * &k;
        let residual = symmetrise(&(&atxa - &x - &atxbk + q));
        let denom = atxa.norm() + x.norm() + atxbk.norm() + q.norm();
        let num = residual.norm();
        let residual_rel = if denom > 0.0 { num / denom } else { num };
        let ac = Some(a - b * &k);
        Self {
            x,
            k,
            ac,
            residual,
            residual_rel,
        }
    }
}
