//! One study end to end: the stages in order, each with typed state in and out, stopping after
//! the stage `--until` names.
//!
//! sweep ([`Sweep::run`]: simulate, portrait, fit, classify the baseline and the grid) ->
//! stability boundaries (`stability_boundaries`) -> suggestion ([`suggest`]) -> magnitude
//! search ([`MagnitudeSearch`]) and acceptable range -> verification ([`verify`]) -> assembly
//! ([`assemble`]).

use super::Stage;
use super::assemble::{Found, assemble, optimum as optimum_of};
use super::boundaries::boundaries;
use super::evaluate::{EvalPoint, StudyRunner};
use super::result::StudyResult;
use super::search::{
    Bracketed, Global, MagnitudeSearch, SearchCtx, SearchMethod, SearchOutcome, TrustRegion,
    acceptable_range,
};
use super::sweep::Sweep;
use super::verify::verify;
use crate::components::Suggestion;
use crate::problem::Objective;
use crate::stage_times::StageClock;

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
    /// The recorded baseline, where the study has one.
    pub recorded: Option<std::sync::Arc<crate::recorded::RecordedBaseline>>,
}

/// Step 3: the library's ranking for the baseline's class at the studied DoF (the recorded
/// class where the study's baseline comes from recordings).
pub fn suggest(r: &StudyRunner<'_>, sweep: &Sweep) -> Vec<Suggestion> {
    let class = match &r.study.recorded {
        Some(rec) => Some(rec.class()),
        None => sweep.baseline.class,
    };
    match class {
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
    if s.global {
        return Some(Box::new(Global {
            tol: s.tol,
            max_evals: s.max_evals,
            samples: s.samples,
            seed: r.problem.seed,
        }));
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
        interval_limits,
        regions,
        judge,
    } = search.search(ctx, start);
    found.method = method;
    found.admissible_interval = admissible_interval;
    found.interval_limits = interval_limits;
    found.regions = regions;
    if let Some(p) = improved {
        found.optimum = Some(p);
    }
    if let (Some(opt), Some(j0), Some(interval)) =
        (&found.optimum, ctx.sweep.j0(), admissible_interval)
    {
        found.acceptable_range =
            acceptable_range(ctx, opt, j0, interval, r.study.search.tol, judge);
    }
}

/// The stages up to the search: sweep, boundaries, suggestion, search and acceptable range.
fn search_stages(r: &StudyRunner<'_>) -> (Sweep, Found) {
    let sweep = Sweep::run(r);
    let (stability, decay) = boundaries(r, sweep.admissibility.constraints.min_decay_rate);
    let mut found = Found {
        boundaries: stability,
        decay_boundaries: decay.clone(),
        optimum: sweep.best().cloned(),
        method: SearchMethod::Grid,
        suggestions: suggest(r, &sweep),
        ..Default::default()
    };
    let ctx = SearchCtx::new(r, &sweep, &decay);
    r.cache
        .times()
        .time(StageClock::Search, || optimise(r, &ctx, &mut found));
    found.evaluations = ctx.evaluations();
    found.classifications = ctx.classifications();
    found.search_points = ctx.points();
    drop(ctx);
    (sweep, found)
}

/// Runs one study end to end.
pub fn run_study(r: &StudyRunner<'_>) -> StudyOutput {
    let (sweep, mut found) = search_stages(r);
    if !r.study.adaptation.parts().is_empty()
        && let Some(o) = &found.optimum
        && o.dof_portraits.is_empty()
    {
        // every adapted DoF's portrait at the optimum, for the figures (its trials are cached)
        found.optimum = Some(r.evaluate(&o.values, true));
    }
    if let Some(o) = &mut found.optimum {
        // the reported optimum's gradient (formed on request for a nonlinear loop)
        r.complete_gradient(o);
    }
    if r.until >= Stage::Verify
        && let Some(o) = &found.optimum
    {
        found.verification = Some(
            r.cache
                .times()
                .time(StageClock::Verify, || verify(r, &sweep, o)),
        );
    }
    if r.until >= Stage::Optimise {
        found.parts = super::parts::parts(r, &sweep, found.optimum.as_ref());
    }
    if r.objective == Objective::Codesign && r.until >= Stage::Optimise {
        // the fixed-gain study beside it
        let fixed = StudyRunner {
            problem: r.problem,
            study: r.study,
            index: r.index,
            fit: r.fit.clone(),
            cache: r.cache,
            until: r.until,
            objective: Objective::Fixed,
            nominal: r.nominal,
        };
        let (fs, mut ff) = search_stages(&fixed);
        if let Some(o) = &mut ff.optimum {
            fixed.exact_gradient_on_request(o);
        }
        found.fixed_gain_optimum = ff.optimum.as_ref().and_then(|o| {
            optimum_of(
                &fs,
                o,
                &ff,
                r.study.search.tol,
                &super::assemble::param_names(r),
            )
        });
    }
    let result = assemble(r, &sweep, &found);
    StudyOutput {
        result,
        baseline: sweep.baseline,
        sweep: sweep.points,
        optimum: found.optimum,
        recorded: r.study.recorded.clone(),
    }
}
