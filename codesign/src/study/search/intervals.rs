//! One parameter's admissible regions: intervals of the line over which every judged candidate
//! passes, each end refined by bisection on the rule that ends it, judged only as deep as that
//! rule needs (a decay rate or a margin by the linear analysis; a failed trial or a peak by the
//! trials; a class change by the fits, after the inner neighbour's own class is checked), then a
//! local search inside ([`super::local::minimise_1d`]) whose best point is classified. When it
//! lost the class, or the local search met a refused candidate inside, the line changed: the
//! intervals are formed again (the unchanged ones keep their result) until none changes.

use solvers::optim::bisect_predicate;

use super::global::{Global, Solved};
use super::local::minimise_1d;
use super::screen::{Depth, Known};
use super::{SearchCtx, SearchMethod};
use crate::study::outcome::{IntervalLimit, Violation};
use crate::study::result::Region;

/// Rounds of forming the intervals at most (each one changes the line where it repeats).
const MAX_ROUNDS: usize = 8;

/// An end of an interval and what ends it.
type End = (f64, IntervalLimit);

/// How deep a candidate must be judged to see `v`.
fn depth_of(v: &Violation) -> Depth {
    match v {
        Violation::Unstable { .. }
        | Violation::MinDecayRate { .. }
        | Violation::MinGainMarginDb { .. }
        | Violation::MinPhaseMarginDeg { .. } => Depth::Linear,
        Violation::ClassChanged { .. } => Depth::Classified,
        _ => Depth::Simulated,
    }
}

/// Whether `x` passes every rule up to depth `d` (judging it that far).
fn passes(ctx: &SearchCtx<'_, '_>, x: f64, d: Depth) -> bool {
    match d {
        Depth::Linear => ctx.linear_at(&[x]).is_none(),
        Depth::Simulated => ctx.simulate(&[vec![x]]).iter().all(Known::ok),
        Depth::Classified => ctx.classify(&[x]).ok(),
    }
}

/// Every judged candidate on the line, by value.
fn line(ctx: &SearchCtx<'_, '_>) -> Vec<Known> {
    let mut pts = ctx.known();
    pts.sort_by(|a, b| a.values[0].total_cmp(&b.values[0]));
    pts
}

