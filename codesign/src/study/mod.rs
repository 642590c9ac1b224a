//! Steps 3-5 of the method for one adapted DoF: evaluate candidates (parallel, common random
//! numbers), sweep the grid, search the magnitude under the class and feasibility constraints,
//! and report.

pub mod evaluate;
pub mod result;
pub mod search;

pub use evaluate::{EvalPoint, StudyError, StudyRunner, TrialRecord};
pub use result::{RunResult, StudyResult};
pub use search::{StudyOutput, run_study};

/// The stages of a run, in order; `--until STAGE` stops after one.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, clap::ValueEnum, serde::Serialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Simulate the baseline and the grid (J, RMS u, feasibility).
    Simulate,
    /// Average the trials into portraits.
    Portrait,
    /// Fit the template families.
    Fit,
    /// Decide the class (step 2) and check class invariance (step 5).
    Classify,
    /// Rank components for the class (step 3).
    Suggest,
    /// The continuous constrained search (step 4).
    Optimise,
    /// Re-check the optimum.
    Verify,
    /// Write the report folder.
    Report,
}
