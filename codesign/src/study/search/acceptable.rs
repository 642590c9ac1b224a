//! The acceptable range (the paper's "range of acceptable p"): `{p : J(p) < J(baseline),
//! admissible}` around the optimum, inside the admissible interval, bracketed from the points
//! already evaluated so that only the remaining gaps are bisected.

use solvers::optim::bisect_predicate;

use super::SearchCtx;
use super::screen::Depth;
use crate::study::evaluate::EvalPoint;

/// How the range's candidates are judged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Judge {
    /// Every candidate fully (its class fitted): the grid-bracketed search.
    #[default]
    Full,
    /// Through the global phase's judging ([`SearchCtx::classify`]: the linear analysis, the
    /// trials, then the class): only fully judged candidates count as inside the range.
    Region,
}

/// The range around `optimum` inside `[a_lo, a_hi]` where J stays below the baseline's `j0`
/// (`None` when the optimum itself does not beat it).
pub fn acceptable_range(
    ctx: &SearchCtx<'_, '_>,
    optimum: &EvalPoint,
    j0: f64,
    [a_lo, a_hi]: [f64; 2],
    tol: f64,
    judge: Judge,
) -> Option<[f64; 2]> {
    if !optimum.j_mean.is_some_and(|j| j < j0) {
        return None;
    }
    let xo = optimum.values[0];
    let base_x = ctx.sweep.baseline.values[0];
    let below = |x: f64| -> bool {
        match judge {
            Judge::Full => {
                if !ctx.stable(x) {
                    return false;
                }
                let p = ctx.eval(&[x]);
                ctx.admissible(&p) && p.j_mean.is_some_and(|j| j < j0)
            }
            Judge::Region => ctx.classify(&[x]).objective().is_some_and(|j| j < j0),
        }
    };
    let known = || -> Vec<(f64, Option<f64>, bool)> {
        match judge {
            Judge::Full => ctx.logged(),
            Judge::Region => ctx
                .known()
                .into_iter()
                .filter(|k| k.depth == Depth::Classified || !k.ok())
                .map(|k| (k.values[0], k.j(), k.ok()))
                .collect(),
        }
    };
    // the range ends at the baseline itself when J(p) < J(0) holds right up to it
    let side = |end: f64| -> f64 {
        let toward = |x: f64| (x - xo) * (end - xo).signum();
        let mut pts: Vec<(f64, bool)> = known()
            .into_iter()
            .filter(|(x, _, _)| toward(*x) > 0.0 && toward(*x) <= toward(end))
            .map(|(x, j, ok)| (x, ok && j.is_some_and(|j| j < j0)))
            .collect();
        pts.sort_by(|a, b| toward(a.0).total_cmp(&toward(b.0)));
        let mut good = xo;
        for (x, ok) in pts {
            if ok {
                good = x;
            } else if x == base_x {
                return x;
            } else {
                return bisect_predicate(&below, good, x, tol, 30).0;
            }
        }
        if good == end || below(end) {
            end
        } else {
            bisect_predicate(&below, good, end, tol, 30).0
        }
    };
    let lo = side(a_lo);
    let hi = side(a_hi);
    Some([lo, hi])
}
