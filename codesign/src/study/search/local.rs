//! The local searches of the global phase, inside one region, on candidates judged without
//! their class (the region's classified points vouch for it; each search's best point, or in
//! several dimensions each accepted step, is classified):
//!
//! - one parameter ([`minimise_1d`]): from the best judged point of the interval, the edge
//!   rule (the best point is an end of the interval and J rises just inside it: a constraint is
//!   active there) or Brent's method between its judged neighbours, to a tenth of `tol`;
//! - several ([`minimise_nd`]): the trust region with clarabel QP subproblems, the decay rate
//!   and the margins as smooth constraints, the objective's gradients where it gives them
//!   (else central differences); or, where the settling term makes J non-smooth, the
//!   derivative-free compass search.

use solvers::optim::{
    LocalProblem, PatternSearch, PatternSettings, Sample, TrustQp, TrustQpSettings, brent_minimise,
};

use super::SearchCtx;
use super::SearchMethod;
use super::global::Global;
use super::screen::Known;
use crate::control::Margins;

/// A small decrease of J counts as the edge's: the probe `tol` inside must be worse than the
/// end by more than this (relative).
const EDGE_REL: f64 = 1e-12;

/// The minimum of J in `[a, b]` judged without the class: `(x, how)`, or `None` when no
/// candidate in the interval has a J.
pub fn minimise_1d(
    g: &Global,
    ctx: &SearchCtx<'_, '_>,
    [a, b]: [f64; 2],
) -> Option<(f64, SearchMethod)> {
    let f = |x: f64| ctx.cheap_objective(&[x]).unwrap_or(f64::INFINITY);
    f(a);
    f(b);
    let mut pts: Vec<(f64, f64)> = ctx
        .known()
        .iter()
        .filter(|k| k.values[0] >= a && k.values[0] <= b)
        .filter_map(|k| Some((k.values[0], k.objective()?)))
        .collect();
    pts.sort_by(|p, q| p.0.total_cmp(&q.0));
    let k = (0..pts.len()).min_by(|&i, &j| pts[i].1.total_cmp(&pts[j].1))?;
    let (xb, jb) = pts[k];
    let tol = g.tol;
    let at_end = (xb == a && a < b)
        .then_some(1.0)
        .or((xb == b && a < b).then_some(-1.0));
    if let Some(inward) = at_end {
        let probe = xb + inward * tol.min(b - a);
        if f(probe) > jb + EDGE_REL * jb.abs() {
            return Some((xb, SearchMethod::Edge));
        }
    }
    let left = if k > 0 { pts[k - 1].0 } else { a };
    let right = if k + 1 < pts.len() { pts[k + 1].0 } else { b };
    let res = brent_minimise(f, left, right, 0.1 * tol, g.max_evals);
    let x = if res.fx < jb { res.x } else { xb };
    Some((
        x,
        SearchMethod::Brent {
            status: res.status,
            evals: res.evals,
        },
    ))
}

/// The rules the linear analysis checks, as smooth constraints `c(x) <= 0` in the search's
/// units: the decay rate, the gain margin and the phase margin below their minimum. An
/// undefined margin counts as far below it; an unbounded one, as far above.
fn linear_constraints(ctx: &SearchCtx<'_, '_>, m: &Margins, out: &mut [f64]) {
    let c = &ctx.sweep.admissibility.constraints;
    let below = |v: Option<f64>, min: f64| match v {
        None => 1.0,
        Some(v) if v.is_finite() => min - v,
        Some(_) => -1.0,
    };
    out[0] = if m.decay_rate.is_finite() {
        c.min_decay_rate - m.decay_rate
    } else {
        1.0
    };
    out[1] = below(m.gain_margin_db.value(), c.min_gain_margin_db);
    out[2] = below(m.phase_margin_deg.value(), c.min_phase_margin_deg);
}

/// A study's objective inside one region as a [`LocalProblem`].
struct RegionProblem<'c, 'r, 'a> {
    ctx: &'c SearchCtx<'r, 'a>,
    gradients: bool,
}

