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
use super::dense::{norm2, real_schur, schur_eigenvalues, sym_norm2, symmetrise};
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
/// Errors as for [`super::care`], with the PBH test in its discrete-time form. When `(Q, A)` is
/// not detectable (e.g. `Q = 0` with an unstable `A`), doubling alone finds a non-stabilising
/// solution; the solver then restarts from the stabilising gain of `Q + delta I`
/// (`delta = sqrt(eps) max(||Q||, ||R|| / ||B||^2)`) and takes Newton steps on the original
/// problem, counted in [`super::RiccatiInfo::refinement_steps`].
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

    let (x0, mut iterations) = doubling(a, &g, q, settings).map_err(fail)?;
    let mut it = Iterate::new(x0, a, b, q, &p.r);
    let mut refinement_steps = 0;
    if !it.is_stabilising()? {
        // Without detectability of (Q, A) the doubling iteration (a finite-horizon Riccati
        // recursion from H_0 = Q) converges to the smallest solution, not the stabilising one.
        // The stabilising solution of the problem with Q + delta I gives a stabilising gain,
        // from which Newton's method converges to the stabilising solution of the original
        // problem (Hewer 1971; Lancaster & Rodman 1995, Thm 13.1.1).
        let scale = q
            .norm()
            .max(p.r.norm() / b.norm_squared().max(f64::MIN_POSITIVE));
        let shifted = q + DMatrix::<f64>::identity(n, n) * (f64::EPSILON.sqrt() * scale);
        let (xs, k) = doubling(a, &g, &shifted, settings).map_err(fail)?;
        iterations += k;
        it = Iterate::new(xs, a, b, q, &p.r);
        while refinement_steps < settings.max_iterations
            && it.residual_rel > settings.refinement_tolerance
        {
            let Some(ac) = it.ac.as_ref() else { break };
            let (u, t) = real_schur(ac, "real Schur decomposition of the closed loop A - BK")?;
            let d = stein_schur(&u, &t, &it.residual).map_err(fail)?;
            let change = d.norm() / it.x.norm().max(f64::MIN_POSITIVE);
            let next = Iterate::new(symmetrise(&(&it.x + d)), a, b, q, &p.r);
            if next.ac.is_none() || !next.residual_rel.is_finite() {
                break;
            }
            it = next;
            refinement_steps += 1;
            if change <= settings.tolerance {
                break;
            }
        }
    }
    let initial_residual_rel = it.residual_rel;
    let newton_steps = refinement_steps;
    let (u, t) = loop {
        let Some(ac) = it.ac.as_ref() else {
            return Err(fail(RiccatiError::NoStabilisingSolution {
                reason: "R + B^T X B is singular for the computed X".into(),
            }));
        };
        let (u, t) = real_schur(ac, "real Schur decomposition of the closed loop A - BK")?;
        if it.residual_rel <= settings.refinement_tolerance
            || refinement_steps - newton_steps >= settings.max_refinement_steps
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
        .filter(|l| l.norm() >= 1.0 || l.norm().is_nan())
    {
        return Err(fail(RiccatiError::NoStabilisingSolution {
            reason: format!(
                "the computed closed loop A - BK has the eigenvalue {} (modulus {})",
                fmt_complex(worst),
                worst.norm()
            ),
        }));
    }

    let ac = it.ac.as_ref().expect("checked in the loop");
    let condition_estimate = condition(a, &g, q, &it.x, ac, &u, &t);
    let error_estimate = condition_estimate * it.residual_rel.max(f64::EPSILON);
    let ill_conditioned =
        error_estimate.is_nan() || error_estimate > settings.ill_conditioned_threshold;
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
            ill_conditioned,
        },
    })
}

/// Estimated relative condition number of the DARE at `X` (first-order perturbation bound):
/// with `Omega(Z) = Z - Ac^T Z Ac` and `Pi(Z) = Omega^{-1}(Ac^T X Z X Ac)` (both inverses
/// positive maps, evaluated at `I` by Stein solves on the Schur form of `Ac`),
/// `kappa = (||Q|| ||Omega^{-1}|| + 2 ||A|| ||Omega^{-1}|| ||X Ac|| + ||G|| ||Pi||) / ||X||`.
fn condition(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
    ac: &DMatrix<f64>,
    u: &DMatrix<f64>,
    t: &DMatrix<f64>,
) -> f64 {
    let n = a.nrows();
    let Ok(h) = stein_schur(u, t, &DMatrix::identity(n, n)) else {
        return f64::INFINITY;
    };
    let xac = x * ac;
    let Ok(p) = stein_schur(u, t, &symmetrise(&(xac.transpose() * &xac))) else {
        return f64::INFINITY;
    };
    let (w, wp, xn) = (
        sym_norm2(&symmetrise(&h)),
        sym_norm2(&symmetrise(&p)),
        sym_norm2(x),
    );
    let numerator = sym_norm2(q) * w + 2.0 * norm2(a) * w * norm2(&xac) + sym_norm2(g) * wp;
    if xn > 0.0 {
        numerator / xn
    } else {
        2.0 * norm2(a) * w * norm2(ac)
    }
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
    /// Whether `A - B K` is Schur stable (spectral radius below one).
    fn is_stabilising(&self) -> Result<bool, RiccatiError> {
        let Some(ac) = self.ac.as_ref() else {
            return Ok(false);
        };
        let (_, t) = real_schur(ac, "real Schur decomposition of the closed loop A - BK")?;
        Ok(schur_eigenvalues(&t).iter().all(|l| l.norm() < 1.0))
    }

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
