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
//!
//! A pair's study is exactly the `[[study]]` with that DoF, component, `parameters` (each with
//! its bounds and no grid, or the exploration's grid size), `search`, `objective` and
//! `constraints`, so its result is that study's, to the bit, whatever the thread count.
//! [`jobs`] writes each pair as such a study for `codesign batch`.

pub mod design;
pub mod jobs;
pub mod plan;

use rayon::prelude::*;

pub use design::{Design, DesignReason, DesignStatus};
pub use plan::{DofBaseline, Plan, PlannedPair, SkipReason};

use crate::cache::SimCache;
use crate::problem::{ExploreDef, Problem};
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

/// Runs the exploration of `problem` (validated with it: nothing here can fail).
pub fn run_explore(
    problem: &Problem,
    ex: &ExploreDef,
    cache: &SimCache,
    until: Stage,
) -> ExploreOutput {
    let plan = plan::plan(problem, ex, cache, until);
    let mut pairs = problem.clone();
    pairs.studies = plan.studies();
    let outs: Vec<StudyOutput> = (0..pairs.studies.len())
        .into_par_iter()
        .map(|k| {
            let mut r = StudyRunner::new(&pairs, k, cache);
            r.until = until;
            run_study(&r)
        })
        .collect();
    let mut outs = outs.into_iter();
    let mut designs: Vec<(Design, Option<StudyOutput>)> = plan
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
                    None,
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
                    (d, Some(o))
                }
            }
        })
        .collect();
    design::rank(&mut designs);
    let (designs, outputs): (Vec<Design>, Vec<Option<StudyOutput>>) = designs.into_iter().unzip();
    ExploreOutput {
        designs,
        outputs: outputs.into_iter().flatten().collect(),
    }
}
