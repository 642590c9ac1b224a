//! Step 3 answered by the tool: try components at DoFs and rank the designs (`[explore]`).
//!
//! 1. [`plan`]: the unadapted loop's trials are simulated once and its portrait fitted and
//!    classified at every explored DoF; each DoF gets its pairs: the library's first `top`
//!    suggestions for that class (or the listed components), each a study of that component at
//!    that DoF with every tunable parameter over its bounds, or skipped with the reason (a
//!    component of another domain, a DoF no force can act on, nothing to tune).
//! 2. [`run_explore`]: the pairs' studies run in parallel, each through the same stages as a
//!    `[[study]]` ([`run_study`]: sweep, constrained search, verification), sharing the
//!    simulation cache: every pair's baseline is the unadapted loop, found there.
//! 3. [`design`]: each pair's outcome as a [`Design`], ranked best first ([`design::rank`]).
//! 4. With `combine` above 1, [`combine`]: sets of the best improving singles at distinct DoFs,
//!    each designed together as a multi-component study (run in parallel, the same cache),
//!    ranked with the singles; each lists its parts and what it adds over its best part.
//!
//! A pair's study is exactly the `[[study]]` with that DoF, component, `parameters` (each with
//! its bounds and no grid, or the exploration's grid size), `search`, `objective` and
//! `constraints`, so its result is that study's, to the bit, whatever the thread count.
//! [`jobs`] writes each pair as such a study for `codesign batch`.

pub mod combine;
pub mod design;
pub mod jobs;
pub mod plan;

use rayon::prelude::*;

use combine::Single;
pub use combine::{DesignPart, OverBestPart};
pub use design::{Design, DesignReason, DesignStatus};
pub use plan::{DofBaseline, Plan, PlannedPair, SkipReason};

use crate::cache::SimCache;
use crate::problem::{ExploreDef, Problem, StudyDef};
use crate::study::sweep::Admissibility;
use crate::study::{Stage, StudyOutput, StudyRunner, run_study};

/// What an exploration returns: the designs, ranked, and the full evaluation of each design
/// that ran (in the designs' order, skipped ones left out), for the report.
pub struct ExploreOutput {
    /// The designs, best first.
    pub designs: Vec<Design>,
    /// One per design with a study, in the same order.
    pub outputs: Vec<StudyOutput>,
}

/// A design with its evaluation and its study (none for a skipped pair).
type Ranked = (Design, (Option<StudyOutput>, Option<StudyDef>));

/// Runs the exploration of `problem` (validated with it: nothing here can fail).
pub fn run_explore(
    problem: &Problem,
    ex: &ExploreDef,
    cache: &SimCache,
    until: Stage,
) -> ExploreOutput {
    let plan = plan::plan(problem, ex, cache, until);
    let mut outs = run_studies(problem, plan.studies(), cache, until).into_iter();
    let mut designs: Vec<Ranked> = plan
        .pairs
        .iter()
        .map(|pp| {
            let b = &plan.baselines[pp.baseline];
            match &pp.study {
                Err(why) => (
                    Design::skipped(
                        &b.name,
                        &pp.component,
                        pp.suggestion.clone(),
                        (b.class, b.j),
                        why.clone(),
                    ),
                    (None, None),
                ),
                Ok(def) => {
                    let o = outs.next().expect("one output per planned study");
                    let adm = Admissibility::new(&def.constraints, &o.baseline)
                        .along_task(problem.task.is_some());
                    let d = Design::of_study(
                        o.result.clone(),
                        pp.suggestion.clone(),
                        adm.violation(&o.baseline),
                    );
                    (d, (Some(o), Some(def.clone())))
                }
            }
        })
        .collect();
    design::rank(&mut designs);
    if ex.combine > 1 {
        let combined = combinations(problem, ex, cache, until, &designs);
        designs.extend(combined);
        design::rank(&mut designs);
    }
    let (designs, outputs): (Vec<Design>, Vec<Option<StudyOutput>>) =
        designs.into_iter().map(|(d, (o, _))| (d, o)).unzip();
    ExploreOutput {
        designs,
        outputs: outputs.into_iter().flatten().collect(),
    }
}

/// Runs `studies` of `problem` in parallel (each as its own `[[study]]` would run).
fn run_studies(
    problem: &Problem,
    studies: Vec<StudyDef>,
    cache: &SimCache,
    until: Stage,
) -> Vec<StudyOutput> {
    let mut p = problem.clone();
    p.studies = studies;
    (0..p.studies.len())
        .into_par_iter()
        .map(|k| {
            let mut r = StudyRunner::new(&p, k, cache);
            r.until = until;
            run_study(&r)
        })
        .collect()
}

/// The combinations of the ranked singles `designs` ([`combine`]), run, as designs.
fn combinations(
    problem: &Problem,
    ex: &ExploreDef,
    cache: &SimCache,
    until: Stage,
    designs: &[Ranked],
) -> Vec<Ranked> {
    let entering = combine::entrants(ex, designs.iter().map(|(d, (_, def))| (d, def.as_ref())));
    let planned = combine::planned(ex, &entering);
    let defs = planned
        .iter()
        .filter_map(|(_, s)| s.as_ref().ok().cloned())
        .collect();
    let mut outs = run_studies(problem, defs, cache, until).into_iter();
    planned
        .into_iter()
        .map(|(set, study)| {
            let singles: Vec<Single<'_>> = set.iter().map(|&k| entering[k]).collect();
            let first = singles[0].design;
            let def = match study {
                Err(why) => {
                    let join = |f: &dyn Fn(&Design) -> &str| {
                        singles
                            .iter()
                            .map(|s| f(s.design))
                            .collect::<Vec<_>>()
                            .join("+")
                    };
                    let d = Design::skipped(
                        &join(&|d| d.dof.as_str()),
                        &join(&|d| d.component.as_str()),
                        None,
                        (first.baseline_class, first.j_baseline),
                        why,
                    );
                    return (d, (None, None));
                }
                Ok(def) => def,
            };
            let o = outs.next().expect("one output per planned combination");
            let adm = Admissibility::new(&def.constraints, &o.baseline);
            let mut d = Design::of_study(o.result.clone(), None, adm.violation(&o.baseline));
            let parts: Vec<&Design> = singles.iter().map(|s| s.design).collect();
            d.components = combine::design_parts(&parts, &d);
            d.over_best_part = combine::over_best_part(&parts, d.j);
            (d, (Some(o), Some(def)))
        })
        .collect()
}
