//! The exploration's plan: the unadapted loop's portrait and class at every explored DoF (its
//! trials simulated once, then fitted per DoF), and the (DoF, component) pairs, each either a
//! study to run ([`StudyDef`], as a `[[study]]` with that DoF and component and every tunable
//! parameter over its bounds would be) or skipped with the reason.

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::cache::SimCache;
use crate::components::{Component, Domain, Suggestion};
use crate::fit::Family;
use crate::problem::{
    AdaptationDef, BaselineProblem, ComponentChoice, ExploreDef, MAX_GRID, MAX_PARAMS, Objective,
    ParamDef, Problem, SearchDef, StudyDef, grid_points,
};
use crate::study::{Stage, StudyRunner};

/// The unadapted loop at one explored DoF.
#[derive(Debug, Clone)]
pub struct DofBaseline {
    /// DoF index.
    pub dof: usize,
    /// DoF name.
    pub name: String,
    /// Whether the DoF is angular.
    pub angular: bool,
    /// Class of the first disturbance's trial-averaged portrait (`None`: undecided).
    pub class: Option<Family>,
    /// Mean J of the unadapted loop (`None`: a trial failed).
    pub j: Option<f64>,
}

/// One (DoF, component) pair of the plan.
#[derive(Debug, Clone)]
pub struct PlannedPair {
    /// Index into [`Plan::baselines`].
    pub baseline: usize,
    /// Component name (`-` where no component could be suggested).
    pub component: String,
    /// The library's suggestion, with `components = "suggested"`.
    pub suggestion: Option<Suggestion>,
    /// The study to run, or why the pair is skipped.
    pub study: Result<StudyDef, SkipReason>,
}

/// Why a (DoF, component) pair of an exploration is not run (the design's `reason`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SkipReason {
    /// An electrical analogue at a mechanical DoF.
    #[error(
        "an electrical analogue (force-voltage) acts on {} DoF only through an \
         electromechanical transducer, which the plant does not model",
        dof_kind(*angular)
    )]
    Transducer {
        /// Whether the DoF is angular.
        angular: bool,
    },
    /// A mechanical component of the other domain (rotational at a translational DoF, or the
    /// reverse).
    #[error(
        "a {domain} component acts on {} DoF only through a transmission (lever, pulley, \
         cable), which the plant does not model",
        dof_kind(*angular)
    )]
    Transmission {
        /// The component's domain.
        domain: Domain,
        /// Whether the DoF is angular.
        angular: bool,
    },
    /// No force can act at the DoF (a state-space plant without its force input).
    #[error("no force can act at DoF {dof:?}: a state_space plant needs plant.force_input.{dof}")]
    NoForceInput {
        /// The DoF's name.
        dof: String,
    },
    /// The component is not "no component" at its baseline values.
    #[error("{0}")]
    Baseline(BaselineProblem),
    /// `explore.fixed` holds every parameter.
    #[error("every parameter is held fixed (explore.fixed): nothing to tune")]
    NothingToTune,
    /// More tunable parameters than a search takes.
    #[error(
        "{count} tunable parameters: a search takes at most {MAX_PARAMS} (hold some fixed with explore.fixed)"
    )]
    TooManyParameters {
        /// How many.
        count: usize,
    },
    /// The grid would have too many points.
    #[error(
        "{grid} grid points per parameter over {params} parameters make {candidates} candidates, more than {MAX_GRID}: lower explore.grid"
    )]
    TooManyCandidates {
        /// `explore.grid`.
        grid: usize,
        /// Tunable parameters.
        params: usize,
        /// `grid ^ params`.
        candidates: usize,
    },
    /// The DoF's baseline class is undecided, so there is nothing to suggest.
    #[error("the baseline class at DoF {dof:?} is undecided: no suggestions")]
    UndecidedClass {
        /// The DoF's name.
        dof: String,
    },
    /// No library component renders the DoF's baseline class.
    #[error("no component of the library renders the {class} class")]
    NoComponentFor {
        /// The class.
        class: Family,
    },
}

fn dof_kind(angular: bool) -> &'static str {
    if angular {
        "an angular"
    } else {
        "a translational"
    }
}