/// The runs of consecutive passing candidates, as index ranges into `line`.
fn runs(line: &[Known]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < line.len() {
        if !line[i].ok() {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < line.len() && line[j + 1].ok() {
            j += 1;
        }
        out.push((i, j));
        i = j + 1;
    }
    out
}

/// The end of a run at its passing `good` candidate towards the refused `bad`, or `None` when
/// `good` itself turned out refused (its class, checked first where `bad` lost the class).
fn refine(g: &Global, ctx: &SearchCtx<'_, '_>, good: &Known, bad: &Known) -> Option<End> {
    let v = bad.violation.clone()?;
    let d = depth_of(&v);
    let (gx, bx) = (good.values[0], bad.values[0]);
    if d == Depth::Classified && !passes(ctx, gx, d) {
        return None;
    }
    let why = |x: f64| {
        ctx.known_at(&[x]).and_then(|k| k.violation).map_or_else(
            || IntervalLimit::Violation(v.clone()),
            IntervalLimit::Violation,
        )
    };
    let toward = (bx - gx).signum();
    // a stability or decay-rate boundary between them brackets at no cost: probe just inside
    let boundary = ctx
        .boundaries
        .iter()
        .copied()
        .find(|&b| (b - gx) * (b - bx) < 0.0)
        .filter(|_| {
            matches!(
                v,
                Violation::Unstable { .. } | Violation::MinDecayRate { .. }
            )
        });
    let bad_x = match boundary {
        Some(b) => {
            let (inside, beyond) = (b - toward * 0.5 * g.tol, b + toward * 0.5 * g.tol);
            if (inside - gx) * toward <= 0.0 {
                // the boundary lies within half the tolerance of `good`
                passes(ctx, beyond, d);
                return Some((gx, why(beyond)));
            }
            if !passes(ctx, inside, d) {
                inside
            } else if !passes(ctx, beyond, d) {
                return Some((inside, why(beyond)));
            } else {
                bx
            }
        }
        None => bx,
    };
    let (e, b) = bisect_predicate(|x| passes(ctx, x, d), gx, bad_x, g.tol, 40);
    Some((e, why(b)))
}

/// The admissible intervals of the line and their local searches' outcomes.
pub fn regions(g: &Global, ctx: &SearchCtx<'_, '_>) -> Vec<Solved> {
    let mut solved: Vec<Solved> = Vec::new();
    let mut current = Vec::new();
    for _ in 0..MAX_ROUNDS {
        let line = line(ctx);
        let mut changed = false;
        current.clear();
        for (i, j) in runs(&line) {
            let lo = if i == 0 {
                Some((line[0].values[0], IntervalLimit::Bounds))
            } else {
                refine(g, ctx, &line[i], &line[i - 1])
            };
            let hi = if j + 1 == line.len() {
                Some((line[j].values[0], IntervalLimit::Bounds))
            } else {
                refine(g, ctx, &line[j], &line[j + 1])
            };
            let (Some(lo), Some(hi)) = (lo, hi) else {
                changed = true;
                continue;
            };
            let same = |s: &&Solved| s.region.lo[0] == lo.0 && s.region.hi[0] == hi.0;
            if let Some(s) = solved.iter().find(same) {
                current.push(s.clone());
                continue;
            }
            match solve(g, ctx, lo, hi) {
                Some(s) => {
                    solved.push(s.clone());
                    current.push(s);
                }
                None => changed = true,
            }
        }
        if !changed {
            break;
        }
    }
    current
}

/// The end `e` of an interval refined to a tenth of the tolerance on the rule that ends it,
/// towards the nearest refused candidate beyond it (the bounds stay as they are); `None` when
/// no refused candidate lies beyond it (the line changed).
fn sharpen(g: &Global, ctx: &SearchCtx<'_, '_>, e: End, toward: f64) -> Option<End> {
    let IntervalLimit::Violation(v) = &e.1 else {
        return Some(e);
    };
    let d = depth_of(v);
    let x = e.0;
    let bad = line(ctx)
        .into_iter()
        .filter(|k| !k.ok() && (k.values[0] - x) * toward > 0.0)
        .min_by(|p, q| (p.values[0] - x).abs().total_cmp(&(q.values[0] - x).abs()))?;
    let bx = bad.values[0];
    let (e2, b2) = bisect_predicate(|t| passes(ctx, t, d), x, bx, 0.1 * g.tol, 40);
    let why = ctx
        .known_at(&[b2])
        .and_then(|k| k.violation)
        .map_or(e.1.clone(), IntervalLimit::Violation);
    Some((e2, why))
}

/// The local search in `[lo, hi]` and its best point classified; `None` when the interval
/// changed (a refused candidate inside, or the best point lost the class).
fn solve(g: &Global, ctx: &SearchCtx<'_, '_>, mut lo: End, mut hi: End) -> Option<Solved> {
    let (x, method) = minimise_1d(g, ctx, [lo.0, hi.0])?;
    // an optimum on a constraint's edge is as good as that end is close: refine it to the
    // local search's tolerance (a tenth of the ends')
    let x = match method {
        SearchMethod::Edge if x == hi.0 => {
            hi = sharpen(g, ctx, hi, 1.0)?;
            hi.0
        }
        SearchMethod::Edge if x == lo.0 => {
            lo = sharpen(g, ctx, lo, -1.0)?;
            lo.0
        }
        _ => x,
    };
    let (a, b) = (lo.0, hi.0);
    let inside = |k: &Known| k.values[0] >= a && k.values[0] <= b;
    if ctx.known().iter().any(|k| inside(k) && !k.ok()) {
        return None;
    }
    let best = ctx.classify(&[x]);
    if !best.ok() {
        return None;
    }
    let points = ctx
        .known()
        .iter()
        .filter(|k| k.depth > Depth::Linear && k.values[0] >= a && k.values[0] <= b)
        .count();
    Some(Solved {
        region: Region {
            lo: vec![a],
            hi: vec![b],
            limits: vec![lo.1, hi.1],
            points,
            best: Some(best.values.clone()),
            j: best.j(),
            method: Some(method),
            admissible: true,
        },
        best: Some(best),
    })
}
