//! Several parameters: a trust-region method whose QP subproblems clarabel solves
//! ([`solvers::optim::TrustQp`]), with the linearised stability margin as a smooth constraint.

use solvers::optim::{TrustQp, TrustQpResult, TrustQpSettings};

use super::{MagnitudeSearch, SearchCtx, SearchMethod, SearchOutcome};
use crate::study::evaluate::EvalPoint;

/// Margin the constraint keeps the spectral abscissa below 0 by.
const STABILITY_MARGIN: f64 = 1e-3;

/// The several-parameter search.
#[derive(Debug, Clone, Copy)]
pub struct TrustRegion {
    /// Evaluation budget.
    pub max_evals: usize,
}

impl TrustRegion {
    /// The trust region from `start` on the objective `f` (`None`: inadmissible), with the
    /// linearised stability margin as its smooth constraint: its result and how it ended.
    pub(super) fn run<F>(
        &self,
        ctx: &SearchCtx<'_, '_>,
        start: &EvalPoint,
        f: F,
    ) -> (TrustQpResult, SearchMethod)
    where
        F: FnMut(&[f64]) -> Option<f64>,
    {
        let r = ctx.runner;
        let lo: Vec<f64> = r.study.params.iter().map(|p| p.bounds.0).collect();
        let hi: Vec<f64> = r.study.params.iter().map(|p| p.bounds.1).collect();
        let min_decay = ctx.sweep.admissibility.constraints.min_decay_rate;
        let cons = |x: &[f64], out: &mut [f64]| {
            out[0] = r.abscissa_at(x) + min_decay.max(STABILITY_MARGIN);
        };
        let tq = TrustQp {
            settings: TrustQpSettings {
                max_evals: self.max_evals,
                ..Default::default()
            },
        };
        let res = tq.minimise(
            f,
            cons,
            1,
            &start.values,
            start.j_mean.unwrap_or(f64::INFINITY),
            &lo,
            &hi,
        );
        let method = SearchMethod::TrustRegion {
            steps: res.steps,
            qps: res.qps,
            evals: res.evals,
            converged: res.converged,
            exact_gradients: false,
        };
        (res, method)
    }
}

impl MagnitudeSearch for TrustRegion {
    fn search(&self, ctx: &SearchCtx<'_, '_>, start: &EvalPoint) -> SearchOutcome {
        let mark = ctx.mark();
        let (_, method) = self.run(ctx, start, |x| ctx.objective_at(x));
        SearchOutcome {
            improved: ctx.best_since(mark, start),
            method,
            admissible_interval: None,
            interval_limits: [None, None],
            ..Default::default()
        }
    }
}
