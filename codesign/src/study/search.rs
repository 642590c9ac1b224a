//! Steps 4-5: the grid sweep, then the constrained search for the magnitude, the boundaries
//! where class or feasibility is lost, the acceptable range, and the verification.
//!
//! Admissible means: every trial of every disturbance succeeded, the linearised closed loop is
//! stable, and each disturbance's trial-averaged portrait has the baseline's class (step 5).
//! One parameter: bracket the admissible interval around the best grid point by bisection, then
//! Brent (argmin) on mean J inside it. Several parameters: a trust-region method whose QP
//! subproblems clarabel solves, with the linearised stability margin as a smooth constraint.

use solvers::optim::{TrustQp, TrustQpSettings, bisect_predicate, bisect_sign, brent_minimise};

use super::Stage;
use super::evaluate::{EvalPoint, StudyRunner};
use super::result::{Baseline, DisturbanceOptimum, Optimum, StudyResult, SweepRow};
use crate::components::Library;
use crate::fit::Family;
use crate::problem::AdaptationDef;

/// A spectral abscissa up to this counts as stable: a marginal mode such as an unregulated cart
/// position (an exact zero eigenvalue, computed as +-1e-15) is left to the trials to judge.
pub const STABILITY_TOL: f64 = 1e-8;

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

struct Admissibility {
    classes: Vec<Option<Family>>,
}

impl Admissibility {
    fn ok(&self, p: &EvalPoint) -> bool {
        p.feasible
            && p.j_mean.is_some()
            && p.per_disturbance
                .iter()
                .zip(&self.classes)
                .all(|(d, c)| d.class.is_some() && d.class == *c)
    }
}

fn row(p: &EvalPoint, adm: &Admissibility) -> SweepRow {
    SweepRow {
        value: p.values[0],
        values: p.values.clone(),
        j: p.j_mean,
        j_std: p.j_std,
        rms_u: p.rms_u,
        class: p.class,
        feasible: p.feasible,
        class_preserved: adm.ok(p)
            || (p.feasible
                && p.per_disturbance
                    .iter()
                    .zip(&adm.classes)
                    .all(|(d, c)| d.class == *c)),
        spectral_abscissa: p.spectral_abscissa,
        per_disturbance: p.per_disturbance.clone(),
        j_codesign: p.j_codesign,
    }
}

fn pct(base: f64, v: f64) -> f64 {
    if base.abs() > 0.0 {
        100.0 * (base - v) / base
    } else {
        0.0
    }
}

