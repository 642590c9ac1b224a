//! Running a problem: the stages (simulate -> portrait -> fit -> classify -> suggest -> optimise
//! -> verify -> report) for every study, with the result document. The problem was validated
//! when it was loaded ([`Problem::from_spec`]), so a run cannot fail on bad input.

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::DMatrix;
use serde::Serialize;

use crate::cache::SimCache;
use crate::control::ControllerOrigin;
use crate::problem::Problem;
use crate::progress::{Cancelled, Observer, Unit};
use crate::study::result::{ControllerKind, ControllerSummary};
use crate::study::{RunResult, StudyOutput, StudyRunner, run_study};

/// A plant's linearisation at its operating point, as `codesign linearise` reports it:
/// `x' ~ A (x - x_eq) + B (u - u0)` about the equilibrium state `operating_point` and the
/// feed-forward `u0` that holds it there (a URDF robot's gravity torque; zeros for the other
/// kinds), without components.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Linearised {
    /// State names, in state order.
    pub states: Vec<String>,
    /// Input names (a URDF robot's actuated joints; `u1`, `u2`, ... otherwise).
    pub inputs: Vec<String>,
    /// `A`, rows.
    pub a: Vec<Vec<f64>>,
    /// `B`, rows.
    pub b: Vec<Vec<f64>>,
    /// The feed-forward, one per input.
    pub u0: Vec<f64>,
    /// The equilibrium state `x_eq`, one per state (a URDF robot's `(q0, 0)`).
    pub operating_point: Vec<f64>,
}

/// The problem's plant linearised at its operating point (the linearisation the LQR is
/// designed on).
pub fn linearisation(problem: &Problem) -> Linearised {
    let p = &problem.plant;
    let u0 = p.default_feedforward();
    let lin = p.linearise(&problem.x_eq, &u0);
    Linearised {
        states: p.state_names().to_vec(),
        inputs: p.input_names(),
        a: rows(&lin.a),
        b: rows(&lin.b),
        u0,
        operating_point: problem.x_eq.clone(),
    }
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The controller as reported.
pub fn controller_summary(problem: &Problem) -> ControllerSummary {
    let c = &problem.controller;
    let lin = problem.plant.linearise(&problem.x_eq, &c.u_ref);
    let ev = c.closed_loop_eigenvalues(&lin.a, &lin.b);
    ControllerSummary {
        kind: match &c.origin {
            ControllerOrigin::Lqr(_) => ControllerKind::Lqr,
            ControllerOrigin::Given => ControllerKind::Given,
        },
        gain: (0..c.k.nrows())
            .map(|i| (0..c.k.ncols()).map(|j| c.k[(i, j)]).collect())
            .collect(),
        closed_loop_eigenvalues: ev.iter().map(|e| [e.re, e.im]).collect(),
        residual_rel: match &c.origin {
            ControllerOrigin::Lqr(d) => Some(d.residual_rel),
            ControllerOrigin::Given => None,
        },
        u0: problem.plant.has_feedforward().then(|| c.u_ref.clone()),
    }
}

/// Runs every study of a problem, then its `[explore]` table if any (validated when it was
/// loaded: nothing fails here). The observer hears of each study, and of the exploration, as
/// one unit ([`Unit::Studies`]) and is asked after each whether to stop: then the run ends
/// with [`Cancelled`].
///
/// The outputs follow the result document: one per entry of `studies`, then one per entry of
/// `designs` that ran (skipped pairs have none), in the designs' order.
pub fn run_problem(
    problem: &Problem,
    cache: &SimCache,
    until: crate::study::Stage,
    observer: &dyn Observer,
) -> Result<(RunResult, Vec<StudyOutput>), Cancelled> {
    let t0 = Instant::now();
    let mut outputs = Vec::with_capacity(problem.studies.len());
    let mut timing = BTreeMap::new();
    let total = problem.studies.len() + usize::from(problem.explore.is_some());
    observer.start(Unit::Studies, total, 0);
    for i in 0..problem.studies.len() {
        let ts = Instant::now();
        let mut runner = StudyRunner::new(problem, i, cache);
        runner.until = until;
        outputs.push(run_study(&runner));
        timing.insert(format!("study_{i}_s"), ts.elapsed().as_secs_f64());
        observer.advance(i + 1);
        if observer.cancelled() {
            return Err(Cancelled);
        }
    }
    let designs = problem.explore.as_ref().map(|ex| {
        let ts = Instant::now();
        let e = crate::explore::run_explore(problem, ex, cache, until);
        timing.insert("explore_s".into(), ts.elapsed().as_secs_f64());
        outputs.extend(e.outputs);
        observer.advance(total);
        e.designs
    });
    if observer.cancelled() {
        return Err(Cancelled);
    }
    timing.insert("total_s".into(), t0.elapsed().as_secs_f64());
    timing.insert("trials_simulated".into(), cache.simulated() as f64);
    timing.insert("trials_reused".into(), cache.reused() as f64);
    timing.insert(
        "trials_resimulated_for_verification".into(),
        cache.resimulated() as f64,
    );
    timing.insert("cache_records_rejected".into(), cache.rejected() as f64);
    timing.insert("cache_write_failures".into(), cache.write_failures() as f64);
    for (key, seconds) in cache.times().entries() {
        timing.insert(key.into(), seconds);
    }
    let result = RunResult {
        problem: problem.name.clone(),
        controller: controller_summary(problem),
        studies: outputs[..problem.studies.len()]
            .iter()
            .map(|o| o.result.clone())
            .collect(),
        designs,
        timing: Some(timing),
    };
    Ok((result, outputs))
}
