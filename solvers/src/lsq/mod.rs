//! Nonlinear least squares.
//!
//! - [`lm`]: a bounded Levenberg-Marquardt driver ([`LevenbergMarquardt`]) over the small trait
//!   [`GaussNewtonModel`]: the model evaluates the cost `f(x) = 1/2 sum_i w_i r_i(x)^2` at a
//!   point and, at the last point evaluated, the gradient `J^T W r` and the Gauss-Newton matrix
//!   `J^T W J`. Box bounds are kept by projection with an active set (a bound whose gradient
//!   pushes outward freezes that coordinate for the step). [`DenseResiduals`] adapts a problem
//!   that returns residuals and a Jacobian ([`ResidualProblem`]).
//! - [`varpro`]: variable projection (Golub-Pereyra, with Kaufman's Jacobian) for separable
//!   problems `r = y - Phi(theta) c`: the linear coefficients `c` are eliminated, so the
//!   Levenberg-Marquardt iteration runs on the few nonlinear parameters `theta` only. The
//!   caller fills the columns of `Phi` and their derivatives ([`SeparableModel`]); the driver
//!   works on their weighted inner products, so one evaluation costs a handful of dot products.
//!
//! - [`newton`]: Newton refinement of a minimum to full precision ([`NewtonRefinement`]), with
//!   the Gauss-Newton matrix plus a fixed correction of the residual curvature
//!   ([`curvature_correction`]), e.g. measured on a decimated copy of the problem.
//!
//! Non-convergence is a [`LmStatus`] in the returned [`LmOutcome`]; bad input (wrong sizes,
//! inverted bounds, a non-finite start) is an [`LsqError`].
//!
//! ```
//! use solvers::lsq::{DenseResiduals, LevenbergMarquardt, LmSettings, ResidualProblem};
//! // Fit y = exp(k t) to exact data with k = -0.7.
//! struct Decay { t: Vec<f64>, y: Vec<f64> }
//! impl ResidualProblem for Decay {
//!     fn n_params(&self) -> usize { 1 }
//!     fn n_residuals(&self) -> usize { self.t.len() }
//!     fn residuals(&self, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool {
//!         for (i, &t) in self.t.iter().enumerate() { r[i] = (x[0] * t).exp() - self.y[i]; }
//!         if let Some(j) = jac {
//!             for (i, &t) in self.t.iter().enumerate() { j[i] = t * (x[0] * t).exp(); }
//!         }
//!         true
//!     }
//! }
//! let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
//! let y = t.iter().map(|&t| (-0.7 * t).exp()).collect();
//! let mut model = DenseResiduals::new(Decay { t, y }, None).unwrap();
//! let lm = LevenbergMarquardt::new(LmSettings::default()).unwrap();
//! let out = lm.minimise(&mut model, &[-0.1], &[f64::NEG_INFINITY], &[0.0]).unwrap();
//! assert!(out.status.is_converged());
//! assert!((out.x[0] + 0.7).abs() < 1e-8);
//! ```

mod lanes;
pub mod lm;
pub mod newton;
pub mod varpro;

pub use lm::{
    DenseResiduals, GaussNewtonModel, LevenbergMarquardt, LmOutcome, LmSettings, LmStatus,
    ResidualProblem,
};
pub use newton::{NewtonRefinement, curvature_correction};
pub use varpro::{Buffers, SeparableData, SeparableModel, VarPro, combine, solve_linear_spd};

/// Errors of the least-squares solvers: bad input, detected before any iteration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LsqError {
    /// A vector or matrix has the wrong length.
    #[error("{what} has length {found}, expected {expected}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A lower bound exceeds its upper bound, or a bound is NaN.
    #[error("bounds of parameter {index} are invalid: [{lower}, {upper}]")]
    Bounds {
        /// Parameter index.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The start point has a non-finite coordinate.
    #[error("start point has a non-finite coordinate at index {index}")]
    NonFiniteStart {
        /// Coordinate index.
        index: usize,
    },
    /// A setting is out of range.
    #[error("invalid setting {name}: {reason}")]
    Setting {
        /// Setting name.
        name: &'static str,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The model could not be evaluated at the start point.
    #[error("the model is not finite at the start point")]
    StartNotFinite,
}
