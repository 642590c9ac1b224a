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
pub mod environments;
pub mod evaluate;
pub mod gradient;
mod gradient_nonlinear;
pub mod outcome;
pub mod pipeline;
pub mod result;
pub mod search;
pub mod simulate;
pub mod summarise;
pub mod sweep;
pub mod verify;

pub use evaluate::{EvalPoint, StudyError, StudyRunner, TrialRecord};
pub use gradient::GradientNote;
pub use outcome::{IntervalLimit, SetupFailure, TrialFailure, Violation};
pub use pipeline::{StudyOutput, run_study};
pub use result::{RunResult, StudyResult};
pub use search::SearchMethod;

/// A spectral abscissa up to this counts as stable: a marginal mode such as an unregulated cart
/// position (an exact zero eigenvalue, computed as +-1e-15) is left to the trials to judge.
pub const STABILITY_TOL: f64 = 1e-8;

/// The stages of a run, in order; `--until STAGE` stops after one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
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

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 8] = [
        Stage::Simulate,
        Stage::Portrait,
        Stage::Fit,
        Stage::Classify,
        Stage::Suggest,
        Stage::Optimise,
        Stage::Verify,
        Stage::Report,
    ];

    /// The stage's name (`simulate`, ..., as `--until` takes it).
    pub fn name(self) -> &'static str {
        match self {
            Stage::Simulate => "simulate",
            Stage::Portrait => "portrait",
            Stage::Fit => "fit",
            Stage::Classify => "classify",
            Stage::Suggest => "suggest",
            Stage::Optimise => "optimise",
            Stage::Verify => "verify",
            Stage::Report => "report",
        }
    }

    /// What the stage does, in a line.
    pub fn about(self) -> &'static str {
        match self {
            Stage::Simulate => "Simulate the baseline and the grid (J, RMS u, feasibility)",
            Stage::Portrait => {
                "Average each disturbance's trials into its portrait (`baseline.portraits`)"
            }
            Stage::Fit => "Fit the template families (`baseline.costs`; no class decided yet)",
            Stage::Classify => "Decide the class (step 2) and check class invariance (step 5)",
            Stage::Suggest => "Rank components for the class (step 3)",
            Stage::Optimise => "The continuous constrained search (step 4)",
            Stage::Verify => "Re-check the optimum by fresh simulations",
            Stage::Report => "Write the report folder",
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A stage name that is none of [`Stage::ALL`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown stage '{0}' (expected simulate, portrait, fit, classify, suggest, optimise, verify or report)"
)]
pub struct UnknownStage(pub String);

impl std::str::FromStr for Stage {
    type Err = UnknownStage;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Stage::ALL
            .into_iter()
            .find(|st| st.name() == s)
            .ok_or_else(|| UnknownStage(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stage_names_read_back() {
        for st in Stage::ALL {
            assert_eq!(st.name().parse::<Stage>(), Ok(st));
            assert_eq!(st.to_string(), st.name());
        }
        assert!(Stage::ALL.windows(2).all(|w| w[0] < w[1]));
        let e = "simulation".parse::<Stage>().unwrap_err().to_string();
        assert!(e.contains("'simulation'") && e.contains("optimise"), "{e}");
    }
}
