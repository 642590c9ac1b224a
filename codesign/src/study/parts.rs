//! A multi-component study's parts in its result: each component with its DoF, its tuned
//! parameters (`dof.name`) and values at the optimum, and the combined design taken apart: the
//! loop with that part alone at its optimum values (every other part at its baseline value),
//! so the report can say what each part brings and what the combination adds.

use serde::{Deserialize, Serialize};

use super::evaluate::{EvalPoint, Need, StudyRunner};
use super::outcome::Violation;
use super::sweep::Sweep;
use crate::fit::Family;

/// One part of a multi-component study's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartResult {
    /// The DoF.
    pub dof: String,
    /// The component.
    pub component: String,
    /// Its tuned parameters' names in the study (`dof.name`).
    pub parameters: Vec<String>,
    /// Their values at the optimum (`null` without one).
    pub values: Option<Vec<f64>>,
    /// Values held fixed.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub fixed: std::collections::BTreeMap<String, f64>,
    /// The loop with this part alone at the optimum's values (`null` without an optimum).
    pub alone: Option<PartAlone>,
}

/// The combined optimum with only one part fitted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartAlone {
    /// Mean J (`null`: a trial failed).
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// Reduction of J against the baseline (%).
    pub reduction_pct: Option<f64>,
    /// Class of the first disturbance's portrait at the first adapted DoF.
    pub class: Option<Family>,
    /// Why it is not admissible on its own (`null`: admissible).
    pub violation: Option<Violation>,
}

/// The parts of `r`'s study, with the optimum taken apart (empty for a one-component study).
pub fn parts(r: &StudyRunner<'_>, sweep: &Sweep, optimum: Option<&EvalPoint>) -> Vec<PartResult> {
    let parts = r.study.adaptation.parts();
    if parts.is_empty() {
        return Vec::new();
    }
    let base = &sweep.baseline.values;
    let alone: Vec<Vec<f64>> = match optimum {
        Some(o) => parts
            .iter()
            .map(|part| {
                let mut x = base.clone();
                x[part.range()].copy_from_slice(&o.values[part.range()]);
                x
            })
            .collect(),
        None => Vec::new(),
    };
    let evals = if alone.is_empty() {
        Vec::new()
    } else {
        // judged as far as the report needs: J, the first class and the first violation
        r.evaluate_many_for(&alone, false, Need::judge(&sweep.admissibility))
    };
    let j0 = sweep.j0();
    parts
        .iter()
        .enumerate()
        .map(|(i, part)| PartResult {
            dof: part.dof_name.clone(),
            component: part.component.name().to_string(),
            parameters: r.study.params[part.range()]
                .iter()
                .map(|p| p.name.clone())
                .collect(),
            values: optimum.map(|o| o.values[part.range()].to_vec()),
            fixed: part.fixed.iter().cloned().collect(),
            alone: evals.get(i).map(|e| PartAlone {
                j: e.j_mean,
                reduction_pct: e
                    .j_mean
                    .zip(j0)
                    .filter(|(_, j0)| *j0 != 0.0)
                    .map(|(j, j0)| 100.0 * (j0 - j) / j0),
                class: e.class,
                violation: sweep.admissibility.violation(e),
            }),
        })
        .collect()
}
