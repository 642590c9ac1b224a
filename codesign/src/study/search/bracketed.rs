//! One parameter: bracket the admissible interval around the best sweep point by bisection
//! (stability boundaries bracket for free), then minimise J inside it by Brent's method
//! (argmin), or stop at the interval's edge when J falls towards it (an active constraint).

use solvers::optim::{bisect_predicate, brent_minimise};

use super::{MagnitudeSearch, SearchCtx, SearchMethod, SearchOutcome};
use crate::study::evaluate::EvalPoint;
use crate::study::outcome::IntervalLimit;

/// An end of the admissible interval and what ends it.
type End = (f64, Option<IntervalLimit>);

/// The one-parameter search.
#[derive(Debug, Clone, Copy)]
pub struct Bracketed {
    /// Tolerance on the parameter.
    pub tol: f64,
    /// Evaluation budget of Brent's method.
    pub max_evals: usize,
}

impl Bracketed {
    /// Whether `x` is admissible (stability first: it is necessary and costs no simulation).
    fn is_adm(&self, ctx: &SearchCtx<'_, '_>, x: f64) -> bool {
        ctx.stable(x) && ctx.admissible(&ctx.eval(&[x]))
    }

    /// The last admissible point between an admissible `good` and an inadmissible `bad`. A
    /// stability boundary between them brackets at no cost: probe just inside it first.
    fn bracket(&self, ctx: &SearchCtx<'_, '_>, good: f64, bad: f64) -> End {
        let tol = self.tol;
        let is_adm = |x: f64| self.is_adm(ctx, x);
        let why = |x: f64| ctx.reason(x).map(IntervalLimit::Violation);
        if let Some(&bnd) = ctx
            .boundaries
            .iter()
            .find(|&&bd| (bd - good) * (bd - bad) < 0.0)
        {
            let inside = bnd + (good - bnd).signum() * 0.5 * tol;
            let beyond = bnd - (good - bnd).signum() * 0.5 * tol;
            if (inside - good) * (bnd - good) <= 0.0 {
                return (good, why(beyond));
            }
            if is_adm(inside) {
                return (inside, why(beyond));
            }
            let (g, b) = bisect_predicate(&is_adm, good, inside, tol, 40);
            return (g, why(b));
        }
        let (g, b) = bisect_predicate(&is_adm, good, bad, tol, 40);
        (g, why(b))
    }

    /// The admissible interval around `x_b`, walking over the sweep's points first.
    fn interval(
        &self,
        ctx: &SearchCtx<'_, '_>,
        x_b: f64,
    ) -> ([f64; 2], [Option<IntervalLimit>; 2]) {
        let (lo, hi) = ctx.runner.study.params[0].bounds;
        let mut pts: Vec<(f64, bool)> = ctx
            .sweep
            .all()
            .map(|p| (p.values[0], ctx.admissible(p)))
            .collect();
        pts.sort_by(|a, c| a.0.total_cmp(&c.0));
        pts.dedup_by(|a, c| a.0 == c.0);
        let ib = pts.iter().position(|p| p.0 == x_b).unwrap_or(0);
        let mut i = ib;
        let (a_lo, why_lo) = loop {
            if i == 0 {
                break self.end(ctx, pts[0].0, lo);
            }
            if pts[i - 1].1 {
                i -= 1;
            } else {
                break self.bracket(ctx, pts[i].0, pts[i - 1].0);
            }
        };
        let mut i = ib;
        let last = pts.len() - 1;
        let (a_hi, why_hi) = loop {
            if i == last {
                break self.end(ctx, pts[last].0, hi);
            }
            if pts[i + 1].1 {
                i += 1;
            } else {
                break self.bracket(ctx, pts[i].0, pts[i + 1].0);
            }
        };
        ([a_lo, a_hi], [why_lo, why_hi])
    }

    /// Past the outermost admissible sweep point `x` towards the bound `bound`.
    fn end(&self, ctx: &SearchCtx<'_, '_>, x: f64, bound: f64) -> End {
        if x == bound {
            (x, Some(IntervalLimit::Bounds))
        } else if self.is_adm(ctx, bound) {
            (bound, Some(IntervalLimit::Bounds))
        } else {
            self.bracket(ctx, x, bound)
        }
    }

    /// If J falls monotonically over every admissible point evaluated so far towards an end of
    /// the interval `[a_lo, a_hi]` (reaching it within `tol`), that end and a probe `tol` inside.
    fn edge(&self, ctx: &SearchCtx<'_, '_>, [a_lo, a_hi]: [f64; 2]) -> Option<(f64, f64, f64)> {
        let tol = self.tol;
        let mut known: Vec<(f64, f64)> = ctx
            .logged()
            .into_iter()
            .filter(|(x, j, ok)| *ok && j.is_some() && *x >= a_lo && *x <= a_hi)
            .map(|(x, j, _)| (x, j.unwrap_or(f64::INFINITY)))
            .collect();
        known.sort_by(|a, c| a.0.total_cmp(&c.0));
        known.dedup_by(|a, c| a.0 == c.0);
        let falling = known.len() >= 3 && known.windows(2).all(|w| w[1].1 < w[0].1);
        let rising = known.len() >= 3 && known.windows(2).all(|w| w[1].1 > w[0].1);
        match (falling, rising, known.first(), known.last()) {
            (true, _, _, Some(&(xe, je))) if (a_hi - xe).abs() <= tol => Some((xe, je, xe - tol)),
            (_, true, Some(&(xe, je)), _) if (xe - a_lo).abs() <= tol => Some((xe, je, xe + tol)),
            _ => None,
        }
    }
}

impl MagnitudeSearch for Bracketed {
    fn search(&self, ctx: &SearchCtx<'_, '_>, start: &EvalPoint) -> SearchOutcome {
        let (interval, limits) = self.interval(ctx, start.values[0]);
        let [a_lo, a_hi] = interval;
        let mark = ctx.mark();
        let fj = |x: f64| -> f64 {
            if !ctx.stable(x) {
                return f64::INFINITY;
            }
            ctx.objective_at(&[x]).unwrap_or(f64::INFINITY)
        };
        let edge = self.edge(ctx, interval);
        let method = match edge {
            Some((xe, je, probe)) if fj(probe) > je => {
                ctx.eval(&[xe]);
                SearchMethod::Edge
            }
            _ => {
                let res = brent_minimise(fj, a_lo, a_hi, self.tol, self.max_evals);
                SearchMethod::Brent {
                    status: res.status,
                    evals: res.evals,
                }
            }
        };
        SearchOutcome {
            improved: ctx.best_since(mark, start),
            method,
            admissible_interval: Some(interval),
            interval_limits: limits,
            ..Default::default()
        }
    }
}
