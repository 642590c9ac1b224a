//! The stability-boundary stage: where, along the first parameter (the others at their
//! baseline), the linearised closed loop with the fixed controller changes stability. Costs no
//! simulation; the search uses the boundaries to bracket the admissible interval for free.

use solvers::optim::bisect_sign;

use super::STABILITY_TOL;
use super::evaluate::StudyRunner;

/// Scan resolution over the bounds.
pub const SCAN_POINTS: usize = 400;

/// The boundaries, increasing (one-parameter studies only; empty otherwise).
pub fn stability_boundaries(r: &StudyRunner<'_>) -> Vec<f64> {
    let study = r.study;
    if study.params.len() != 1 {
        return Vec::new();
    }
    let (lo, hi) = study.params[0].bounds;
    let c = &r.problem.controller;
    let f = |x: f64| r.spectral_abscissa(&[x], c) - STABILITY_TOL;
    let at = |i: usize| lo + (hi - lo) * i as f64 / SCAN_POINTS as f64;
    let mut out = Vec::new();
    let mut prev = f(lo);
    for i in 1..=SCAN_POINTS {
        let x = at(i);
        let v = f(x);
        if prev.is_finite()
            && v.is_finite()
            && prev.signum() != v.signum()
            && let Some(b) = bisect_sign(f, at(i - 1), x, 1e-10 * (hi - lo).max(1.0))
        {
            out.push(b);
        }
        prev = v;
    }
    out
}
