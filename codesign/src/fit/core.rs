//! The steps shared by [`super::classify`] and [`super::classify_record`]: the window's time
//! scales and boxes, the fits of every family variant, and the ranking of the families.

use rayon::prelude::*;

use super::basis::Grid;
use super::error::FitError;
use super::family::{Family, Hints, Scales, Variant, template};
use super::fitter::{Options, Scratch, Stage, VariantFit, fit_variant};
use super::settings::FitSettings;

/// A window's grid and the scales that set the families' boxes.
#[derive(Debug, Clone)]
pub(crate) struct Frame {
    pub grid: Grid,
    pub n: usize,
    /// Median sample spacing.
    pub dt: f64,
    /// The normalisation divisor (1 without normalisation).
    pub scale: f64,
    pub scales: Scales,
}

impl Frame {
    /// Checks the window (enough samples, `q` not constant) and resolves the scales.
    pub fn new(t: &[f64], q: &[f64], s: &FitSettings) -> Result<Self, FitError> {
        let n = t.len();
        if n < s.min_samples {
            return Err(FitError::TooFewSamples {
                found: n,
                needed: s.min_samples,
            });
        }
        let (qmin, qmax) = q
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let qpeak = qmin.abs().max(qmax.abs());
        if qmax - qmin <= 1e-12 * qpeak {
            return Err(FitError::ConstantSignal { column: "q" });
        }
        let scale = if s.normalise { qpeak } else { 1.0 };
        let grid = Grid::new(t);
        let span = grid.span();
        let mut spacings: Vec<f64> = grid.t.windows(2).map(|w| w[1] - w[0]).collect();
        let mid = spacings.len() / 2;
        let dt = *spacings.select_nth_unstable_by(mid, f64::total_cmp).1;
        let w_min = s.w_min.unwrap_or(std::f64::consts::PI / span);
        let delta = s.delta.unwrap_or(1.0 / span);
        let scales = Scales {
            span,
            dt,
            w_min,
            w_max: std::f64::consts::PI / dt,
            delta,
            decay_max: 1.0 / dt,
            growth_max: 30.0 / span,
        };
        if w_min >= scales.w_max {
            return Err(FitError::Setting {
                name: "w_min",
                reason: format!(
                    "{w_min} rad/s is not below the Nyquist frequency {}",
                    scales.w_max
                ),
            });
        }
        if delta >= 0.5 * scales.decay_max {
            return Err(FitError::Setting {
                name: "delta",
                reason: format!("{delta} 1/s is too large for the sample spacing"),
            });
        }
        Ok(Self {
            grid,
            n,
            dt,
            scale,
            scales,
        })
    }
}

/// Zero-crossing frequency of `q` with a hysteresis band `+- threshold`.
pub(crate) fn crossing_frequency(t: &[f64], q: &[f64], threshold: f64) -> Option<f64> {
    let mut state = 0i8;
    let mut times = Vec::new();
    for (i, &v) in q.iter().enumerate() {
        let s = if v > threshold {
            1
        } else if v < -threshold {
            -1
        } else {
            0
        };
        if s != 0 && s != state {
            if state != 0 {
                times.push(t[i]);
            }
            state = s;
        }
    }
    (times.len() >= 2).then(|| {
        let dt = times[times.len() - 1] - times[0];
        std::f64::consts::PI * (times.len() - 1) as f64 / dt
    })
}

/// The best variant of one family and the work spent on all of its variants.
#[derive(Debug, Clone)]
pub(crate) struct FamilyRun {
    pub family: Family,
    pub fit: VariantFit,
    pub evaluations: usize,
    pub iterations: usize,
}

/// The selected families in [`Family::ALL`] order.
pub(crate) fn selected(s: &FitSettings) -> Vec<Family> {
    Family::ALL
        .iter()
        .copied()
        .filter(|f| s.families.contains(f))
        .collect()
}

/// Fits every selected family variant to `fine` (ranking the starts on a decimated copy on
/// long records) and keeps the best variant of each family.
pub(crate) fn fit_families(
    frame: &Frame,
    s: &FitSettings,
    hints: &Hints,
    fine: &Stage,
    scan: usize,
) -> Vec<FamilyRun> {
    let (n, dt) = (frame.n, frame.dt);
    let stride = if let Some(by_count) = n.checked_div(s.coarse_samples) {
        let by_freq = hints.w_crossings.map_or(usize::MAX, |w| {
            ((2.0 * std::f64::consts::PI / w) / (16.0 * dt)) as usize
        });
        by_count.min(by_freq).max(1)
    } else {
        1
    };
    let coarse = (stride >= 2).then(|| fine.decimate(stride));
    let options = Options {
        starts: s.starts,
        max_iterations: s.max_iterations,
        tolerance: s.tolerance,
        scan,
    };
    let families = selected(s);
    let jobs: Vec<(Family, Variant)> = families
        .iter()
        .flat_map(|&f| {
            template(f)
                .variants()
                .iter()
                .copied()
                .filter(|&v| v == Variant::Stable || s.include_unstable)
                .map(move |v| (f, v))
        })
        .collect();
    // Work vectors go from one fit to the next on a thread (their contents never matter).
    let run = |scratch: &mut Scratch, &(f, v): &(Family, Variant)| {
        fit_variant(
            template(f),
            v,
            &frame.scales,
            hints,
            fine,
            coarse.as_ref(),
            &options,
            scratch,
        )
    };
    let results: Vec<VariantFit> = if s.parallel {
        jobs.par_iter().map_init(Scratch::default, run).collect()
    } else {
        let mut scratch = Scratch::default();
        jobs.iter().map(|j| run(&mut scratch, j)).collect()
    };
    families
        .iter()
        .map(|&f| {
            let mut best: Option<&VariantFit> = None;
            let (mut evaluations, mut iterations) = (0, 0);
            for (j, r) in jobs.iter().zip(&results) {
                if j.0 == f {
                    evaluations += r.evaluations;
                    iterations += r.iterations;
                    if best.is_none_or(|b| r.cost < b.cost) {
                        best = Some(r);
                    }
                }
            }
            FamilyRun {
                family: f,
                fit: best.expect("every family has a variant").clone(),
                evaluations,
                iterations,
            }
        })
        .collect()
}

/// Indices of `scores` (with parameter counts `k`) from best to worst: lower score first,
/// ties to fewer parameters, then to Table 1's order.
pub(crate) fn ranking(scores: &[f64], k: &[usize]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..scores.len()).collect();
    idx.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(k[a].cmp(&k[b])));
    idx
}
