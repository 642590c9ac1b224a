//! Several parameters' admissible regions: the clusters of the sampled (and grid) candidates
//! that pass every rule judged so far, by single linkage in the box scaled to the unit cube:
//! two passing candidates are linked when they lie within a critical distance of each other
//! and no refused candidate lies nearer the middle of the link than half its length (multi-level
//! single linkage after Rinnooy Kan and Timmer, Math. Prog. 39, 1987). The best clusters (by
//! their best J, at most [`MAX_CLUSTERS`], and the one holding the best fully admissible point)
//! each get a local search from their best point whose class is kept
//! ([`super::local::minimise_nd`]).

use super::SearchCtx;
use super::global::{Global, Solved};
use super::local::minimise_nd;
use super::screen::{Depth, Known};
use crate::study::evaluate::EvalPoint;
use crate::study::outcome::IntervalLimit;
use crate::study::result::Region;

/// Clusters that get a local search, at most (the best by their best J).
pub const MAX_CLUSTERS: usize = 3;
/// Points of a cluster whose class is tried as its local search's start, at most.
const MAX_STARTS: usize = 3;

/// The critical distance of `n` points in `d` dimensions (unit cube): one and a half times
/// the spacing of an even grid of `n` points.
fn critical_distance(n: usize, d: usize) -> f64 {
    1.5 * (n.max(1) as f64).powf(-1.0 / d as f64)
}

/// `x` scaled to the unit cube of the study's bounds.
fn unit(ctx: &SearchCtx<'_, '_>, x: &[f64]) -> Vec<f64> {
    ctx.runner
        .study
        .params
        .iter()
        .zip(x)
        .map(|(p, v)| (v - p.bounds.0) / (p.bounds.1 - p.bounds.0))
        .collect()
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The clusters of the passing candidates with a J, as index lists into `pts`, each sorted by
/// J (the best first), the clusters by their best J.
fn clusters(pts: &[(Vec<f64>, f64)], refused: &[Vec<f64>], radius: f64) -> Vec<Vec<usize>> {
    let n = pts.len();
    let mut root: Vec<usize> = (0..n).collect();
    fn find(root: &mut [usize], i: usize) -> usize {
        let mut i = i;
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    for i in 0..n {
        for j in i + 1..n {
            let d = dist(&pts[i].0, &pts[j].0);
            if d > radius {
                continue;
            }
            let mid: Vec<f64> = pts[i]
                .0
                .iter()
                .zip(&pts[j].0)
                .map(|(a, b)| 0.5 * (a + b))
                .collect();
            if refused.iter().any(|q| dist(q, &mid) < 0.5 * d) {
                continue;
            }
            let (a, b) = (find(&mut root, i), find(&mut root, j));
            root[a.max(b)] = a.min(b);
        }
    }
    let mut by_root: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in 0..n {
        by_root.entry(find(&mut root, i)).or_default().push(i);
    }
    let mut groups: Vec<Vec<usize>> = by_root.into_values().collect();
    for g in &mut groups {
        g.sort_by(|&a, &b| pts[a].1.total_cmp(&pts[b].1).then(a.cmp(&b)));
    }
    groups.sort_by(|a, b| pts[a[0]].1.total_cmp(&pts[b[0]].1).then(a[0].cmp(&b[0])));
    groups
}

/// The admissible clusters of the judged candidates and their local searches' outcomes.
pub fn regions(g: &Global, ctx: &SearchCtx<'_, '_>, _start: &EvalPoint) -> Vec<Solved> {
    let known = ctx.known();
    let passing: Vec<&Known> = known.iter().filter(|k| k.objective().is_some()).collect();
    let pts: Vec<(Vec<f64>, f64)> = passing
        .iter()
        .map(|k| (unit(ctx, &k.values), k.objective().unwrap_or(f64::INFINITY)))
        .collect();
    let refused: Vec<(Vec<f64>, &Known)> = known
        .iter()
        .filter(|k| !k.ok())
        .map(|k| (unit(ctx, &k.values), k))
        .collect();
    let radius = critical_distance(g.samples, ctx.runner.study.params.len());
    let blockers: Vec<Vec<f64>> = refused.iter().map(|(u, _)| u.clone()).collect();
    let groups = clusters(&pts, &blockers, radius);
    // the best clusters, and the one holding the best fully admissible point (the grid's best
    // at least) when it is not among them
    let holds_best = (0..passing.len())
        .filter(|&i| passing[i].admissible())
        .min_by(|&a, &b| pts[a].1.total_cmp(&pts[b].1))
        .and_then(|i| groups.iter().position(|grp| grp.contains(&i)));
    groups
        .iter()
        .enumerate()
        .filter(|(c, _)| *c < MAX_CLUSTERS || Some(*c) == holds_best)
        .map(|(_, grp)| {
            let members: Vec<Vec<f64>> = grp.iter().map(|&i| passing[i].values.clone()).collect();
            let limits = limits(grp, &pts, &refused, radius);
            solve(g, ctx, &members, limits)
        })
        .collect()
}

/// The distinct rules that refused a candidate within the critical distance of the cluster,
/// in the order of their text.
fn limits(
    grp: &[usize],
    pts: &[(Vec<f64>, f64)],
    refused: &[(Vec<f64>, &Known)],
    radius: f64,
) -> Vec<IntervalLimit> {
    let mut out: Vec<(String, IntervalLimit)> = refused
        .iter()
        .filter(|(u, _)| grp.iter().any(|&i| dist(&pts[i].0, u) <= radius))
        .filter_map(|(_, k)| k.violation.clone())
        .map(|v| (v.to_string(), IntervalLimit::Violation(v)))
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out.dedup_by(|a, b| a.0 == b.0);
    out.into_iter().map(|(_, l)| l).collect()
}

/// The best member (by J) that is fully admissible: members already classified count as they
/// are, the others are classified, at most [`MAX_STARTS`] of them.
fn first_admissible(ctx: &SearchCtx<'_, '_>, members: &[Vec<f64>]) -> Option<Known> {
    let mut tried = 0;
    for m in members {
        match ctx.known_at(m) {
            Some(k) if k.depth == Depth::Classified && k.ok() => return Some(k),
            Some(k) if k.depth == Depth::Classified => {}
            _ if tried < MAX_STARTS => {
                tried += 1;
                let k = ctx.classify(m);
                if k.ok() {
                    return Some(k);
                }
            }
            _ => {}
        }
    }
    None
}

/// One cluster: the local search from its best member that keeps the class.
fn solve(
    g: &Global,
    ctx: &SearchCtx<'_, '_>,
    members: &[Vec<f64>],
    limits: Vec<IntervalLimit>,
) -> Solved {
    let n = members[0].len();
    let mut lo = members[0].clone();
    let mut hi = members[0].clone();
    for m in members {
        for i in 0..n {
            lo[i] = lo[i].min(m[i]);
            hi[i] = hi[i].max(m[i]);
        }
    }
    let start = first_admissible(ctx, members);
    let (best, method) = match &start {
        Some(s) => {
            let (x, method) = minimise_nd(g, ctx, s);
            let k = ctx.classify(&x);
            let better = k.ok() && k.j().zip(s.j()).is_some_and(|(a, b)| a <= b);
            let best = if better { k } else { s.clone() };
            (Some(best), Some(method))
        }
        None => (None, None),
    };
    Solved {
        region: Region {
            lo,
            hi,
            limits,
            points: members.len(),
            best: best.as_ref().map(|k| k.values.clone()),
            j: best.as_ref().and_then(Known::j),
            method,
            admissible: best.is_some(),
        },
        best,
    }
}
