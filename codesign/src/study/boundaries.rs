//! The stability-boundary stage: where, along the first parameter (the others at their
//! baseline), the linearised closed loop with the fixed controller changes stability. Costs no
//! simulation; the search uses the boundaries to bracket the admissible interval for free.

use rayon::prelude::*;
use solvers::optim::bisect_sign;

use super::STABILITY_TOL;
use super::evaluate::StudyRunner;
use crate::stage_times::StageClock;

/// Scan resolution over the bounds, for plants of up to [`SCAN_FULL_STATES`] states.
pub const SCAN_POINTS: usize = 400;
/// The largest plant scanned at [`SCAN_POINTS`]; past it the scan thins as `n^-3` (each point is
/// an `n x n` eigenvalue problem), down to [`MIN_SCAN_POINTS`]: the scan's cost stays about that
/// of a 64-state plant, and a 200-state chain's study is not spent on 401 eigenvalue problems.
pub const SCAN_FULL_STATES: usize = 64;
/// The coarsest scan.
pub const MIN_SCAN_POINTS: usize = 64;

/// The scan resolution for a plant of `states` states.
pub fn scan_points(states: usize) -> usize {
    if states <= SCAN_FULL_STATES {
        return SCAN_POINTS;
    }
    let ratio = SCAN_FULL_STATES as f64 / states as f64;
    ((SCAN_POINTS as f64 * ratio.powi(3)) as usize).max(MIN_SCAN_POINTS)
}

/// Where the linearised loop changes stability (`stability`) and where its decay rate crosses
/// `min_decay` (`decay`), increasing (one-parameter studies only; empty otherwise). One scan of
/// the spectral abscissa gives both. The scan points, and then the brackets, are evaluated in
/// parallel (each is one eigenvalue problem, independent of the others, so the result does not
/// depend on the thread count): for a plant of a few hundred states they are most of a study's
/// linear analysis.
pub fn boundaries(r: &StudyRunner<'_>, min_decay: f64) -> (Vec<f64>, Vec<f64>) {
    let study = r.study;
    if study.params.len() != 1 {
        return (Vec::new(), Vec::new());
    }
    let (lo, hi) = study.params[0].bounds;
    // timed as the margins stage, point by point (summed over the threads)
    let clock = r.cache.times();
    let sa = |x: f64| clock.time(StageClock::Margins, || r.abscissa_at(&[x]));
    let points = scan_points(r.problem.plant.nx());
    let at = |i: usize| lo + (hi - lo) * i as f64 / points as f64;
    let samples: Vec<f64> = (0..=points).into_par_iter().map(|i| sa(at(i))).collect();
    let crossings = |level: f64| {
        let f = |x: f64| sa(x) - level;
        let brackets: Vec<usize> = (1..=points)
            .filter(|&i| {
                let (prev, v) = (samples[i - 1] - level, samples[i] - level);
                prev.is_finite() && v.is_finite() && prev.signum() != v.signum()
            })
            .collect();
        brackets
            .into_par_iter()
            .filter_map(|i| bisect_sign(f, at(i - 1), at(i), 1e-10 * (hi - lo).max(1.0)))
            .collect::<Vec<f64>>()
    };
    if min_decay > 0.0 {
        rayon::join(|| crossings(STABILITY_TOL), || crossings(-min_decay))
    } else {
        let stability = crossings(STABILITY_TOL);
        (stability.clone(), stability)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scan_thins_past_64_states_as_the_cube() {
        assert_eq!(scan_points(4), SCAN_POINTS);
        assert_eq!(scan_points(SCAN_FULL_STATES), SCAN_POINTS);
        // 400 (64/80)^3 = 204.8
        assert_eq!(scan_points(80), 204);
        assert_eq!(scan_points(2 * SCAN_FULL_STATES), MIN_SCAN_POINTS);
        assert_eq!(scan_points(200), MIN_SCAN_POINTS);
        assert_eq!(scan_points(512), MIN_SCAN_POINTS);
    }
}
