//! Algebraic Riccati equations for LQR design, and the Lyapunov equations they rest on.
//!
//! - [`care`]: continuous time, `A^T X + X A - X B R^{-1} B^T X + Q = 0`, gain `K = R^{-1} B^T X`.
//! - [`dare`]: discrete time, `A^T X A - X - A^T X B (R + B^T X B)^{-1} B^T X A + Q = 0`, gain
//!   `K = (R + B^T X B)^{-1} B^T X A`.
//! - [`lyapunov`] (`A^T X + X A + C = 0`) and [`stein`] (`A^T X A - X + C = 0`): Bartels-Stewart
//!   on a real Schur form.
//! - [`is_stabilisable`] / [`is_stabilisable_discrete`]: the PBH rank test.
//! - [`LyapunovOperator`], [`care_sensitivity`], [`dare_sensitivity`]: derivatives of the
//!   Lyapunov, Stein and Riccati solutions along a parameter of the system (one Schur form for
//!   every parameter).
//!
//! Both Riccati solvers return the stabilising solution `X` (the one that makes `A - B K`
//! stable), the gain, the closed-loop eigenvalues, a relative residual and an accuracy
//! indicator; see [`RiccatiSolution`] and [`RiccatiInfo`].
//!
//! # Methods, and why
//!
//! **CARE: matrix sign function of the Hamiltonian, then Newton refinement.** The stabilising
//! `X` spans the stable invariant subspace `[I; X]` of
//! `H = [[A, -G], [-Q, -A^T]]`, `G = B R^{-1} B^T`. Its projector comes from `S = sign(H)`,
//! computed by Newton's iteration `Z <- (Z / c + c Z^{-1}) / 2` with determinant scaling
//! `c = |det Z|^{1/2n}` (Byers 1987; Higham, *Functions of Matrices*, ch. 5), which needs only
//! LU factorisations (blocked in faer for large `n`) and converges globally and quadratically
//! whenever `H` has no imaginary-axis eigenvalue, i.e. exactly when a stabilising solution can
//! exist. The iterates are kept Hamiltonian. Then `X` solves the overdetermined system
//! `[S12; S22 + I] X = -[S11 + I; S21]` by QR. We prefer this to the Schur method (Laub 1979)
//! because nalgebra's real Schur has no reordering and faer's is private; to the eigenvector
//! method because eigenvectors of a non-normal `H` are ill-conditioned for clustered
//! eigenvalues. Newton-Kleinman steps in correction form (Kleinman 1968; Benner & Byers 1998)
//! then solve `Ac^T D + D Ac = -Res(X)` with [`lyapunov`]'s Bartels-Stewart kernel and set
//! `X <- X + D`, which drives the residual to rounding level in one or two steps; a step is
//! kept only if it lowers the residual.
//!
//! **DARE: structure-preserving doubling (SDA)** (Chu, Fan, Lin, Wang 2004), which needs only
//! LU solves and converges quadratically when the closed loop is strictly stable, followed by
//! the same kind of Newton (Hewer 1971) correction using [`stein`]. SDA is a finite-horizon
//! recursion started at `Q`, so without detectability of `(Q, A)` it converges to the smallest
//! solution; that case is detected (the closed loop is not stable) and repaired by Newton steps
//! from the stabilising gain of the problem with `Q + delta I`.
//!
//! **Accuracy indicator.** With `Ac = A - B K` and `Omega(Z) = Ac^T Z + Z Ac`, the
//! first-order perturbation bound of Kenney & Hewer (SIAM J. Control Optim. 28, 1990) gives the
//! relative condition number estimate
//! `kappa = (||Q|| ||Omega^{-1}|| + 2 ||A|| ||Omega^{-1}|| ||X|| + ||G|| ||Pi||) / ||X||`,
//! `Pi(Z) = Omega^{-1}(X Z X)`, in 2-norms. Both `Omega^{-1}` and `Pi` are positive maps, so
//! their norms are their values at `I` (`||Omega^{-1}|| = ||Omega^{-1}(I)||`): two extra
//! Lyapunov solves on the Schur form already at hand. Then `kappa * max(residual_rel, eps)`
//! estimates the relative error of `X`, and the result is flagged
//! [`RiccatiInfo::ill_conditioned`] when that estimate exceeds
//! [`RiccatiSettings::ill_conditioned_threshold`]. DARE uses the Stein operator
//! `Z -> Z - Ac^T Z Ac` and `Pi(Z) = Omega^{-1}(Ac^T X Z X Ac)` the same way. On the CAREX
//! examples with analytic solutions the estimate stays above the actual error, and it flags
//! examples 8, 13, 14 and 17 at their default parameters (see `tests/riccati.rs`).
//!
//! **Residuals.** The quadratic term is always formed as `(X B) K`, never as `X G X`: when `X`
//! is large the explicit product cancels catastrophically and the residual (and with it Newton
//! refinement) stalls three orders of magnitude above rounding.

mod care;
mod dare;
mod dense;
mod error;
mod lyapunov;
mod schur;
mod sensitivity;
mod sign;
mod stabilisability;
mod stein;
mod validate;

pub use care::care;
pub use dare::dare;
pub use error::RiccatiError;
pub use lyapunov::lyapunov;
pub use sensitivity::{LqrSensitivity, LyapunovOperator, care_sensitivity, dare_sensitivity};
pub use stabilisability::{is_stabilisable, is_stabilisable_discrete};
pub use stein::stein;

use nalgebra::DMatrix;
use num_complex::Complex64;

