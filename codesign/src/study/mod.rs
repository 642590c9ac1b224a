//! Steps 3-5 of the method for one adapted DoF, as stages with typed state:
//!
//! - [`sweep`]: the baseline and the grid evaluated ([`evaluate`]: [`simulate`] every trial
//!   through the cache, [`summarise`] costs, portraits and classes), and the admissibility rule;
//! - [`boundaries`]: where the linearised loop changes stability;
//! - [`search`]: the magnitude search behind [`search::MagnitudeSearch`] (bracketed 1-D,
//!   trust region) and the acceptable range;
//! - [`verify`]: the optimum re-checked by simulations the search never saw;
//! - [`assemble`]: the result document ([`result`]);
//! - [`pipeline`]: the driver, which stops after the stage `--until` names.
//!
//! [`outcome`] holds the outcomes reported about a candidate as values (why a trial failed, why a
//! candidate is not admissible, what ends the admissible interval).
//!
//! [`adapted`] is the adapted system at a candidate (adaptation, linearisation, stability,
//! co-design controller).

pub mod adapted;
pub mod analysis;
pub mod assemble;
pub mod boundaries;
pub mod evaluate;
pub mod outcome;
pub mod pipeline;
pub mod result;
pub mod search;
pub mod simulate;
pub mod summarise;
pub mod sweep;
pub mod verify;

pub use evaluate::{EvalPoint, StudyError, StudyRunner, TrialRecord};
pub use outcome::{IntervalLimit, SetupFailure, TrialFailure, Violation};
pub use pipeline::{StudyOutput, run_study};
pub use result::{RunResult, StudyResult};
pub use search::SearchMethod;

/// A spectral abscissa up to this counts as stable: a marginal mode such as an unregulated cart
/// position (an exact zero eigenvalue, computed as +-1e-15) is left to the trials to judge.
pub const STABILITY_TOL: f64 = 1e-8;

/// The stages of a run, in order; `--until STAGE` stops after one.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, clap::ValueEnum, serde::Serialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Simulate the baseline and the grid (J, RMS u, feasibility).
    Simulate,
    /// Average each disturbance's trials into its portrait (`baseline.portraits`).
    Portrait,
    /// Fit the template families (`baseline.costs`; no class decided yet).
    Fit,
    /// Decide the class (step 2) and check class invariance (step 5).
    Classify,
    /// Rank components for the class (step 3).
    Suggest,
    /// The continuous constrained search (step 4).
    Optimise,
    /// Re-check the optimum by fresh simulations.
    Verify,
    /// Write the report folder.
    Report,
}
