//! The result document of a run (`result.json`, `--json`): one study per adapted DoF.
//! Everything here is deterministic for identical input; timings live under `timing` only.

use serde::{Deserialize, Serialize};

use super::evaluate::DisturbanceStats;
use super::outcome::{IntervalLimit, Violation};
use super::search::SearchMethod;
use crate::control::Margins;
use crate::fit::Family;

/// Where the controller's gain came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Designed by LQR.
    Lqr,
    /// Given in the problem file.
    Given,
}

impl std::fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ControllerKind::Lqr => "lqr",
            ControllerKind::Given => "given",
        })
    }
}

/// A candidate in one environment (`[[environment]]`): its own J and what its trials did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvironmentJ {
    /// The environment's name.
    pub name: String,
    /// Mean J over its disturbances and trials (`null`: a trial failed).
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// Mean RMS u.
    pub rms_u: Option<f64>,
    /// Class of the first disturbance's averaged portrait there.
    pub class: Option<Family>,
    /// Its trials completed and its linearised loop is stable.
    pub feasible: bool,
    /// Admissible there (against the environment's baseline), where judged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub admissible: Option<bool>,
    /// The rule it breaks there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violation: Option<Violation>,
}

/// The controller as reported.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerSummary {
    /// `lqr` or `given`.
    pub kind: ControllerKind,
    /// Gain K rows.
    pub gain: Vec<Vec<f64>>,
    /// Eigenvalues of the nominal linearised closed loop, `[re, im]`.
    pub closed_loop_eigenvalues: Vec<[f64; 2]>,
    /// Riccati residual (LQR only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual_rel: Option<f64>,
    /// The feed-forward `u0` the controller applies, one per input (plants with one of their
    /// own: a URDF robot's gravity torque at its operating point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub u0: Option<Vec<f64>>,
}

/// The baseline (unadapted) system of a study.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Baseline {
    /// Parameter value(s) of the baseline (0 where inside the bounds).
    pub value: Vec<f64>,
    /// Class of the trial-averaged portrait (first disturbance).
    pub class: Option<Family>,
    /// Fit costs C per family (eq 5).
    pub costs: std::collections::BTreeMap<String, f64>,
    /// The rule that decided.
    pub rule: Option<crate::fit::DecisionRule>,
    /// The paper's rule (argmin C).
    pub paper_argmin: Option<Family>,
    /// Mean J.
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// Mean RMS u.
    pub rms_u: Option<f64>,
    /// Classes per disturbance.
    pub classes: Vec<Option<Family>>,
    /// What each disturbance's averaged portrait is made of (from the portrait stage on).
    pub portraits: Vec<crate::portrait::PortraitSummary>,
    /// Stability and robustness margins of the baseline's closed loop.
    pub margins: Margins,
    /// Mean J over the simulated window and over the infinite horizon (where the tail exists).
    #[serde(rename = "J_window")]
    pub j_window: Option<f64>,
    /// Mean J over the infinite horizon.
    #[serde(rename = "J_infinite")]
    pub j_infinite: Option<f64>,
    /// With `[[environment]]`: the candidate in each environment.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub environments: Vec<EnvironmentJ>,
}

/// One row of the sweep (Table 5 style).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepRow {
    /// The first parameter's value.
    pub value: f64,
    /// All parameter values.
    pub values: Vec<f64>,
    /// Mean J over all trials (`null`: N/A, some trial failed).
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// Standard deviation of J.
    #[serde(rename = "J_std")]
    pub j_std: Option<f64>,
    /// Mean RMS u.
    pub rms_u: Option<f64>,
    /// Class of the averaged portrait (first disturbance).
    pub class: Option<Family>,
    /// Feasible (all trials succeeded, linearised loop stable).
    pub feasible: bool,
    /// Class preserved for every disturbance.
    pub class_preserved: bool,
    /// Spectral abscissa of the linearised closed loop.
    pub spectral_abscissa: f64,
    /// Per disturbance (Table 5's cells).
    pub per_disturbance: Vec<DisturbanceStats>,
    /// Co-design: J with the LQR re-designed at this value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub j_codesign: Option<f64>,
    /// Stability and robustness margins.
    pub margins: Margins,
    /// Admissible (feasible, constraints met, class kept).
    pub admissible: bool,
    /// Why not, if not: the constraint's key, `class changed`, or the trial failure.
    pub violation: Option<Violation>,
    /// Mean J over the simulated window.
    #[serde(rename = "J_window")]
    pub j_window: Option<f64>,
    /// Mean J over the infinite horizon (window plus tail).
    #[serde(rename = "J_infinite")]
    pub j_infinite: Option<f64>,
    /// `d objective / dp` by parameter name, without the settling term (`J` for
    /// `objective = "fixed"`, `j_codesign` for `"codesign"`); `null` where it cannot be formed.
    #[serde(default)]
    pub gradient: Option<std::collections::BTreeMap<String, f64>>,
    /// What the gradient leaves out (the settling term), or why there is none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gradient_note: Option<super::gradient::GradientNote>,
    /// With `[[environment]]`: the candidate in each environment.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub environments: Vec<EnvironmentJ>,
}

