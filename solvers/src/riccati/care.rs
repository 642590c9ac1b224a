//! Continuous-time algebraic Riccati equation: sign function of the Hamiltonian, Newton-Kleinman
//! refinement, and the accuracy indicator (see the module docs of [`super`] for the method).

use nalgebra::{Cholesky, DMatrix, Dyn};

use super::dense::{
    eigenvalues, lstsq, norm2, real_schur, schur_eigenvalues, sym_norm2, symmetrise,
};
use super::error::fmt_complex;
use super::lyapunov::{lyapunov_quasi_triangular, lyapunov_schur};
use super::sign::{SignFailure, hamiltonian_sign};
use super::stabilisability::{is_stabilisable, is_stabilisable_discrete};
use super::validate::check_inputs;
use super::{RiccatiError, RiccatiInfo, RiccatiMethod, RiccatiSettings, RiccatiSolution};

/// What the Schur decompositions of the closed loop are called in errors.
const SCHUR_WHAT: &str = "real Schur decomposition of the closed loop A - BK";

/// Solves the continuous-time algebraic Riccati equation
/// `A^T X + X A - X B R^{-1} B^T X + Q = 0` for its stabilising solution `X` and returns the LQR
/// gain `K = R^{-1} B^T X` (control law `u = -K x`, closed loop `A - B K`).
///
/// Needs `A` `n x n`, `B` `n x m`, `Q = Q^T >= 0` `n x n`, `R = R^T > 0` `m x m`, all finite;
/// `(A, B)` stabilisable and no unobservable mode of `(Q, A)` on the imaginary axis.
/// Errors: input errors as in [`RiccatiError`]; [`RiccatiError::NotStabilisable`] when the PBH
/// test finds an unstable uncontrollable mode; [`RiccatiError::NoStabilisingSolution`] or
/// [`RiccatiError::NoConvergence`] when the Hamiltonian has (numerically) imaginary-axis
/// eigenvalues. A solution of doubtful accuracy is returned with
/// [`RiccatiInfo::ill_conditioned`] set rather than as an error.
///
/// ```
/// use nalgebra::dmatrix;
/// use solvers::riccati::{care, RiccatiSettings};
/// // Double integrator, Q = I, R = 1: X = [[sqrt 3, 1], [1, sqrt 3]], K = [1, sqrt 3].
/// let a = dmatrix![0.0, 1.0; 0.0, 0.0];
/// let b = dmatrix![0.0; 1.0];
/// let s = care(&a, &b, &dmatrix![1.0, 0.0; 0.0, 1.0], &dmatrix![1.0], &RiccatiSettings::default()).unwrap();
/// assert!((s.k[(0, 0)] - 1.0).abs() < 1e-12 && (s.k[(0, 1)] - 3f64.sqrt()).abs() < 1e-12);
/// ```
#[allow(non_snake_case)]
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    settings: &RiccatiSettings,
) -> Result<RiccatiSolution, RiccatiError> {
    let p = check_inputs(a, b, q, r, settings)?;
    let n = a.nrows();
    let q = &p.q;
    // R^{-1} B^T (m x n) and G = B R^{-1} B^T.
    let rinv_bt = p.r_chol.solve(&b.transpose());
    let g = symmetrise(&(b * &rinv_bt));

    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let fail = |e: RiccatiError| classify_failure(a, b, settings, e);
    let (s, iterations) = match hamiltonian_sign(h, settings.max_iterations, settings.tolerance) {
        Ok(r) => r,
        Err(SignFailure::Singular) => {
            return Err(fail(RiccatiError::NoStabilisingSolution {
                reason: "the Hamiltonian matrix has an eigenvalue on the imaginary axis".into(),
            }));
        }
        Err(SignFailure::NoConvergence {
            iterations,
            last_change,
        }) => {
            return Err(fail(RiccatiError::NoConvergence {
                method: "the matrix sign iteration",
                iterations,
                last_change,
            }));
        }
    };

    // (S + I) [I; X] = 0  =>  [S12; S22 + I] X = -[S11 + I; S21].
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&s.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&s.view((n, n), (n, n)));
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-s.view((0, 0), (n, n))));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-s.view((n, 0), (n, n))));
    for i in 0..n {
        lhs[(n + i, i)] += 1.0;
        rhs[(i, i)] -= 1.0;
    }
    let x0 = lstsq(&lhs, &rhs).ok_or_else(|| {
        fail(RiccatiError::NoStabilisingSolution {
            reason: "the stable invariant subspace of the Hamiltonian is not of the form [I; X]"
                .into(),
        })
    })?;

    let mut it = Iterate::new(symmetrise(&x0), a, b, q, &p.r_chol);
    let initial_residual_rel = it.residual_rel;
    let mut refinement_steps = 0;
    let done = |it: &Iterate, steps: usize| {
        it.residual_rel <= settings.refinement_tolerance || steps >= settings.max_refinement_steps
    };
    // `current`: whether (u, t) is the Schur form of the final closed loop. After a last,
    // accepted step it is that of the previous one, which is all the condition estimate
    // needs; the eigenvalues are then computed afresh.
    let mut schur = real_schur(&it.ac, SCHUR_WHAT)?;
    let ((u, t), current) = loop {
        if done(&it, refinement_steps) {
            break (schur, true);
        }
        // Newton-Kleinman in correction form: Ac^T D + D Ac + Res(X) = 0, X <- X + D.
        let Ok(d) = lyapunov_schur(&schur.0, &schur.1, &it.residual, true) else {
            break (schur, true);
        };
        let next = Iterate::new(symmetrise(&(&it.x + d)), a, b, q, &p.r_chol);
        if !(next.residual_rel.is_finite() && next.residual_rel < it.residual_rel) {
            break (schur, true);
        }
        it = next;
        refinement_steps += 1;
        if done(&it, refinement_steps) {
            break (schur, false);
        }
        schur = real_schur(&it.ac, SCHUR_WHAT)?;
    };

    let closed_loop_eigenvalues = if current {
        schur_eigenvalues(&t)
    } else {
        eigenvalues(&it.ac)?
    };
    if let Some(worst) = closed_loop_eigenvalues
        .last()
        .filter(|l| l.re >= 0.0 || l.re.is_nan())
    {
        return Err(fail(RiccatiError::NoStabilisingSolution {
            reason: format!(
                "the computed closed loop A - BK has the eigenvalue {}",
                fmt_complex(worst)
            ),
        }));
    }

    let condition_estimate = condition(a, &g, q, &it.x, &u, &t);
    let error_estimate = condition_estimate * it.residual_rel.max(f64::EPSILON);
    let ill_conditioned =
        error_estimate.is_nan() || error_estimate > settings.ill_conditioned_threshold;
    Ok(RiccatiSolution {
        k: it.k,
        x: it.x,
        closed_loop_eigenvalues,
        residual_rel: it.residual_rel,
        info: RiccatiInfo {
            method: RiccatiMethod::SignFunction,
            iterations,
            refinement_steps,
            initial_residual_rel,
            condition_estimate,
            error_estimate,
            ill_conditioned,
        },
    })
}

