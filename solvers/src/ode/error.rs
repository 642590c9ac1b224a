//! The error type of the `ode` module: invalid input, reported before any work starts.

use thiserror::Error;

/// Invalid input to an integrator or a discretisation routine.
///
/// Failure *during* integration (step-count limit, step size underflow, non-finite values) is
/// not an error but an [`OdeStatus`](super::OdeStatus) of the outcome.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OdeError {
    /// A slice or matrix has the wrong length or shape.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument is wrong.
        what: &'static str,
        /// The length (or size) that was expected.
        expected: usize,
        /// The length (or size) that was passed.
        got: usize,
    },
    /// A matrix that must be square is not.
    #[error("{what} must be square, got {rows}x{cols}")]
    NotSquare {
        /// Which argument is wrong.
        what: &'static str,
        /// Rows of the matrix.
        rows: usize,
        /// Columns of the matrix.
        cols: usize,
    },
    /// A settings field is out of its valid range.
    #[error("invalid setting {name} = {value}: {reason}")]
    InvalidSetting {
        /// The name of the field.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// A time grid (output times or breakpoints) is not sorted, or starts before `t0`.
    #[error("{what} is not sorted non-decreasingly from t0 (index {index})")]
    UnsortedGrid {
        /// Which grid.
        what: &'static str,
        /// The first index that breaks the order.
        index: usize,
    },
    /// An input contains NaN or an infinity.
    #[error("non-finite value in {what}")]
    NonFiniteInput {
        /// Which argument.
        what: &'static str,
    },
    /// The system has dimension zero.
    #[error("the system dimension must be at least 1")]
    ZeroDimension,
    /// A linear solve inside the matrix exponential failed (the Pade denominator is singular,
    /// which only happens for non-finite or absurdly scaled input).
    #[error("singular Pade denominator in the matrix exponential")]
    SingularPade,
}
