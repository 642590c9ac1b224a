//! The assembly stage: the result document of one study from the stages' states.

use super::STABILITY_TOL;
use super::evaluate::{EvalPoint, StudyRunner};
use super::outcome::IntervalLimit;
use super::result::{Baseline, DisturbanceOptimum, Optimum, StudyResult, SweepRow, named_gradient};
use super::search::SearchMethod;
use super::sweep::{Admissibility, Sweep};
use super::verify::Verification;
use crate::components::Suggestion;

/// What the stages after the sweep produced.
#[derive(Debug, Clone, Default)]
pub struct Found {
    /// Stability boundaries.
    pub boundaries: Vec<f64>,
    /// Where the decay rate crosses its minimum.
    pub decay_boundaries: Vec<f64>,
    /// What ends the admissible interval on each side.
    pub interval_limits: [Option<IntervalLimit>; 2],
    /// The best admissible point (sweep or search).
    pub optimum: Option<EvalPoint>,
    /// How it was found.
    pub method: SearchMethod,
    /// The admissible interval (one parameter).
    pub admissible_interval: Option<[f64; 2]>,
    /// The acceptable range (one parameter).
    pub acceptable_range: Option<[f64; 2]>,
    /// Candidates evaluated (sweep and search).
    pub evaluations: usize,
    /// Candidates classified (sweep and search).
    pub classifications: usize,
    /// The global phase's regions.
    pub regions: Vec<super::result::Region>,
    /// The candidates evaluated after the sweep.
    pub search_points: Vec<super::result::SearchPoint>,
    /// Step 3's ranking for the baseline class.
    pub suggestions: Vec<Suggestion>,
    /// The verification stage.
    pub verification: Option<Verification>,
    /// With `objective = "codesign"`: the fixed-gain study's optimum.
    pub fixed_gain_optimum: Option<Optimum>,
}

/// The study's parameter names, in order.
pub fn param_names(r: &StudyRunner<'_>) -> Vec<String> {
    r.study.params.iter().map(|p| p.name.clone()).collect()
}

/// A sweep row (Table 5 style).
pub fn row(p: &EvalPoint, adm: &Admissibility, names: &[String]) -> SweepRow {
    SweepRow {
        value: p.values[0],
        values: p.values.clone(),
        j: p.j_mean,
        j_std: p.j_std,
        rms_u: p.rms_u,
        class: p.class,
        feasible: p.feasible,
        class_preserved: adm.ok(p) || (p.feasible && adm.class_kept(p)),
        spectral_abscissa: p.spectral_abscissa,
        per_disturbance: p.per_disturbance.clone(),
        j_codesign: p.j_codesign,
        margins: p.margins.clone(),
        admissible: adm.ok(p),
        violation: adm.violation(p),
        j_window: p.j_window,
        j_infinite: p.j_infinite,
        gradient: named_gradient(names, &p.gradient),
        gradient_note: p.gradient_note,
        environments: super::environments::environment_rows(p, Some(adm)),
    }
}

fn pct(base: f64, v: f64) -> f64 {
    if base.abs() > 0.0 {
        100.0 * (base - v) / base
    } else {
        0.0
    }
}

/// The optimum as reported, with the constraint active at it.
pub fn optimum(
    sweep: &Sweep,
    o: &EvalPoint,
    found: &Found,
    tol: f64,
    names: &[String],
) -> Option<Optimum> {
    let b = &sweep.baseline;
    let x = o.values[0];
    let active = found.admissible_interval.and_then(|[lo, hi]| {
        if (x - hi).abs() <= 2.0 * tol {
            found.interval_limits[1].clone()
        } else if (x - lo).abs() <= 2.0 * tol && x != b.values[0] {
            found.interval_limits[0].clone()
        } else {
            None
        }
    });
    Some(Optimum {
        value: o.values[0],
        values: o.values.clone(),
        j: o.j_mean?,
        reduction_pct: pct(b.j_mean?, o.j_mean?),
        rms_u: o.rms_u?,
        rms_u_reduction_pct: pct(b.rms_u?, o.rms_u?),
        class: o.class,
        method: found.method,
        j_codesign: o.j_codesign,
        margins: o.margins.clone(),
        active_constraint: active,
        gradient: named_gradient(names, &o.gradient),
        gradient_note: o.gradient_note,
        environments: super::environments::environment_rows(o, Some(&sweep.admissibility)),
    })
}

