//! One study end to end: the stages in order, each with typed state in and out, stopping after
//! the stage `--until` names.
//!
//! sweep ([`Sweep::run`]: simulate, portrait, fit, classify the baseline and the grid) ->
//! stability boundaries ([`stability_boundaries`]) -> suggestion ([`suggest`]) -> magnitude
//! search ([`MagnitudeSearch`]) and acceptable range -> verification ([`verify`]) -> assembly
//! ([`assemble`]).

use super::Stage;
use super::assemble::{Found, assemble};
use super::boundaries::stability_boundaries;
use super::evaluate::{EvalPoint, StudyRunner};
use super::result::StudyResult;
use super::search::{
    Bracketed, MagnitudeSearch, SearchCtx, SearchOutcome, TrustRegion, acceptable_range,
};
use super::sweep::Sweep;
use super::verify::verify;
use crate::components::Suggestion;

/// What a study run returns: the result document and the evaluated sweep points (with their
/// averaged portraits, for figures), the baseline first.
pub struct StudyOutput {
    /// The result.
    pub result: StudyResult,
    /// The baseline evaluation.
    pub baseline: EvalPoint,
    /// Sweep evaluations, grid order.
    pub sweep: Vec<EvalPoint>,
    /// The optimum's evaluation.
    pub optimum: Option<EvalPoint>,
}

/// Step 3: the library's ranking for the baseline's class at the studied DoF.
pub fn suggest(r: &StudyRunner<'_>, sweep: &Sweep) -> Vec<Suggestion> {
    match sweep.baseline.class {
        Some(c) if r.until >= Stage::Suggest => r
            .problem
            .library
            .rank(c, r.problem.plant.dofs()[r.study.dof].angular),
        _ => Vec::new(),
    }
}

/// The search the study asks for (none for a grid-only study).
fn search_for(r: &StudyRunner<'_>) -> Option<Box<dyn MagnitudeSearch>> {
    let s = &r.study.search;
    if !s.continuous {
        return None;
    }
    Some(if r.study.params.len() == 1 {
        Box::new(Bracketed {
            tol: s.tol,
            max_evals: s.max_evals,
        })
    } else {
        Box::new(TrustRegion {
            max_evals: s.max_evals,
        })
    })
}

/// The search stage: the search, then (one parameter) the acceptable range.
fn optimise(r: &StudyRunner<'_>, ctx: &SearchCtx<'_, '_>, found: &mut Found) {
    let Some(start) = ctx.sweep.best() else {
        return;
    };
    let Some(search) = search_for(r).filter(|_| r.until >= Stage::Optimise) else {
        return;
    };
    let SearchOutcome {
        improved,
        method,
        admissible_interval,
    } = search.search(ctx, start);
    found.method = method;
    found.admissible_interval = admissible_interval;
    if let Some(p) = improved {
        found.optimum = Some(p);
    }
    if let (Some(opt), Some(j0), Some(interval)) =
        (&found.optimum, ctx.sweep.j0(), admissible_interval)
    {
        found.acceptable_range = acceptable_range(ctx, opt, j0, interval, r.study.search.tol);
    }
}

/// Runs one study end to end.
pub fn run_study(r: &StudyRunner<'_>) -> StudyOutput {
    let sweep = Sweep::run(r);
    let boundaries = stability_boundaries(r);
    let mut found = Found {
        boundaries: boundaries.clone(),
        optimum: sweep.best().cloned(),
        method: "grid".into(),
        suggestions: suggest(r, &sweep),
        ..Default::default()
    };
    let ctx = SearchCtx::new(r, &sweep, &boundaries);
    optimise(r, &ctx, &mut found);
    found.evaluations = ctx.evaluations();
    if r.until >= Stage::Verify
        && let Some(o) = &found.optimum
    {
        found.verification = Some(verify(r, &sweep, o));
    }
    let result = assemble(r, &sweep, &found);
    StudyOutput {
        result,
        baseline: sweep.baseline,
        sweep: sweep.points,
        optimum: found.optimum,
    }
}