/// A candidate the search (or the acceptable-range bracketing) evaluated beyond the grid.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SearchPoint {
    /// Parameter values.
    pub values: Vec<f64>,
    /// Mean J (`null`: a trial failed).
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// Mean J over the simulated window.
    #[serde(rename = "J_window")]
    pub j_window: Option<f64>,
    /// Mean J over the infinite horizon.
    #[serde(rename = "J_infinite")]
    pub j_infinite: Option<f64>,
    /// Admissible.
    pub admissible: bool,
    /// Why not.
    pub violation: Option<Violation>,
    /// Margins.
    pub margins: Margins,
    /// `d objective / dp` by parameter name, without the settling term (`J` for
    /// `objective = "fixed"`, `j_codesign` for `"codesign"`); `null` where it cannot be formed.
    #[serde(default)]
    pub gradient: Option<std::collections::BTreeMap<String, f64>>,
    /// What the gradient leaves out (the settling term), or why there is none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gradient_note: Option<super::gradient::GradientNote>,
    /// How far it was judged: `linear` (the linear analysis refused it, or bracketed a
    /// boundary: no simulation), `simulated` (its trials and costs; its class not fitted), or
    /// `classified`.
    pub depth: super::search::Depth,
    /// With `[[environment]]`: the candidate in each environment.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub environments: Vec<EnvironmentJ>,
}

/// An admissible region the global phase found (`regions[]`), with its local search's best.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// One parameter: the interval's lower end; several: the lower corner of the box around
    /// the cluster's points.
    pub lo: Vec<f64>,
    /// The upper end, or the upper corner.
    pub hi: Vec<f64>,
    /// What bounds it. One parameter: `[at lo, at hi]`, each `bounds` or the violation just
    /// beyond that end (refined by bisection on it); several: every distinct rule that refused
    /// a sampled candidate next to the cluster.
    pub limits: Vec<IntervalLimit>,
    /// Candidates evaluated inside it (sample, grid and local search).
    pub points: usize,
    /// The best point of its local search (`null`: no candidate in it kept the class).
    pub best: Option<Vec<f64>>,
    /// Its mean J.
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// How its local search ended.
    pub method: Option<SearchMethod>,
    /// Whether the best point was fully judged admissible (its class kept).
    pub admissible: bool,
}

/// The optimum.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Optimum {
    /// First parameter's value.
    pub value: f64,
    /// All values.
    pub values: Vec<f64>,
    /// Mean J.
    #[serde(rename = "J")]
    pub j: f64,
    /// Reduction of J against the baseline (%).
    pub reduction_pct: f64,
    /// Mean RMS u.
    pub rms_u: f64,
    /// Reduction of RMS u against the baseline (%).
    pub rms_u_reduction_pct: f64,
    /// Class.
    pub class: Option<Family>,
    /// How the search ended.
    pub method: SearchMethod,
    /// Co-design J at the optimum.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub j_codesign: Option<f64>,
    /// Stability and robustness margins at the optimum.
    pub margins: Margins,
    /// The constraint that stops the search at the optimum (`null`: an interior optimum, or a
    /// grid-only study): a constraint's key, `class changed`, a trial failure, or `bounds`.
    pub active_constraint: Option<IntervalLimit>,
    /// `d objective / dp` by parameter name, without the settling term (`J` for
    /// `objective = "fixed"`, `j_codesign` for `"codesign"`); `null` where it cannot be formed.
    #[serde(default)]
    pub gradient: Option<std::collections::BTreeMap<String, f64>>,
    /// What the gradient leaves out (the settling term), or why there is none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gradient_note: Option<super::gradient::GradientNote>,
    /// With `[[environment]]`: the candidate in each environment.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub environments: Vec<EnvironmentJ>,
}