/// Runs one study end to end.
pub fn run_study(r: &StudyRunner<'_>, library: &Library) -> StudyOutput {
    let study = r.study;
    let np = study.params.len();
    let base_value: Vec<f64> = study
        .params
        .iter()
        .map(|p| 0.0f64.clamp(p.bounds.0, p.bounds.1))
        .collect();
    // grid: Cartesian product of the parameters' grids
    let mut grid: Vec<Vec<f64>> = vec![vec![]];
    for p in &study.params {
        grid = grid
            .iter()
            .flat_map(|g| {
                p.grid.iter().map(move |v| {
                    let mut x = g.clone();
                    x.push(*v);
                    x
                })
            })
            .collect();
    }
    let mut cands = vec![base_value.clone()];
    cands.extend(grid.iter().cloned());
    let mut evals = r.evaluate_many(&cands, true);
    let sweep: Vec<EvalPoint> = evals.split_off(1);
    let baseline = evals.pop().expect("baseline evaluated");
    let adm = Admissibility {
        classes: baseline.per_disturbance.iter().map(|d| d.class).collect(),
    };
    let j0 = baseline.j_mean;
    let rms0 = baseline.rms_u;
    // stability boundaries along the first parameter (others at their baseline)
    let (lo, hi) = study.params[0].bounds;
    let mut boundaries = Vec::new();
    if np == 1 {
        let c = &r.problem.controller;
        let n = 400;
        let f = |x: f64| r.spectral_abscissa(&[x], c) - STABILITY_TOL;
        let mut prev = f(lo);
        for i in 1..=n {
            let x = lo + (hi - lo) * i as f64 / n as f64;
            let v = f(x);
            if prev.is_finite() && v.is_finite() && prev.signum() != v.signum() {
                let xa = lo + (hi - lo) * (i - 1) as f64 / n as f64;
                if let Some(b) = bisect_sign(f, xa, x, 1e-10 * (hi - lo).max(1.0)) {
                    boundaries.push(b);
                }
            }
            prev = v;
        }
    }
    // best admissible grid point (baseline included)
    let mut best: Option<&EvalPoint> = None;
    for p in std::iter::once(&baseline).chain(sweep.iter()) {
        if adm.ok(p) && best.is_none_or(|b| p.j_mean < b.j_mean) {
            best = Some(p);
        }
    }
    let mut optimum_eval: Option<EvalPoint> = best.cloned();
    let mut method = "grid".to_string();
    let mut admissible_interval = None;
    let mut acceptable_range = None;
    // every candidate evaluated, as (value, J, admissible), for bracketing the acceptable range
    let log: std::cell::RefCell<Vec<(f64, Option<f64>, bool)>> = std::cell::RefCell::new(
        std::iter::once(&baseline)
            .chain(sweep.iter())
            .map(|p| (p.values[0], p.j_mean, adm.ok(p)))
            .collect(),
    );
    let eval1 = |x: &[f64]| -> EvalPoint {
        let p = r
            .evaluate_many(&[x.to_vec()], false)
            .pop()
            .expect("one point");
        log.borrow_mut().push((p.values[0], p.j_mean, adm.ok(&p)));
        p
    };
    if let (Some(b), true) = (best, study.search.continuous && r.until >= Stage::Optimise) {
        if np == 1 {
            let tol = study.search.tol;
            let budget = study.search.max_evals;
            let stable = |x: f64| r.spectral_abscissa(&[x], &r.problem.controller) < STABILITY_TOL;
            let is_adm = |x: f64| -> bool {
                // the linearised loop's stability is necessary and costs no simulation
                if !stable(x) {
                    return false;
                }
                adm.ok(&eval1(&[x]))
            };
            // Bisection between an admissible `good` and an inadmissible `bad` point. A stability
            // boundary between them brackets at no cost (stability is necessary): probe just
            // inside it first.
            let bracket = |good: f64, bad: f64| -> f64 {
                if let Some(&bnd) = boundaries
                    .iter()
                    .find(|&&bd| (bd - good) * (bd - bad) < 0.0)
                {
                    let inside = bnd + (good - bnd).signum() * 0.5 * tol;
                    if (inside - good) * (bnd - good) <= 0.0 {
                        return good;
                    }
                    if is_adm(inside) {
                        return inside;
                    }
                    return bisect_predicate(&is_adm, good, inside, tol, 40).0;
                }
                bisect_predicate(&is_adm, good, bad, tol, 40).0
            };
            // bracket the admissible interval around the best grid point
            let mut pts: Vec<(f64, bool)> = std::iter::once(&baseline)
                .chain(sweep.iter())
                .map(|p| (p.values[0], adm.ok(p)))
                .collect();
            pts.sort_by(|a, c| a.0.total_cmp(&c.0));
            pts.dedup_by(|a, c| a.0 == c.0);
            let x_b = b.values[0];
            let ib = pts.iter().position(|p| p.0 == x_b).unwrap_or(0);
            let mut i = ib;
            let a_lo = loop {
                if i == 0 {
                    break if pts[0].0 > lo && is_adm(lo) {
                        lo
                    } else if pts[0].0 > lo {
                        bracket(pts[0].0, lo)
                    } else {
                        pts[0].0
                    };
                }
                if pts[i - 1].1 {
                    i -= 1;
                } else {
                    break bracket(pts[i].0, pts[i - 1].0);
                }
            };
            let mut i = ib;
            let last = pts.len() - 1;
            let a_hi = loop {
                if i == last {
                    break if pts[last].0 < hi && is_adm(hi) {
                        hi
                    } else if pts[last].0 < hi {
                        bracket(pts[last].0, hi)
                    } else {
                        pts[last].0
                    };
                }
                if pts[i + 1].1 {
                    i += 1;
                } else {
                    break bracket(pts[i].0, pts[i + 1].0);
                }
            };
            admissible_interval = Some([a_lo, a_hi]);
            // Brent on mean J inside the admissible interval
            let cache = std::cell::RefCell::new(Vec::<EvalPoint>::new());
            let fj = |x: f64| -> f64 {
                if !stable(x) {
                    return f64::INFINITY;
                }
                let p = eval1(&[x]);
                let v = if adm.ok(&p) {
                    p.j_mean.unwrap_or(f64::INFINITY)
                } else {
                    f64::INFINITY
                };
                cache.borrow_mut().push(p);
                v
            };
            // If J falls monotonically over every admissible point evaluated so far towards an
            // end of the interval, and one probe `tol` inside confirms it, the minimum is that end
            // (the constraint is active): no Brent iterations needed.
            let edge = {
                let mut known: Vec<(f64, f64)> = log
                    .borrow()
                    .iter()
                    .filter(|(x, j, ok)| *ok && j.is_some() && *x >= a_lo && *x <= a_hi)
                    .map(|&(x, j, _)| (x, j.unwrap_or(f64::INFINITY)))
                    .collect();
                known.sort_by(|a, c| a.0.total_cmp(&c.0));
                known.dedup_by(|a, c| a.0 == c.0);
                let falling = known.len() >= 3 && known.windows(2).all(|w| w[1].1 < w[0].1);
                let rising = known.len() >= 3 && known.windows(2).all(|w| w[1].1 > w[0].1);
                match (falling, rising, known.first(), known.last()) {
                    (true, _, _, Some(&(xe, je))) if (a_hi - xe).abs() <= tol => {
                        Some((xe, je, xe - tol))
                    }
                    (_, true, Some(&(xe, je)), _) if (xe - a_lo).abs() <= tol => {
                        Some((xe, je, xe + tol))
                    }
                    _ => None,
                }
            };
            let edge_ok = edge.is_some_and(|(_, je, probe)| fj(probe) > je);
            if let (true, Some((xe, _, _))) = (edge_ok, edge) {
                cache.borrow_mut().push(eval1(&[xe]));
                method = "at the edge of the admissible interval (J falls towards it; constraint active)".into();
            } else {
                let res = brent_minimise(fj, a_lo, a_hi, tol, budget);
                method =
                    format!("brent ({:?}, {} evaluations)", res.status, res.evals).to_lowercase();
            }
            let cache = cache.into_inner();
            let cand = cache.iter().filter(|p| adm.ok(p)).min_by(|x, y| {
                x.j_mean
                    .partial_cmp(&y.j_mean)
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            if let Some(c) = cand
                && c.j_mean < b.j_mean
            {
                optimum_eval = Some(c.clone());
            }
            // acceptable range: J(p) < J(0) around the optimum, inside the admissible interval
            if let (Some(opt), Some(j0v)) = (&optimum_eval, j0) {
                let xo = opt.values[0];
                let below = |x: f64| -> bool {
                    if !stable(x) {
                        return false;
                    }
                    let p = eval1(&[x]);
                    adm.ok(&p) && p.j_mean.is_some_and(|j| j < j0v)
                };
                if opt.j_mean.is_some_and(|j| j < j0v) {
                    let base_x = baseline.values[0];
                    // bracket each side from what is already evaluated, then bisect only the
                    // remaining gap; the range ends at the baseline itself when J(p) < J(0)
                    // holds right up to it
                    let side = |end: f64| -> f64 {
                        let toward = |x: f64| (x - xo) * (end - xo).signum();
                        let mut pts: Vec<(f64, bool)> = log
                            .borrow()
                            .iter()
                            .filter(|(x, _, _)| toward(*x) > 0.0 && toward(*x) <= toward(end))
                            .map(|&(x, j, ok)| (x, ok && j.is_some_and(|j| j < j0v)))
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
                    let lo_r = side(a_lo);
                    let hi_r = side(a_hi);
                    acceptable_range = Some([lo_r, hi_r]);
                }
            }
        } else {
            // several parameters: trust region with clarabel QPs
            let widths: Vec<(f64, f64)> = study.params.iter().map(|p| p.bounds).collect();
            let lo_v: Vec<f64> = widths.iter().map(|w| w.0).collect();
            let hi_v: Vec<f64> = widths.iter().map(|w| w.1).collect();
            let cache = std::cell::RefCell::new(Vec::<EvalPoint>::new());
            let f = |x: &[f64]| -> Option<f64> {
                let p = eval1(x);
                let v = if adm.ok(&p) { p.j_mean } else { None };
                cache.borrow_mut().push(p);
                v
            };
            let c = &r.problem.controller;
            let cons = |x: &[f64], out: &mut [f64]| out[0] = r.spectral_abscissa(x, c) + 1e-3;
            let tq = TrustQp {
                settings: TrustQpSettings {
                    max_evals: study.search.max_evals,
                    ..Default::default()
                },
            };
            let res = tq.minimise(
                f,
                cons,
                1,
                &b.values,
                b.j_mean.unwrap_or(f64::INFINITY),
                &lo_v,
                &hi_v,
            );
            method = format!(
                "trust-region QP (clarabel): {} steps, {} QPs, {} evaluations{}",
                res.steps,
                res.qps,
                res.evals,
                if res.converged { ", converged" } else { "" }
            );
            let cache = cache.into_inner();
            if let Some(cnd) = cache.iter().filter(|p| adm.ok(p)).min_by(|x, y| {
                x.j_mean
                    .partial_cmp(&y.j_mean)
                    .unwrap_or(std::cmp::Ordering::Equal)
            }) && cnd.j_mean < b.j_mean
            {
                optimum_eval = Some(cnd.clone());
            }
        }
    }
    // verification: re-evaluate the optimum from scratch
    let verified = match &optimum_eval {
        Some(_) if r.until < Stage::Verify => false,
        Some(o) => {
            let v = eval1(&o.values);
            adm.ok(&v)
                && v.j_mean == o.j_mean
                && j0.is_some_and(|j| v.j_mean.is_some_and(|jv| jv <= j))
        }
        None => false,
    };
    let optimum = optimum_eval.as_ref().and_then(|o| {
        Some(Optimum {
            value: o.values[0],
            values: o.values.clone(),
            j: o.j_mean?,
            reduction_pct: pct(j0?, o.j_mean?),
            rms_u: o.rms_u?,
            rms_u_reduction_pct: pct(rms0?, o.rms_u?),
            class: o.class,
            method: method.clone(),
            j_codesign: o.j_codesign,
        })
    });
    // per-disturbance optimum over the grid
    let per_disturbance_optimum = baseline
        .per_disturbance
        .iter()
        .enumerate()
        .map(|(d, ds)| {
            let best = sweep
                .iter()
                .filter(|p| {
                    p.spectral_abscissa < STABILITY_TOL
                        && p.per_disturbance[d].j_mean.is_some()
                        && p.per_disturbance[d].class == adm.classes[d]
                })
                .min_by(|a, b| {
                    a.per_disturbance[d]
                        .j_mean
                        .partial_cmp(&b.per_disturbance[d].j_mean)
                        .unwrap_or(std::cmp::Ordering::Equal)
                });
            DisturbanceOptimum {
                disturbance: ds.name.clone(),
                value: best.map(|p| p.values[0]),
                j: best.and_then(|p| p.per_disturbance[d].j_mean),
            }
        })
        .collect();
    let suggestions = match baseline.class {
        Some(c) if r.until >= Stage::Suggest => {
            library.rank(c, r.problem.plant.dofs()[study.dof].angular)
        }
        _ => Vec::new(),
    };
    let (costs, rule, paper_argmin) = match &baseline.classification {
        Some(cl) => (
            cl.fits
                .iter()
                .map(|f| (f.family.name().to_string(), f.cost))
                .collect(),
            Some(cl.rule.clone()),
            Some(cl.paper_argmin),
        ),
        None => (Default::default(), None, None),
    };
    let result = StudyResult {
        dof: study.dof_name.clone(),
        component: match &study.adaptation {
            AdaptationDef::Matrix(_) => "matrix".into(),
            AdaptationDef::Component { name, .. } => name.clone(),
        },
        parameter: study
            .params
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>()
            .join(","),
        suggestions,
        baseline: Baseline {
            value: base_value,
            class: baseline.class,
            costs,
            rule,
            paper_argmin,
            j: j0,
            rms_u: rms0,
            classes: adm.classes.clone(),
        },
        sweep: sweep.iter().map(|p| row(p, &adm)).collect(),
        stability_boundaries: boundaries,
        admissible_interval,
        optimum,
        acceptable_range,
        per_disturbance_optimum,
        verified,
        evaluations: log.borrow().len(),
    };
    StudyOutput {
        result,
        baseline,
        sweep,
        optimum: optimum_eval,
    }
}
