//! Running a problem: the stages (simulate -> portrait -> fit -> classify -> suggest -> optimise
//! -> verify -> report) for every study, with the result document. The problem was validated
//! when it was loaded ([`Problem::from_spec`]), so a run cannot fail on bad input.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::cache::SimCache;
use crate::control::ControllerOrigin;
use crate::problem::Problem;
use crate::study::result::ControllerSummary;
use crate::study::{RunResult, StudyOutput, StudyRunner, run_study};

/// The controller as reported.
pub fn controller_summary(problem: &Problem) -> ControllerSummary {
    let c = &problem.controller;
    let lin = problem
        .plant
        .linearise(&problem.x_eq, &vec![0.0; problem.plant.nu()]);
    let ev = c.closed_loop_eigenvalues(&lin.a, &lin.b);
    ControllerSummary {
        kind: match &c.origin {
            ControllerOrigin::Lqr(_) => "lqr".into(),
            ControllerOrigin::Given => "given".into(),
        },
        gain: (0..c.k.nrows())
            .map(|i| (0..c.k.ncols()).map(|j| c.k[(i, j)]).collect())
            .collect(),
        closed_loop_eigenvalues: ev.iter().map(|e| [e.re, e.im]).collect(),
        residual_rel: match &c.origin {
            ControllerOrigin::Lqr(d) => Some(d.residual_rel),
            ControllerOrigin::Given => None,
        },
    }
}

/// Runs every study of a problem (validated when it was loaded: nothing here can fail);
/// `progress` is called after each study with (done, total).
pub fn run_problem(
    problem: &Problem,
    cache: &SimCache,
    until: crate::study::Stage,
    mut progress: impl FnMut(usize, usize),
) -> (RunResult, Vec<StudyOutput>) {
    let t0 = Instant::now();
    let mut outputs = Vec::with_capacity(problem.studies.len());
    let mut timing = BTreeMap::new();
    for i in 0..problem.studies.len() {
        let ts = Instant::now();
        let mut runner = StudyRunner::new(problem, i, cache);
        runner.until = until;
        outputs.push(run_study(&runner));
        timing.insert(format!("study_{i}_s"), ts.elapsed().as_secs_f64());
        progress(i + 1, problem.studies.len());
    }
    timing.insert("total_s".into(), t0.elapsed().as_secs_f64());
    timing.insert("trials_simulated".into(), cache.simulated() as f64);
    timing.insert("trials_reused".into(), cache.reused() as f64);
    timing.insert(
        "trials_resimulated_for_verification".into(),
        cache.resimulated() as f64,
    );
    timing.insert("cache_records_rejected".into(), cache.rejected() as f64);
    let result = RunResult {
        problem: problem.name.clone(),
        controller: controller_summary(problem),
        studies: outputs.iter().map(|o| o.result.clone()).collect(),
        timing: Some(timing),
    };
    (result, outputs)
}