/// A gradient in the study's parameter order as `{ name: value }`.
pub fn named_gradient(
    names: &[String],
    g: &Option<Vec<f64>>,
) -> Option<std::collections::BTreeMap<String, f64>> {
    g.as_ref()
        .map(|g| names.iter().cloned().zip(g.iter().copied()).collect())
}

/// The best grid value per disturbance (Table 5's rows).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DisturbanceOptimum {
    /// Disturbance name.
    pub disturbance: String,
    /// Best grid value (first parameter), if any feasible.
    pub value: Option<f64>,
    /// Its mean J.
    #[serde(rename = "J")]
    pub j: Option<f64>,
}

/// One study's result.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyResult {
    /// DoF name.
    pub dof: String,
    /// Component name (or `matrix`).
    pub component: String,
    /// The tuned parameter (names joined by `,` for several).
    pub parameter: String,
    /// Step 3: ranked component suggestions for the baseline class.
    pub suggestions: Vec<crate::components::Suggestion>,
    /// Baseline.
    pub baseline: Baseline,
    /// Sweep rows, in grid order.
    pub sweep: Vec<SweepRow>,
    /// Parameter values where the linearised closed loop loses (or regains) stability.
    pub stability_boundaries: Vec<f64>,
    /// Parameter values where the decay rate crosses `constraints.min_decay_rate`.
    pub decay_boundaries: Vec<f64>,
    /// The constraints, resolved against the baseline.
    pub constraints: super::sweep::Resolved,
    /// What the search minimises: `fixed` or `codesign`.
    pub objective: crate::problem::Objective,
    /// Where class, feasibility or a constraint is lost next to the optimum (bracketed),
    /// `[lo, hi]`.
    pub admissible_interval: Option<[f64; 2]>,
    /// What ends the admissible interval on each side.
    pub admissible_interval_limits: [Option<IntervalLimit>; 2],
    /// The optimum (of the study's objective).
    pub optimum: Option<Optimum>,
    /// With `objective = "codesign"`: the optimum with the controller held fixed, side by side.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed_gain_optimum: Option<Optimum>,
    /// `{p : J(p) < J(0), feasible, class preserved}` around the optimum, `[lo, hi]`.
    pub acceptable_range: Option<[f64; 2]>,
    /// Best grid value per disturbance.
    pub per_disturbance_optimum: Vec<DisturbanceOptimum>,
    /// The optimum re-checked by simulations the search never saw (see `verification`).
    pub verified: bool,
    /// The verification stage's checks (`null` before that stage or without an optimum).
    pub verification: Option<super::verify::Verification>,
    /// Number of candidate evaluations (candidates simulated, the sweep's included).
    pub evaluations: usize,
    /// Candidates whose portraits were fitted and classified (the sweep's included): the
    /// expensive part of an evaluation.
    pub classifications: usize,
    /// The global phase's admissible regions, by their lower end (empty without it).
    pub regions: Vec<Region>,
    /// The candidates evaluated after the sweep, in order (search and acceptable range).
    pub search_points: Vec<SearchPoint>,
    /// Steps 1-2 from recordings (`baseline = { files = [...] }`): the files, their classes
    /// and the class the study goes by; absent when the baseline is the model's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorded_baseline: Option<crate::recorded::RecordedSummary>,
}

/// The whole result document.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunResult {
    /// Problem name.
    pub problem: String,
    /// The controller.
    pub controller: ControllerSummary,
    /// Studies.
    pub studies: Vec<StudyResult>,
    /// With `[explore]`: every (DoF, component) design, best first (admissible by J, then
    /// inadmissible, then skipped, each with its reason).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub designs: Option<Vec<crate::explore::Design>>,
    /// Wall-clock timings (s): the only part that varies between runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<std::collections::BTreeMap<String, f64>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every checked-in `result.json` read through these types and written again is the same
    /// document: the typed outcomes (violations, limits, methods, reasons, seeds, routes, rules,
    /// skip reasons) write exactly the text the reports hold.
    #[test]
    fn the_checked_in_results_round_trip_through_the_types() {
        let reports = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../reports");
        let mut seen = 0;
        for e in std::fs::read_dir(&reports).unwrap() {
            let path = e.unwrap().path().join("result.json");
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let stored: serde_json::Value = serde_json::from_str(&text).unwrap();
            let typed: RunResult = serde_json::from_value(stored.clone())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let again = serde_json::to_value(&typed).unwrap();
            assert!(
                again == stored,
                "{} changed on the round trip",
                path.display()
            );
            seen += 1;
        }
        assert!(seen >= 10, "{seen} reports");
    }
}