/// The plan of an exploration.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Per explored DoF, in the exploration's order.
    pub baselines: Vec<DofBaseline>,
    /// The pairs, DoF by DoF, components in ranking (or list) order.
    pub pairs: Vec<PlannedPair>,
}

impl Plan {
    /// The studies to run, in pair order.
    pub fn studies(&self) -> Vec<StudyDef> {
        self.pairs
            .iter()
            .filter_map(|p| p.study.as_ref().ok().cloned())
            .collect()
    }
}

/// A study of the unadapted loop at `dof`: its one candidate, 0, is no adaptation at all.
fn probe(problem: &Problem, ex: &ExploreDef, dof: usize) -> StudyDef {
    let n = problem.plant.nx();
    StudyDef {
        dof,
        dof_name: problem.plant.dofs()[dof].name.clone(),
        adaptation: AdaptationDef::Matrix(DMatrix::zeros(n, n)),
        params: vec![ParamDef {
            name: "none".into(),
            grid: vec![0.0],
            bounds: (0.0, 0.0),
        }],
        search: SearchDef {
            continuous: false,
            tol: 1.0,
            max_evals: 1,
            global: false,
            samples: 1,
        },
        codesign: false,
        objective: Objective::Fixed,
        constraints: ex.constraints.clone(),
        recorded: None,
    }
}

/// The unadapted loop's class and J at every explored DoF. Its trials are simulated by the
/// first DoF's evaluation; the others find them in the cache (the key does not depend on the
/// DoF), so they only fit their portraits.
pub fn baselines(
    problem: &Problem,
    ex: &ExploreDef,
    cache: &SimCache,
    until: Stage,
) -> Vec<DofBaseline> {
    let mut probes = problem.clone();
    probes.studies = ex.dofs.iter().map(|&d| probe(problem, ex, d)).collect();
    let eval = |i: usize| {
        let mut r = StudyRunner::new(&probes, i, cache);
        r.until = until;
        let p = r.evaluate(&[0.0], false);
        let dof = &problem.plant.dofs()[ex.dofs[i]];
        DofBaseline {
            dof: ex.dofs[i],
            name: dof.name.clone(),
            angular: dof.angular,
            class: p.class,
            j: p.j_mean,
        }
    };
    let mut out = vec![eval(0)];
    out.extend(
        (1..ex.dofs.len())
            .into_par_iter()
            .map(eval)
            .collect::<Vec<_>>(),
    );
    out
}

/// Why `component` cannot act at the DoF (`None`: it can, in its own domain).
fn domain_problem(component: &Component, b: &DofBaseline) -> Option<SkipReason> {
    let angular = b.angular;
    match component.domain() {
        d if d == Domain::of_dof(angular) => None,
        Domain::Electrical => Some(SkipReason::Transducer { angular }),
        domain => Some(SkipReason::Transmission { domain, angular }),
    }
}

/// The study of `component` at the DoF: every tunable parameter (not held fixed) over its
/// bounds on an even grid, the exploration's search, objective and constraints; or why not.
fn pair_study(
    problem: &Problem,
    ex: &ExploreDef,
    b: &DofBaseline,
    component: &Component,
) -> Result<StudyDef, SkipReason> {
    if let Some(why) = domain_problem(component, b) {
        return Err(why);
    }
    if !problem.plant.dofs()[b.dof].accepts_force {
        return Err(SkipReason::NoForceInput {
            dof: b.name.clone(),
        });
    }
    let q_eq = problem.x_eq[problem.plant.dofs()[b.dof].position];
    if let Some(why) = ex.baseline_problem(component, q_eq) {
        return Err(SkipReason::Baseline(why));
    }
    let fixed = ex.fixed_of(component.name(), q_eq);
    let params: Vec<ParamDef> = component
        .params()
        .iter()
        .filter(|p| !fixed.iter().any(|(n, _)| *n == p.name))
        .map(|p| {
            let bounds = ex.bounds_of(component, &p.name).unwrap_or(p.bounds);
            ParamDef::over_bounds(p.name.clone(), bounds, ex.grid)
        })
        .collect();
    if params.is_empty() {
        return Err(SkipReason::NothingToTune);
    }
    if params.len() > MAX_PARAMS {
        return Err(SkipReason::TooManyParameters {
            count: params.len(),
        });
    }
    let candidates = grid_points(&params);
    if candidates > MAX_GRID {
        return Err(SkipReason::TooManyCandidates {
            grid: ex.grid,
            params: params.len(),
            candidates,
        });
    }
    Ok(StudyDef {
        dof: b.dof,
        dof_name: b.name.clone(),
        adaptation: AdaptationDef::Component {
            component: Box::new(component.clone()),
            fixed,
        },
        search: ex.search.resolve(&params),
        params,
        codesign: ex.objective == Objective::Codesign,
        objective: ex.objective,
        constraints: ex.constraints.clone(),
        recorded: None,
    })
}

