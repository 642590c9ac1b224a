//! Constrained search over a few physical parameters.
//!
//! - [`brent`]: bounded scalar minimisation (argmin's Brent, driven with an evaluation budget);
//! - [`bracket`]: bisection on a predicate, to bracket the boundary where a constraint (class
//!   invariance, feasibility) is lost, and on a sign change (a stability boundary, a cost level).
//! - [`sample`]: seeded space-filling (scrambled Sobol) samples of a box, for global phases;
//! - [`problem`]: what a local search over a box minimises ([`LocalProblem`]: an objective
//!   that may refuse a point and may give its gradient, smooth constraints, an invariant checked
//!   at accepted points);
//! - [`trust_qp`]: a trust-region method for several parameters whose convex quadratic
//!   subproblems clarabel solves (the objective's gradients, or central differences);
//! - [`pattern`]: derivative-free compass search, for objectives that are not smooth.

pub mod bracket;
pub mod brent;
pub mod pattern;
pub mod problem;
pub mod sample;
pub mod trust_qp;

pub use bracket::{bisect_predicate, bisect_sign};
pub use brent::{ScalarMin, ScalarStatus, brent_minimise};
pub use pattern::{PatternResult, PatternSearch, PatternSettings};
pub use problem::{FnProblem, LocalProblem, Sample};
pub use sample::{MAX_SAMPLE_DIMENSIONS, MAX_SAMPLE_POINTS, SampleError, sobol_box};
pub use trust_qp::{TrustQp, TrustQpResult, TrustQpSettings};
