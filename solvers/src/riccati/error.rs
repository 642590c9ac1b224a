//! The error type of the Riccati and Lyapunov solvers.

use num_complex::Complex64;

/// Why a Riccati or Lyapunov equation could not be solved.
///
/// Input errors (shapes, non-finite entries, symmetry and definiteness of the weights) are
/// detected before any work; the others describe a problem that has no stabilising solution or
/// on which the iteration failed. Every message is a one-line sentence naming what to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// A matrix has the wrong shape; `what` names the matrix and the expected and actual shapes.
    #[error("dimension mismatch: {what}")]
    DimensionMismatch {
        /// Which matrix, and its expected and actual shape.
        what: String,
    },
    /// A matrix has a NaN or infinite entry.
    #[error("{matrix} has a NaN or infinite entry")]
    NonFinite {
        /// Which matrix (`"A"`, `"B"`, `"Q"`, `"R"`, `"C"`).
        matrix: &'static str,
    },
    /// `Q` is not symmetric.
    #[error(
        "Q is not symmetric (largest |Q - Q^T| entry relative to the largest |Q| entry: {asymmetry:e})"
    )]
    QNotSymmetric {
        /// `max |Q - Q^T| / max |Q|`.
        asymmetry: f64,
    },
    /// `R` is not symmetric.
    #[error(
        "R is not symmetric (largest |R - R^T| entry relative to the largest |R| entry: {asymmetry:e})"
    )]
    RNotSymmetric {
        /// `max |R - R^T| / max |R|`.
        asymmetry: f64,
    },
    /// `Q` has a negative eigenvalue beyond the tolerance.
    #[error("Q is not positive semidefinite (smallest eigenvalue {min_eigenvalue:e})")]
    QNotPositiveSemidefinite {
        /// The smallest eigenvalue of the symmetric part of `Q`.
        min_eigenvalue: f64,
    },
    /// `R` is not (numerically) positive definite.
    #[error("R is not positive definite (smallest eigenvalue {min_eigenvalue:e})")]
    RNotPositiveDefinite {
        /// The smallest eigenvalue of the symmetric part of `R`.
        min_eigenvalue: f64,
    },
    /// `(A, B)` has an unstable mode that the input cannot move (PBH test).
    #[error(
        "(A, B) is not stabilisable: the mode at {} is unstable and uncontrollable",
        fmt_complex(eigenvalue)
    )]
    NotStabilisable {
        /// The uncontrollable, not asymptotically stable eigenvalue of `A`.
        eigenvalue: Complex64,
    },
    /// The equation has no stabilising solution although `(A, B)` is stabilisable: typically
    /// `(Q, A)` has an unobservable mode on the stability boundary.
    #[error(
        "no stabilising solution: {} (check that (Q, A) has no unobservable mode on the stability boundary)",
        reason
    )]
    NoStabilisingSolution {
        /// What was observed, e.g. the closed-loop eigenvalue closest to the boundary.
        reason: String,
    },
    /// The iteration did not converge within the iteration limit.
    #[error(
        "{method} did not converge in {iterations} iterations (last relative change {last_change:e}); eigenvalues are probably on or near the stability boundary"
    )]
    NoConvergence {
        /// Which iteration.
        method: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Relative change of the iterate in the last iteration.
        last_change: f64,
    },
    /// The Lyapunov (or Stein) equation is singular: two eigenvalues of its matrix cancel.
    #[error(
        "the Lyapunov equation is singular: A has eigenvalues {} and {} whose sum is (numerically) zero",
        fmt_complex(lambda),
        fmt_complex(mu)
    )]
    SingularLyapunov {
        /// One eigenvalue of the pair.
        lambda: Complex64,
        /// The other eigenvalue of the pair.
        mu: Complex64,
    },
    /// The Stein (discrete Lyapunov) equation is singular: two eigenvalues have product one.
    #[error(
        "the Stein equation is singular: A has eigenvalues {} and {} whose product is (numerically) one",
        fmt_complex(lambda),
        fmt_complex(mu)
    )]
    SingularStein {
        /// One eigenvalue of the pair.
        lambda: Complex64,
        /// The other eigenvalue of the pair.
        mu: Complex64,
    },
    /// An eigenvalue or Schur decomposition failed to converge.
    #[error("the {what} did not converge")]
    DecompositionFailed {
        /// Which decomposition, and of what.
        what: &'static str,
    },
    /// A settings field is out of range.
    #[error("invalid Riccati setting {field}: {message}")]
    InvalidSettings {
        /// The field's name.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// Formats a complex number as `a+bi` / `a-bi` with the shortest round-trip digits.
pub(crate) fn fmt_complex(z: &Complex64) -> String {
    if z.im < 0.0 {
        format!("{}-{}i", z.re, -z.im)
    } else {
        format!("{}+{}i", z.re, z.im)
    }
}