/// Settings of [`care`] and [`dare`]; the defaults suit well-scaled problems of up to a few
/// hundred states. Call [`RiccatiSettings::validate`] after changing fields (the solvers do).
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiSettings {
    /// Iteration limit of the sign-function (CARE) or doubling (DARE) iteration. Default 100.
    pub max_iterations: usize,
    /// Convergence tolerance of that iteration on the relative change of the iterate in the
    /// 1-norm. Default `1e-12`. The sign iteration, once quadratically convergent, stops at a
    /// change below `sqrt(tolerance)` (its error is then about the square); the doubling
    /// iteration stops at a change below `tolerance`.
    pub tolerance: f64,
    /// Newton refinement stops when the relative residual is at or below this. Default `1e-14`.
    pub refinement_tolerance: f64,
    /// At most this many Newton refinement steps. Default 5 (0 disables refinement).
    pub max_refinement_steps: usize,
    /// Relative error estimate above which the result is flagged ill-conditioned. Default `1e-8`.
    pub ill_conditioned_threshold: f64,
    /// Largest accepted `max |M - M^T| / max |M|` for `Q` and `R`. Default `1e-10`.
    pub symmetry_tolerance: f64,
    /// `Q` may have eigenvalues down to `-definiteness_tolerance * max |eig Q|`; `R` needs its
    /// smallest eigenvalue above `definiteness_tolerance * max eig R`. Default `1e-12`.
    pub definiteness_tolerance: f64,
    /// Tolerance of the PBH test run when the solve fails, see [`is_stabilisable`]. Default `1e-8`.
    pub stabilisability_tolerance: f64,
    /// Accept a symmetric but indefinite `Q` (as in H-infinity problems and CAREX examples 3
    /// and 4): the stabilising solution may still exist, but it need not be `>= 0`.
    /// Default `false`: an indefinite `Q` is [`RiccatiError::QNotPositiveSemidefinite`].
    pub allow_indefinite_q: bool,
}

impl Default for RiccatiSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-12,
            refinement_tolerance: 1e-14,
            max_refinement_steps: 5,
            ill_conditioned_threshold: 1e-8,
            symmetry_tolerance: 1e-10,
            definiteness_tolerance: 1e-12,
            stabilisability_tolerance: 1e-8,
            allow_indefinite_q: false,
        }
    }
}

impl RiccatiSettings {
    /// Checks that every field is in range.
    pub fn validate(&self) -> Result<(), RiccatiError> {
        let bad = |field: &'static str, message: &str| {
            Err(RiccatiError::InvalidSettings {
                field,
                message: message.to_string(),
            })
        };
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1");
        }
        for (field, v) in [
            ("tolerance", self.tolerance),
            ("refinement_tolerance", self.refinement_tolerance),
            ("ill_conditioned_threshold", self.ill_conditioned_threshold),
            ("symmetry_tolerance", self.symmetry_tolerance),
            ("definiteness_tolerance", self.definiteness_tolerance),
            ("stabilisability_tolerance", self.stabilisability_tolerance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, &format!("must be finite and >= 0, got {v}"));
            }
        }
        if self.tolerance >= 1.0 {
            return bad(
                "tolerance",
                &format!("must be below 1, got {}", self.tolerance),
            );
        }
        Ok(())
    }
}

/// Which algorithm produced the solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RiccatiMethod {
    /// Matrix sign function of the Hamiltonian with Newton-Kleinman refinement (CARE).
    SignFunction,
    /// Structure-preserving doubling with Newton-Hewer refinement (DARE).
    Doubling,
}

/// How a solution was obtained and how far to trust it.
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiInfo {
    /// The algorithm.
    pub method: RiccatiMethod,
    /// Iterations of the sign-function or doubling iteration.
    pub iterations: usize,
    /// Newton refinement steps taken (and kept), including, for a DARE whose `(Q, A)` is not
    /// detectable, the Newton steps from the shifted problem's gain (see [`dare`]).
    pub refinement_steps: usize,
    /// Relative residual of the iterate the refinement started from.
    pub initial_residual_rel: f64,
    /// Estimated relative condition number of `X` (see the module docs).
    pub condition_estimate: f64,
    /// Estimated relative error of `X`: `condition_estimate * max(residual_rel, eps)`.
    pub error_estimate: f64,
    /// `error_estimate > settings.ill_conditioned_threshold`: treat `X` and `K` with care.
    pub ill_conditioned: bool,
}

/// The stabilising solution of an algebraic Riccati equation and the optimal gain.
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiSolution {
    /// The stabilising solution (symmetric; positive semidefinite when `Q` is).
    pub x: DMatrix<f64>,
    /// Optimal gain: CARE `K = R^{-1} B^T X`; DARE `K = (R + B^T X B)^{-1} B^T X A`; `u = -K x`.
    pub k: DMatrix<f64>,
    /// Eigenvalues of `A - B K`, sorted by real part, then imaginary part.
    pub closed_loop_eigenvalues: Vec<Complex64>,
    /// Relative residual `||Res(X)||_F / (sum of the Frobenius norms of the terms of Res)`:
    /// CARE `Res = A^T X + X A - X G X + Q` over `||A^T X|| + ||X A|| + ||X G X|| + ||Q||`;
    /// DARE `Res = A^T X A - X - A^T X B K + Q` over
    /// `||A^T X A|| + ||X|| + ||A^T X B K|| + ||Q||`.
    pub residual_rel: f64,
    /// Method, iterations and accuracy indicators.
    pub info: RiccatiInfo,
}
