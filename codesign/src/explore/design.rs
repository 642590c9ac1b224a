//! One design of an exploration (a component, tuned, at a DoF) as the result document reports
//! it, and the ranking: admissible designs by J, lowest first, then the inadmissible ones, then
//! the skipped pairs, each group in plan order (DoF, then component).

use serde::{Deserialize, Serialize};

use std::fmt;
use std::str::FromStr;

use super::plan::SkipReason;
use crate::as_text::serde_as_text;
use crate::components::Suggestion;
use crate::control::Margins;
use crate::fit::Family;
use crate::study::{IntervalLimit, StudyResult, Violation};

/// Where a design stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignStatus {
    /// The search found an admissible value (possibly the baseline itself: then `reason` says
    /// nothing improves on it).
    Admissible,
    /// No admissible value at all (`reason` says why the baseline is not).
    Inadmissible,
    /// Not run: the component cannot act on the DoF, or nothing can be tuned (`reason`).
    Skipped,
}

impl DesignStatus {
    /// The snake-case name (as in JSON).
    pub fn name(self) -> &'static str {
        match self {
            DesignStatus::Admissible => "admissible",
            DesignStatus::Inadmissible => "inadmissible",
            DesignStatus::Skipped => "skipped",
        }
    }
}

/// Why a design is skipped or inadmissible, or why it does not improve on the baseline (the
/// document's `reason`, as its text).
#[derive(Debug, Clone, PartialEq)]
pub enum DesignReason {
    /// The pair was not run.
    Skipped(SkipReason),
    /// No value is admissible; the unadapted loop is not either, for this reason (`None`: it
    /// is).
    NoAdmissible(Option<Violation>),
    /// The best admissible value is the baseline; these limits (not the bounds) end the
    /// admissible interval next to it.
    NoGain(Vec<Violation>),
    /// A reason read back from a result document, as its text.
    Recorded(String),
}

impl fmt::Display for DesignReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignReason::Skipped(s) => write!(f, "{s}"),
            DesignReason::NoAdmissible(Some(v)) => {
                write!(f, "no admissible value: the unadapted loop is not ({v})")
            }
            DesignReason::NoAdmissible(None) => write!(f, "no admissible value"),
            DesignReason::NoGain(limits) => {
                write!(f, "no admissible value improves on the unadapted loop")?;
                if !limits.is_empty() {
                    let l: Vec<String> = limits.iter().map(Violation::to_string).collect();
                    write!(f, " (the admissible interval ends by {})", l.join(", "))?;
                }
                Ok(())
            }
            DesignReason::Recorded(s) => write!(f, "{s}"),
        }
    }
}

impl FromStr for DesignReason {
    type Err = std::convert::Infallible;

    /// A reason read back from a document: [`DesignReason::Recorded`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(DesignReason::Recorded(s.to_string()))
    }
}

serde_as_text!(DesignReason);

/// One (DoF, component) design.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Design {
    /// Position in the ranking, from 1.
    pub rank: usize,
    /// DoF name.
    pub dof: String,
    /// Component name (`-` where the DoF had no suggestion).
    pub component: String,
    /// Where it stands.
    pub status: DesignStatus,
    /// Why it is inadmissible or skipped, or why it does not improve on the baseline.
    pub reason: Option<DesignReason>,
    /// The library's suggestion (with `components = "suggested"`).
    pub suggestion: Option<Suggestion>,
    /// The unadapted loop's class at the DoF (first disturbance).
    pub baseline_class: Option<Family>,
    /// The unadapted loop's mean J.
    #[serde(rename = "J_baseline")]
    pub j_baseline: Option<f64>,
    /// The tuned parameters' names.
    pub parameters: Vec<String>,
    /// Their tuned values.
    pub values: Option<Vec<f64>>,
    /// Mean J at the tuned values.
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// Reduction of J against the unadapted loop (%).
    pub reduction_pct: Option<f64>,
    /// Reduction of RMS u against the unadapted loop (%).
    pub rms_u_reduction_pct: Option<f64>,
    /// Class at the tuned values.
    pub class: Option<Family>,
    /// The class of every disturbance's portrait kept (step 5).
    pub class_preserved: bool,
    /// Stability and robustness margins at the tuned values.
    pub margins: Option<Margins>,
    /// The constraint that stops the search at the tuned values.
    pub active_constraint: Option<IntervalLimit>,
    /// `{p : J(p) < J(0), admissible}` around the tuned value (one parameter).
    pub acceptable_range: Option<[f64; 2]>,
    /// The tuned value re-checked by simulations the search never saw.
    pub verified: bool,
    /// A combination's parts, in its study's order (absent for a single).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub components: Vec<super::combine::DesignPart>,
    /// What a combination adds over its best part (absent for a single, or without an optimum).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub over_best_part: Option<super::combine::OverBestPart>,
    /// The pair's full study (`null` for a skipped pair).
    pub study: Option<StudyResult>,
}

impl Design {
    /// A skipped pair.
    pub fn skipped(
        dof: &str,
        component: &str,
        suggestion: Option<Suggestion>,
        baseline: (Option<Family>, Option<f64>),
        reason: SkipReason,
    ) -> Design {
        Design {
            rank: 0,
            dof: dof.to_string(),
            component: component.to_string(),
            status: DesignStatus::Skipped,
            reason: Some(DesignReason::Skipped(reason)),
            suggestion,
            baseline_class: baseline.0,
            j_baseline: baseline.1,
            parameters: Vec::new(),
            values: None,
            j: None,
            reduction_pct: None,
            rms_u_reduction_pct: None,
            class: None,
            class_preserved: false,
            margins: None,
            active_constraint: None,
            acceptable_range: None,
            verified: false,
            components: Vec::new(),
            over_best_part: None,
            study: None,
        }
    }