impl LocalProblem for RegionProblem<'_, '_, '_> {
    fn evaluate(&mut self, x: &[f64]) -> Option<Sample> {
        let k = self.ctx.simulate(&[x.to_vec()]).pop()?;
        Some(Sample {
            value: k.objective()?,
            gradient: None,
        })
    }

    fn gradient(&mut self, x: &[f64]) -> Option<Vec<f64>> {
        // formed where the trust region reads it: its start and accepted points
        self.gradients.then(|| self.ctx.gradient_at(x)).flatten()
    }

    fn n_constraints(&self) -> usize {
        3
    }

    fn constraints(&mut self, x: &[f64], out: &mut [f64]) {
        // finite-difference probes of cheap functions: not candidates, not reported
        let r = self.ctx.runner;
        let m = match r.controller_for(x) {
            Some(c) => r.margins_at(x, &c),
            None => crate::study::analysis::Analysis::unavailable().margins,
        };
        linear_constraints(self.ctx, &m, out);
    }

    fn accept(&mut self, x: &[f64]) -> bool {
        self.ctx.classify(x).ok()
    }
}

/// The local search from the region's fully admissible point `start`: `(best, how)`. The
/// objective's gradients are used where its settling term is off and the start has one.
pub fn minimise_nd(g: &Global, ctx: &SearchCtx<'_, '_>, start: &Known) -> (Vec<f64>, SearchMethod) {
    let r = ctx.runner;
    let lo: Vec<f64> = r.study.params.iter().map(|p| p.bounds.0).collect();
    let hi: Vec<f64> = r.study.params.iter().map(|p| p.bounds.1).collect();
    let smooth = r.problem.cost.eta == 0.0;
    let gradients = smooth && ctx.gradient_at(&start.values).is_some();
    let mut p = RegionProblem { ctx, gradients };
    let x0 = start.values.clone();
    let Some(s0) = p.evaluate(&x0) else {
        return (x0, SearchMethod::Grid);
    };
    if smooth {
        let tq = TrustQp {
            settings: TrustQpSettings {
                max_evals: g.max_evals,
                ..Default::default()
            },
        };
        let res = tq.solve(&mut p, &x0, &s0, &lo, &hi);
        let method = SearchMethod::TrustRegion {
            steps: res.steps,
            qps: res.qps,
            evals: res.evals,
            converged: res.converged,
            exact_gradients: res.exact_gradients > 0,
        };
        if r.study.adaptation.parts().is_empty() {
            return (res.x, method);
        }
        polish(g, &mut p, res, method, (&lo, &hi))
    } else {
        let ps = PatternSearch {
            settings: PatternSettings {
                max_evals: g.max_evals,
                ..Default::default()
            },
        };
        let res = ps.solve(&mut p, &x0, &s0, &lo, &hi);
        let method = SearchMethod::Compass {
            moves: res.steps,
            polls: res.polls,
            evals: res.evals,
            converged: res.converged,
        };
        (res.x, method)
    }
}

/// Initial step of the polish after a multi-component study's trust region (a fraction of each
/// parameter's range).
const POLISH_STEP: f64 = 0.02;

/// Most rounds of the polish.
const POLISH_ROUNDS: usize = 8;

/// A multi-component study's trust region ends where the class changes at some DoF (a
/// boundary its QP cannot see: steps across it are refused and cut); the compass search
/// polishes its point on fully admissible candidates, round after round from each round's end,
/// until a round moves nowhere (its first poll then tried every parameter +- [`POLISH_STEP`] of
/// its range and found nothing better) or the budget (`max_evals` again) is spent.
fn polish(
    g: &Global,
    p: &mut RegionProblem<'_, '_, '_>,
    tr: solvers::optim::TrustQpResult,
    method: SearchMethod,
    (lo, hi): (&[f64], &[f64]),
) -> (Vec<f64>, SearchMethod) {
    let SearchMethod::TrustRegion {
        steps,
        qps,
        evals,
        converged,
        exact_gradients,
    } = method
    else {
        return (tr.x, method);
    };
    let mut x = tr.x;
    let mut fx = tr.fx;
    let (mut moves, mut spent) = (0, 0);
    for _ in 0..POLISH_ROUNDS {
        if spent >= g.max_evals {
            break;
        }
        let ps = PatternSearch {
            settings: PatternSettings {
                step: POLISH_STEP,
                tol: 1e-3 * POLISH_STEP,
                max_evals: g.max_evals - spent,
            },
        };
        let s0 = Sample {
            value: fx,
            gradient: None,
        };
        let res = ps.solve(p, &x, &s0, lo, hi);
        spent += res.evals;
        moves += res.steps;
        let moved = res.steps > 0;
        x = res.x;
        fx = res.fx;
        if !moved {
            break;
        }
    }
    let method = SearchMethod::Polished {
        steps,
        qps,
        evals,
        converged,
        exact_gradients,
        polish_moves: moves,
        polish_evals: spent,
    };
    (x, method)
}
