//! The global phase over the whole box of the tuned parameters (issue 22): the problem's seed
//! scrambles a Sobol sample of the box (`search.samples` points; one parameter: its bounds
//! too), every sample point is judged as far as it needs ([`super::screen`]: the linear
//! analysis, the trials where that admits it), the admissible regions are found among them with
//! the grid's points ([`super::intervals`] for one parameter, [`super::clusters`] for several),
//! each region gets a local search from its best point, and the best fully admissible point of
//! any region wins. With several parameters, the bracketed search's trust region from the
//! grid's best point runs too and competes with the regions' optima.

use solvers::optim::sobol_box;

use super::screen::Known;
use super::{Judge, MagnitudeSearch, SearchCtx, SearchOutcome, TrustRegion};
use crate::problem::ParamDef;
use crate::study::evaluate::EvalPoint;
use crate::study::result::Region;

/// The global search.
#[derive(Debug, Clone, Copy)]
pub struct Global {
    /// Tolerance on the first parameter (region ends; a tenth of it for the 1-D local search).
    pub tol: f64,
    /// Evaluation budget of each region's local search.
    pub max_evals: usize,
    /// Points of the Sobol sample.
    pub samples: usize,
    /// The seed that scrambles it (the problem's).
    pub seed: u64,
}

/// A region with its local search's outcome, before reporting.
#[derive(Debug, Clone)]
pub struct Solved {
    /// The region as reported.
    pub region: Region,
    /// Its best point, fully judged (`None`: no point in it kept the class).
    pub best: Option<Known>,
}

impl Global {
    /// The sample: `samples` Sobol points of the box (one parameter: and both bounds).
    pub fn sample(&self, ctx: &SearchCtx<'_, '_>) -> Vec<Vec<f64>> {
        sample(&ctx.runner.study.params, self.samples, self.seed)
    }
}

/// `samples` Sobol points of the parameters' box scrambled with `seed` (one parameter: and
/// both bounds).
pub fn sample(params: &[ParamDef], samples: usize, seed: u64) -> Vec<Vec<f64>> {
    let lo: Vec<f64> = params.iter().map(|p| p.bounds.0).collect();
    let hi: Vec<f64> = params.iter().map(|p| p.bounds.1).collect();
    // the loader validated the sample's size and the bounds
    let mut xs = sobol_box(samples, &lo, &hi, seed).unwrap_or_default();
    if params.len() == 1 {
        xs.push(lo);
        xs.push(hi);
    }
    xs
}

impl MagnitudeSearch for Global {
    fn search(&self, ctx: &SearchCtx<'_, '_>, start: &EvalPoint) -> SearchOutcome {
        ctx.simulate(&self.sample(ctx));
        if ctx.runner.study.params.len() == 1 {
            return outcome(&super::intervals::regions(self, ctx), start);
        }
        let solved = super::clusters::regions(self, ctx, start);
        let mut out = outcome(&solved, start);
        if ctx.runner.study.params.iter().all(|p| p.grid.is_empty()) {
            // the sweep is this sample: its best point is a region's, searched already
            return out;
        }
        // the bracketed search's trust region from the grid's best point too (every candidate
        // fully judged): the global phase never ends worse than it
        let tr = TrustRegion {
            max_evals: self.max_evals,
        };
        let (res, method) = tr.run(ctx, start, |x| ctx.classify(x).objective());
        let found = ctx.known_at(&res.x).filter(Known::admissible);
        let best_j = out.improved.as_ref().or(Some(start)).and_then(|p| p.j_mean);
        if let Some(p) = found
            .and_then(|k| k.point.as_deref().cloned())
            .filter(|p| p.j_mean.zip(best_j).is_some_and(|(a, b)| a < b))
        {
            out.improved = Some(p);
            out.method = method;
        }
        out
    }
}

/// The best fully admissible point of the regions wins (if it beats the grid's `start`); the
/// one-parameter interval around it is the admissible interval.
fn outcome(solved: &[Solved], start: &EvalPoint) -> SearchOutcome {
    let winner = solved
        .iter()
        .filter_map(|s| Some((s, s.best.as_ref().filter(|k| k.admissible())?.j()?)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let regions = solved.iter().map(|s| s.region.clone()).collect();
    let Some((w, j)) = winner else {
        return SearchOutcome {
            regions,
            judge: Judge::Region,
            ..Default::default()
        };
    };
    let one = w.region.lo.len() == 1;
    let limit = |i: usize| one.then(|| w.region.limits.get(i).cloned()).flatten();
    SearchOutcome {
        improved: w
            .best
            .as_ref()
            .and_then(|k| k.point.as_deref())
            .filter(|_| start.j_mean.is_none_or(|j0| j < j0))
            .cloned(),
        method: w.region.method.unwrap_or_default(),
        admissible_interval: one.then(|| [w.region.lo[0], w.region.hi[0]]),
        interval_limits: [limit(0), limit(1)],
        regions,
        judge: Judge::Region,
    }
}