    /// The design of a pair's study; `baseline_violation` is why the unadapted loop itself is
    /// not admissible, if it is not.
    pub fn of_study(
        s: StudyResult,
        suggestion: Option<Suggestion>,
        baseline_violation: Option<Violation>,
    ) -> Design {
        let o = s.optimum.as_ref();
        let status = match o {
            Some(_) => DesignStatus::Admissible,
            None => DesignStatus::Inadmissible,
        };
        let reason = match o {
            None => Some(DesignReason::NoAdmissible(baseline_violation)),
            Some(o) if o.values == s.baseline.value => Some(no_gain(&s)),
            Some(_) => None,
        };
        Design {
            rank: 0,
            dof: s.dof.clone(),
            component: s.component.clone(),
            status,
            reason,
            suggestion,
            baseline_class: s.baseline.class,
            j_baseline: s.baseline.j,
            parameters: s.parameter.split(',').map(str::to_string).collect(),
            values: o.map(|o| o.values.clone()),
            j: o.map(|o| o.j),
            reduction_pct: o.map(|o| o.reduction_pct),
            rms_u_reduction_pct: o.map(|o| o.rms_u_reduction_pct),
            class: o.and_then(|o| o.class),
            class_preserved: o.is_some(),
            margins: o.map(|o| o.margins.clone()),
            active_constraint: o.and_then(|o| o.active_constraint.clone()),
            acceptable_range: s.acceptable_range,
            verified: s.verified,
            components: Vec::new(),
            over_best_part: None,
            study: Some(s),
        }
    }

    /// Whether the design takes work off the controller: admissible with J below the baseline's.
    pub fn improves(&self) -> bool {
        self.status == DesignStatus::Admissible
            && matches!((self.j, self.j_baseline), (Some(j), Some(j0)) if j < j0)
    }
}

/// Why the best admissible value is the baseline: what ends the admissible interval next to it.
fn no_gain(s: &StudyResult) -> DesignReason {
    DesignReason::NoGain(
        s.admissible_interval_limits
            .iter()
            .flatten()
            .filter_map(|l| match l {
                IntervalLimit::Bounds => None,
                IntervalLimit::Violation(v) => Some(v.clone()),
            })
            .collect(),
    )
}

/// Sorts designs best first and numbers them: admissible by J (lowest first), then
/// inadmissible, then skipped; ties keep plan order (the sort is stable). The order depends on
/// the results alone, never on the thread count.
pub fn rank<T>(designs: &mut [(Design, T)]) {
    designs.sort_by(|(a, _), (b, _)| {
        a.status.cmp(&b.status).then_with(|| match (a.j, b.j) {
            (Some(x), Some(y)) if a.status == DesignStatus::Admissible => x.total_cmp(&y),
            _ => std::cmp::Ordering::Equal,
        })
    });
    for (i, (d, _)) in designs.iter_mut().enumerate() {
        d.rank = i + 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(dof: &str, status: DesignStatus, j: Option<f64>) -> (Design, usize) {
        let mut x = Design::skipped(dof, "c", None, (None, Some(1.0)), SkipReason::NothingToTune);
        x.status = status;
        x.j = j;
        (x, 0)
    }

    #[test]
    fn design_reasons_read_as_before_and_back_as_text() {
        let decay = Violation::MinDecayRate {
            value: 0.1,
            limit: 0.2,
        };
        let cases = [
            (
                DesignReason::NoAdmissible(Some(Violation::Unstable {
                    spectral_abscissa: 0.3,
                })),
                "no admissible value: the unadapted loop is not (unstable)",
            ),
            (DesignReason::NoAdmissible(None), "no admissible value"),
            (
                DesignReason::NoGain(vec![]),
                "no admissible value improves on the unadapted loop",
            ),
            (
                DesignReason::NoGain(vec![decay]),
                "no admissible value improves on the unadapted loop (the admissible interval ends by min_decay_rate)",
            ),
            (
                DesignReason::Skipped(SkipReason::NothingToTune),
                "every parameter is held fixed (explore.fixed): nothing to tune",
            ),
        ];
        for (r, text) in cases {
            let json = serde_json::to_value(&r).unwrap();
            assert_eq!(json, text);
            let back: DesignReason = serde_json::from_value(json).unwrap();
            assert_eq!(back, DesignReason::Recorded(text.into()));
            assert_eq!(back.to_string(), text);
        }
    }

    #[test]
    fn admissible_by_j_then_inadmissible_then_skipped_in_plan_order() {
        let mut v = vec![
            d("a", DesignStatus::Skipped, None),
            d("b", DesignStatus::Admissible, Some(0.5)),
            d("c", DesignStatus::Inadmissible, None),
            d("d", DesignStatus::Admissible, Some(0.25)),
            d("e", DesignStatus::Skipped, None),
            d("f", DesignStatus::Admissible, Some(0.5)),
        ];
        rank(&mut v);
        let order: Vec<&str> = v.iter().map(|(x, _)| x.dof.as_str()).collect();
        assert_eq!(order, ["d", "b", "f", "c", "a", "e"]);
        assert!(v.iter().enumerate().all(|(i, (x, _))| x.rank == i + 1));
        assert!(v[0].0.improves() && !v[3].0.improves());
    }
}