/// A pair with no component: the DoF has no suggestions.
fn no_component(i: usize, why: SkipReason) -> PlannedPair {
    PlannedPair {
        baseline: i,
        component: "-".into(),
        suggestion: None,
        study: Err(why),
    }
}

/// The pairs at one DoF. With `"suggested"`: the first `top` of the library's ranking for the
/// DoF's baseline class; those that cannot act on the DoF's domain are skipped, with the reason.
fn pairs_at(problem: &Problem, ex: &ExploreDef, i: usize, b: &DofBaseline) -> Vec<PlannedPair> {
    let lib = &problem.library;
    let chosen: Vec<(&Component, Option<Suggestion>)> = match &ex.components {
        ComponentChoice::Listed(names) => names
            .iter()
            .filter_map(|n| lib.get(n).map(|c| (c, None)))
            .collect(),
        ComponentChoice::Suggested { top } => {
            let Some(class) = b.class else {
                return vec![no_component(
                    i,
                    SkipReason::UndecidedClass {
                        dof: b.name.clone(),
                    },
                )];
            };
            let ranked = lib.rank(class, b.angular);
            if ranked.is_empty() {
                return vec![no_component(i, SkipReason::NoComponentFor { class })];
            }
            ranked
                .into_iter()
                .take(*top)
                .filter_map(|s| lib.get(&s.component).map(|c| (c, Some(s))))
                .collect()
        }
    };
    chosen
        .into_iter()
        .map(|(c, suggestion)| PlannedPair {
            baseline: i,
            component: c.name().to_string(),
            suggestion,
            study: pair_study(problem, ex, b, c),
        })
        .collect()
}

/// The plan: the baselines (simulated once), then the pairs of every DoF.
pub fn plan(problem: &Problem, ex: &ExploreDef, cache: &SimCache, until: Stage) -> Plan {
    let baselines = baselines(problem, ex, cache, until);
    let pairs = baselines
        .iter()
        .enumerate()
        .flat_map(|(i, b)| pairs_at(problem, ex, i, b))
        .collect();
    Plan { baselines, pairs }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skip_reasons_read_as_before() {
        let cases = [
            (
                SkipReason::Transducer { angular: true },
                "an electrical analogue (force-voltage) acts on an angular DoF only through an electromechanical transducer, which the plant does not model",
            ),
            (
                SkipReason::Transmission {
                    domain: Domain::Rotational,
                    angular: false,
                },
                "a rotational component acts on a translational DoF only through a transmission (lever, pulley, cable), which the plant does not model",
            ),
            (
                SkipReason::NoForceInput { dof: "x".into() },
                "no force can act at DoF \"x\": a state_space plant needs plant.force_input.x",
            ),
            (
                SkipReason::TooManyCandidates {
                    grid: 50,
                    params: 3,
                    candidates: 125_000,
                },
                "50 grid points per parameter over 3 parameters make 125000 candidates, more than 10000: lower explore.grid",
            ),
            (
                SkipReason::NoComponentFor {
                    class: Family::Saddle,
                },
                "no component of the library renders the saddle class",
            ),
        ];
        for (r, text) in cases {
            assert_eq!(r.to_string(), text);
        }
    }
}