/// Estimated relative condition number of the CARE at `X` (first-order perturbation bound,
/// Kenney & Hewer 1990): with `Omega(Z) = Ac^T Z + Z Ac` and `Pi(Z) = Omega^{-1}(X Z X)`,
/// `kappa = (||Q|| ||Omega^{-1}|| + 2 ||A|| ||Omega^{-1}|| ||X|| + ||G|| ||Pi||) / ||X||`
/// in 2-norms. `Omega^{-1}` and `Pi` are positive maps, so their norms are those of their
/// values at `I`: two Lyapunov solves on the Schur form `Ac = U T U^T`, done in the Schur
/// basis (the 2-norm is invariant, so no back-transformation is needed). The middle term
/// bounds `||A|| ||Theta||`, `Theta(Z) = Omega^{-1}(Z^T X + X Z)`, by `2 ||Omega^{-1}|| ||X||`.
fn condition(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
    u: &DMatrix<f64>,
    t: &DMatrix<f64>,
) -> f64 {
    let n = a.nrows();
    // T^T Y + Y T = -I and T^T Y + Y T = -(U^T X U)^2.
    let Ok(h) = lyapunov_quasi_triangular(t, -DMatrix::<f64>::identity(n, n), true) else {
        return f64::INFINITY;
    };
    let xt = u.transpose() * x * u;
    let Ok(p) = lyapunov_quasi_triangular(t, -(&xt * &xt), true) else {
        return f64::INFINITY;
    };
    let (w, wp, xn) = (sym_norm2(&h), sym_norm2(&p), sym_norm2(x));
    let numerator = sym_norm2(q) * w + 2.0 * norm2(a) * w * xn + sym_norm2(g) * wp;
    if xn > 0.0 {
        numerator / xn
    } else {
        2.0 * norm2(a) * w
    }
}

/// A candidate `X` with its gain, closed loop and residual.
struct Iterate {
    x: DMatrix<f64>,
    k: DMatrix<f64>,
    ac: DMatrix<f64>,
    residual: DMatrix<f64>,
    residual_rel: f64,
}

impl Iterate {
    /// Evaluates `X`. The quadratic term is formed as `(X B) K` with `K = R^{-1} (X B)^T`,
    /// never as `X G X`: when `X` is large and indefinite in sign pattern, the explicit
    /// product cancels catastrophically (seen: a 1e-11 residual floor instead of 1e-14).
    fn new(
        x: DMatrix<f64>,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r_chol: &Cholesky<f64, Dyn>,
    ) -> Self {
        let xb = &x * b;
        let k = r_chol.solve(&xb.transpose());
        let ac = a - b * &k;
        let xa = &x * a;
        let xgx = &xb * &k;
        let residual = symmetrise(&(&xa + xa.transpose() - &xgx + q));
        let denom = 2.0 * xa.norm() + xgx.norm() + q.norm();
        let num = residual.norm();
        let residual_rel = if denom > 0.0 { num / denom } else { num };
        Self {
            x,
            k,
            ac,
            residual,
            residual_rel,
        }
    }
}

/// On a failed solve, reports an unstabilisable pair (the more useful diagnosis) if the PBH
/// test finds one, and `err` otherwise.
pub(crate) fn classify_failure(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    settings: &RiccatiSettings,
    err: RiccatiError,
) -> RiccatiError {
    match is_stabilisable(a, b, settings.stabilisability_tolerance) {
        Err(e @ RiccatiError::NotStabilisable { .. }) => e,
        _ => err,
    }
}

/// As [`classify_failure`], with the discrete-time PBH test.
pub(crate) fn classify_failure_discrete(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    settings: &RiccatiSettings,
    err: RiccatiError,
) -> RiccatiError {
    match is_stabilisable_discrete(a, b, settings.stabilisability_tolerance) {
        Err(e @ RiccatiError::NotStabilisable { .. }) => e,
        _ => err,
    }
}