/// The best grid value per disturbance (Table 5's rows): stable, the disturbance's trials all
/// completed, its class kept.
fn per_disturbance_optimum(sweep: &Sweep) -> Vec<DisturbanceOptimum> {
    let classes = &sweep.admissibility.classes;
    sweep
        .baseline
        .per_disturbance
        .iter()
        .enumerate()
        .map(|(d, ds)| {
            let best = sweep
                .points
                .iter()
                .filter(|p| {
                    p.spectral_abscissa < STABILITY_TOL
                        && p.per_disturbance[d].j_mean.is_some()
                        && p.per_disturbance[d].class == classes[d]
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
        .collect()
}

fn baseline(r: &StudyRunner<'_>, sweep: &Sweep) -> Baseline {
    let b = &sweep.baseline;
    let (costs, rule, paper_argmin) = match &b.classification {
        Some(cl) => (
            cl.fits
                .iter()
                .map(|f| (f.family.name().to_string(), f.cost))
                .collect(),
            (r.until >= super::Stage::Classify).then_some(cl.rule),
            Some(cl.paper_argmin),
        ),
        None => (Default::default(), None, None),
    };
    Baseline {
        value: b.values.clone(),
        class: b.class,
        costs,
        rule,
        paper_argmin,
        j: b.j_mean,
        rms_u: b.rms_u,
        classes: sweep.admissibility.classes.clone(),
        portraits: b.portrait_summaries.clone(),
        margins: b.margins.clone(),
        j_window: b.j_window,
        j_infinite: b.j_infinite,
        environments: super::environments::environment_rows(b, Some(&sweep.admissibility)),
    }
}

/// The study's result document.
pub fn assemble(r: &StudyRunner<'_>, sweep: &Sweep, found: &Found) -> StudyResult {
    let study = r.study;
    let names = param_names(r);
    let adm = &sweep.admissibility;
    StudyResult {
        dof: study.dof_name.clone(),
        component: study.adaptation.name().to_string(),
        parameter: study
            .params
            .iter()
            .map(|p| p.name.as_str())
            .collect::<Vec<_>>()
            .join(","),
        suggestions: found.suggestions.clone(),
        baseline: baseline(r, sweep),
        sweep: sweep.points.iter().map(|p| row(p, adm, &names)).collect(),
        stability_boundaries: found.boundaries.clone(),
        decay_boundaries: found.decay_boundaries.clone(),
        constraints: adm.constraints.clone(),
        objective: study.objective,
        admissible_interval: found.admissible_interval,
        admissible_interval_limits: found.interval_limits.clone(),
        optimum: found
            .optimum
            .as_ref()
            .and_then(|o| optimum(sweep, o, found, study.search.tol, &names)),
        fixed_gain_optimum: found.fixed_gain_optimum.clone(),
        acceptable_range: found.acceptable_range,
        per_disturbance_optimum: per_disturbance_optimum(sweep),
        verified: found.verification.as_ref().is_some_and(|v| v.verified),
        verification: found.verification.clone(),
        evaluations: found.evaluations,
        classifications: found.classifications,
        regions: found.regions.clone(),
        search_points: found.search_points.clone(),
        recorded_baseline: study.recorded.as_ref().map(|rec| {
            let model: Vec<_> = sweep
                .baseline
                .per_disturbance
                .iter()
                .map(|d| d.class)
                .collect();
            rec.summary(&model)
        }),
    }
}
