//! Continuous-time algebraic Riccati equation: sign function of the Hamiltonian, Newton-Kleinman
//! refinement, and the accuracy indicator (see the module docs of [`super`] for the method).

use nalgebra::DMatrix;

use super::dense::{lstsq, real_schur, schur_eigenvalues, spd_norm2, symmetrise};
use super::error::fmt_complex;
use super::lyapunov::lyapunov_schur;
use super::sign::{SignFailure, hamiltonian_sign};
use super::stabilisability::{is_stabilisable, is_stabilisable_discrete};
use super::validate::check_inputs;
use super::{RiccatiError, RiccatiInfo, RiccatiMethod, RiccatiSettings, RiccatiSolution};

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

    let mut it = Iterate::new(symmetrise(&x0), a, b, &g, q, &rinv_bt);
    let initial_residual_rel = it.residual_rel;
    let mut refinement_steps = 0;
    let (u, t) = loop {
        let (u, t) = real_schur(&it.ac, "real Schur decomposition of the closed loop A - BK")?;
        if it.residual_rel <= settings.refinement_tolerance
            || refinement_steps >= settings.max_refinement_steps
        {
            break (u, t);
        }
        // Newton-Kleinman in correction form: Ac^T D + D Ac + Res(X) = 0, X <- X + D.
        let Ok(d) = lyapunov_schur(&u, &t, &it.residual, true) else {
            break (u, t);
        };
        let next = Iterate::new(symmetrise(&(&it.x + d)), a, b, &g, q, &rinv_bt);
        if next.residual_rel.is_finite() && next.residual_rel < it.residual_rel {
            it = next;
            refinement_steps += 1;
        } else {
            break (u, t);
        }
    };

    let closed_loop_eigenvalues = schur_eigenvalues(&t);
    if let Some(worst) = closed_loop_eigenvalues.last().filter(|l| !(l.re < 0.0)) {
        return Err(fail(RiccatiError::NoStabilisingSolution {
            reason: format!(
                "the computed closed loop A - BK has the eigenvalue {}",
                fmt_complex(worst)
            ),
        }));
    }

    // ||Omega^{-1}||_2 = ||Omega^{-1}(I)||_2 for the positive map Omega^{-1}.
    let condition_estimate = match lyapunov_schur(&u, &t, &DMatrix::identity(n, n), true) {
        Ok(hl) => {
            let w = spd_norm2(&hl);
            let xn = it.x.norm();
            if xn > 0.0 {
                w * (q.norm() / xn + 2.0 * a.norm() + g.norm() * xn)
            } else {
                2.0 * w * a.norm()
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
            method: RiccatiMethod::SignFunction,
            iterations,
            refinement_steps,
            initial_residual_rel,
            condition_estimate,
            error_estimate,
            ill_conditioned: !(error_estimate <= settings.ill_conditioned_threshold),
        },
    })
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
    fn new(
        x: DMatrix<f64>,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        g: &DMatrix<f64>,
        q: &DMatrix<f64>,
        rinv_bt: &DMatrix<f64>,
    ) -> Self {
        let k = rinv_bt * &x;
        let ac = a - b * &k;
        let xa = &x * a;
        let xgx = &x * g * &x;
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
