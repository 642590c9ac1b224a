//! The assembly stage: the result document of one study from the stages' states.

use super::STABILITY_TOL;
use super::evaluate::{EvalPoint, StudyRunner};
use super::result::{Baseline, DisturbanceOptimum, Optimum, StudyResult, SweepRow};
use super::sweep::{Admissibility, Sweep};
use super::verify::Verification;
use crate::components::Suggestion;

/// What the stages after the sweep produced.
#[derive(Debug, Clone, Default)]
pub struct Found {
    /// Stability boundaries.
    pub boundaries: Vec<f64>,
    /// The best admissible point (sweep or search).
    pub optimum: Option<EvalPoint>,
    /// How it was found.
    pub method: String,
    /// The admissible interval (one parameter).
    pub admissible_interval: Option<[f64; 2]>,
    /// The acceptable range (one parameter).
    pub acceptable_range: Option<[f64; 2]>,
    /// Candidates evaluated (sweep and search).
    pub evaluations: usize,
    /// Step 3's ranking for the baseline class.
    pub suggestions: Vec<Suggestion>,
    /// The verification stage.
    pub verification: Option<Verification>,
}

/// A sweep row (Table 5 style).
pub fn row(p: &EvalPoint, adm: &Admissibility) -> SweepRow {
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
    }
}

fn pct(base: f64, v: f64) -> f64 {
    if base.abs() > 0.0 {
        100.0 * (base - v) / base
    } else {
        0.0
    }
}

fn optimum(sweep: &Sweep, o: &EvalPoint, method: &str) -> Option<Optimum> {
    let b = &sweep.baseline;
    Some(Optimum {
        value: o.values[0],
        values: o.values.clone(),
        j: o.j_mean?,
        reduction_pct: pct(b.j_mean?, o.j_mean?),
        rms_u: o.rms_u?,
        rms_u_reduction_pct: pct(b.rms_u?, o.rms_u?),
        class: o.class,
        method: method.to_string(),
        j_codesign: o.j_codesign,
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
            (r.until >= super::Stage::Classify).then(|| cl.rule.clone()),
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
    }
}

/// The study's result document.
pub fn assemble(r: &StudyRunner<'_>, sweep: &Sweep, found: &Found) -> StudyResult {
    let study = r.study;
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
        sweep: sweep.points.iter().map(|p| row(p, adm)).collect(),
        stability_boundaries: found.boundaries.clone(),
        admissible_interval: found.admissible_interval,
        optimum: found
            .optimum
            .as_ref()
            .and_then(|o| optimum(sweep, o, &found.method)),
        acceptable_range: found.acceptable_range,
        per_disturbance_optimum: per_disturbance_optimum(sweep),
        verified: found.verification.as_ref().is_some_and(|v| v.verified),
        verification: found.verification.clone(),
        evaluations: found.evaluations,
    }
}
