//! The stability-boundary stage: where, along the first parameter (the others at their
//! baseline), the linearised closed loop with the fixed controller changes stability. Costs no
//! simulation; the search uses the boundaries to bracket the admissible interval for free.

use solvers::optim::bisect_sign;

use super::STABILITY_TOL;
use super::evaluate::StudyRunner;

/// Scan resolution over the bounds.
pub const SCAN_POINTS: usize = 400;

/// Where the linearised loop changes stability (`stability`) and where its decay rate crosses
/// `min_decay` (`decay`), increasing (one-parameter studies only; empty otherwise). One scan of
/// the spectral abscissa gives both.
pub fn boundaries(r: &StudyRunner<'_>, min_decay: f64) -> (Vec<f64>, Vec<f64>) {
    let study = r.study;
    if study.params.len() != 1 {
        return (Vec::new(), Vec::new());
    }
    let (lo, hi) = study.params[0].bounds;
    let sa = |x: f64| r.abscissa_at(&[x]);
    let at = |i: usize| lo + (hi - lo) * i as f64 / SCAN_POINTS as f64;
    let samples: Vec<f64> = (0..=SCAN_POINTS).map(|i| sa(at(i))).collect();
    let crossings = |level: f64| {
        let f = |x: f64| sa(x) - level;
        let mut out = Vec::new();
        for i in 1..=SCAN_POINTS {
            let (prev, v) = (samples[i - 1] - level, samples[i] - level);
            if prev.is_finite()
                && v.is_finite()
                && prev.signum() != v.signum()
                && let Some(b) = bisect_sign(f, at(i - 1), at(i), 1e-10 * (hi - lo).max(1.0))
            {
                out.push(b);
            }
        }
        out
    };
    let stability = crossings(STABILITY_TOL);
    let decay = if min_decay > 0.0 {
        crossings(-min_decay)
    } else {
        stability.clone()
    };
    (stability, decay)
}
