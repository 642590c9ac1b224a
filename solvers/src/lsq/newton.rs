//! Newton refinement of a least-squares minimum to full precision.
//!
//! Gauss-Newton (and Levenberg-Marquardt with a cost-decrease stop) converges only linearly on
//! large-residual problems and stops where the relative decrease of the cost falls below its
//! tolerance, some way above the true minimum. [`NewtonRefinement`] finishes the job: Newton
//! steps with the model's Gauss-Newton matrix plus a correction `S` of the curvature of the
//! residuals that `J^T W J` misses. `S` starts from the caller's estimate (e.g. measured by
//! [`curvature_correction`] on a cheaper copy of the same problem, such as the problem on every
//! `s`-th sample) and is then improved by the secant update of Dennis, Gay and Welsch from the
//! gradients of the steps taken, so the iteration converges superlinearly. Steps are projected
//! onto the box; a coordinate on a bound stays there until the step on the others has become
//! small, and is then released if its gradient points into the box. The run stops when the
//! step, or the next step predicted from the contraction of the last two, is below `xtol`
//! relative to the point: the result does not depend on where the iteration started (to
//! about `xtol`).
//!
//! The refinement never takes a step that raises the cost above round-off: when a step fails
//! (not finite, a higher cost, an indefinite matrix) or the iteration limit is reached it stops
//! at the best point with status [`LmStatus::MaxIterations`], and the caller falls back to the
//! damped driver.
#![allow(clippy::needless_range_loop)] // index loops mirror the formulas in these kernels

use super::LsqError;
use super::lm::{
    GaussNewtonModel, LmOutcome, LmStatus, check_start, cholesky_solve, secant_update,
};

/// Relative finite-difference step of [`curvature_correction`].
const FD_STEP: f64 = 1e-6;

/// The Hessian of the cost at `x` minus the model's Gauss-Newton matrix there (row-major
/// `n x n`, symmetric): forward differences of the exact gradient with steps
/// `1e-6 max(|x_j|, typical_j)` (backward where the box ends; a coordinate whose box is
/// thinner than the step gets zero rows and columns). `None` when the model cannot be
/// evaluated at `x` or a neighbour. The model is left at `x`.
pub fn curvature_correction<M: GaussNewtonModel + ?Sized>(
    model: &mut M,
    x: &[f64],
    lower: &[f64],
    upper: &[f64],
    typical: &[f64],
) -> Option<Vec<f64>> {
    let n = model.dim();
    if [x.len(), lower.len(), upper.len(), typical.len()] != [n; 4] {
        return None;
    }
    model.cost(x).filter(|f| f.is_finite())?;
    let (mut g0, mut h0) = (vec![0.0; n], vec![0.0; n * n]);
    model.linearise(&mut g0, &mut h0);
    let (mut g, mut h) = (vec![0.0; n], vec![0.0; n * n]);
    let mut hfd = vec![0.0; n * n];
    let mut used = vec![false; n];
    let mut xp = x.to_vec();
    for j in 0..n {
        let e = FD_STEP * x[j].abs().max(typical[j].abs());
        xp[j] = if x[j] + e <= upper[j] {
            x[j] + e
        } else {
            x[j] - e
        };
        let d = xp[j] - x[j];
        if xp[j] < lower[j] || d == 0.0 || !d.is_finite() {
            xp[j] = x[j];
            continue;
        }
        let ok = model.cost(&xp).is_some_and(f64::is_finite);
        xp[j] = x[j];
        if !ok {
            let _ = model.cost(x);
            return None;
        }
        model.linearise(&mut g, &mut h);
        for i in 0..n {
            hfd[i * n + j] = (g[i] - g0[i]) / d;
        }
        used[j] = true;
    }
    model.cost(x)?;
    let mut s = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            if used[i] && used[j] {
                s[i * n + j] = 0.5 * (hfd[i * n + j] + hfd[j * n + i]) - h0[i * n + j];
            }
        }
    }
    s.iter().all(|v| v.is_finite()).then_some(s)
}

/// Newton steps with the Gauss-Newton matrix plus a secant-updated correction (see the module
/// notes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonRefinement {
    /// Most Newton steps (default 12).
    pub max_iterations: usize,
    /// Converged when a step, or the next one predicted from the last two, is at most
    /// `xtol * (|x_i| + xtol)` in every coordinate (default 1e-10).
    pub xtol: f64,
}

impl Default for NewtonRefinement {
    fn default() -> Self {
        Self {
            max_iterations: 12,
            xtol: 1e-10,
        }
    }
}

impl NewtonRefinement {
    /// Refines `x0` (projected into the box) starting from the correction `s` (row-major
    /// `n x n`).
    /// Converged runs end with [`LmStatus::StepTolerance`], [`LmStatus::BoundStationary`] or
    /// [`LmStatus::ZeroResidual`]; [`LmStatus::MaxIterations`] means the refinement stopped
    /// early (see the module notes); [`LmStatus::NotFinite`] that the start cannot be
    /// evaluated. On return the model's current point is the returned `x`.
    pub fn refine<M: GaussNewtonModel + ?Sized>(
        &self,
        model: &mut M,
        x0: &[f64],
        lower: &[f64],
        upper: &[f64],
        s: &[f64],
    ) -> Result<LmOutcome, LsqError> {
        let n = model.dim();
        check_start(n, x0, lower, upper)?;
        if s.len() != n * n {
            return Err(LsqError::Dimension {
                what: "correction",
                expected: n * n,
                found: s.len(),
            });
        }
        let mut x: Vec<f64> = (0..n).map(|i| x0[i].clamp(lower[i], upper[i])).collect();
        let mut out = LmOutcome {
            x: Vec::new(),
            cost: f64::INFINITY,
            status: LmStatus::NotFinite,
            iterations: 0,
            evaluations: 1,
        };
        let Some(mut f) = model.cost(&x).filter(|f| f.is_finite()) else {
            out.x = x;
            return Ok(out);
        };
        let mut st = State::new(n, s, model.cost_floor(), f);
        model.linearise(&mut st.g, &mut st.h);
        // Bounds with an inward gradient are released once the step on the others is small.
        let mut release = false;
        let mut last_step = f64::INFINITY;
        out.status = loop {
            if f <= st.floor {
                break LmStatus::ZeroResidual;
            }
            if out.iterations >= self.max_iterations {
                break LmStatus::MaxIterations;
            }
            let (nf, releasable) = st.free_set(&x, lower, upper, release);
            if nf == 0 {
                if releasable {
                    release = true;
                    continue;
                }
                break LmStatus::BoundStationary;
            }
            out.iterations += 1;
            if !st.newton_point(&x, lower, upper, nf) {
                break LmStatus::MaxIterations;
            }
            let step = (0..n)
                .map(|i| (st.xt[i] - x[i]).abs() / (x[i].abs() + self.xtol))
                .fold(0.0, f64::max);
            out.evaluations += 1;
            let ft = model.cost(&st.xt).filter(|v| v.is_finite());
            if !ft.is_some_and(|ft| ft <= f + st.noise) {
                out.evaluations += 1;
                // Restore the model at the best point; it was finite there.
                let _ = model.cost(&x);
                break LmStatus::MaxIterations;
            }
            for i in 0..n {
                st.step[i] = st.xt[i] - x[i];
            }
            x.copy_from_slice(&st.xt);
            f = ft.map_or(f, |ft| ft.min(f));
            // The next step is about `step * step / last_step` while the steps contract.
            let converged = step <= self.xtol
                || (last_step.is_finite()
                    && step < 0.5 * last_step
                    && step * step <= self.xtol * last_step);
            if converged && (release || !releasable) {
                break LmStatus::StepTolerance;
            }
            release = converged;
            last_step = if converged { f64::INFINITY } else { step };
            st.g_old.copy_from_slice(&st.g);
            model.linearise(&mut st.g, &mut st.h);
            secant_update(&mut st.s, &st.h, &st.step, &st.g, &st.g_old, n);
        };
        out.x = x;
        out.cost = f;
        Ok(out)
    }
}

/// The work vectors of a refinement.
struct State {
    n: usize,
    floor: f64,
    /// Cost differences below this are round-off of the cost itself.
    noise: f64,
    g: Vec<f64>,
    g_old: Vec<f64>,
    h: Vec<f64>,
    s: Vec<f64>,
    a: Vec<f64>,
    rhs: Vec<f64>,
    free: Vec<usize>,
    xt: Vec<f64>,
    step: Vec<f64>,
}

impl State {
    fn new(n: usize, s: &[f64], floor: f64, f: f64) -> Self {
        Self {
            n,
            floor,
            noise: 64.0 * floor + 4.0 * f64::EPSILON * f,
            g: vec![0.0; n],
            g_old: vec![0.0; n],
            h: vec![0.0; n * n],
            s: s.to_vec(),
            a: vec![0.0; n * n],
            rhs: vec![0.0; n],
            free: vec![0; n],
            xt: vec![0.0; n],
            step: vec![0.0; n],
        }
    }

    /// The free coordinates (off the bounds; with `release` also those on a bound whose
    /// gradient points into the box), and whether some bound could be released.
    fn free_set(
        &mut self,
        x: &[f64],
        lower: &[f64],
        upper: &[f64],
        release: bool,
    ) -> (usize, bool) {
        let (mut nf, mut releasable) = (0, false);
        for i in 0..self.n {
            let at_low = x[i] <= lower[i];
            let at_high = x[i] >= upper[i];
            let inward = (at_low && self.g[i] < 0.0) || (at_high && self.g[i] > 0.0);
            let on_bound = at_low || at_high;
            releasable |= on_bound && inward;
            if !on_bound || (inward && release) {
                self.free[nf] = i;
                nf += 1;
            }
        }
        (nf, releasable)
    }

    /// The Newton point `xt` on the free coordinates (projected onto the box); `false` when
    /// the matrix is not positive definite there.
    fn newton_point(&mut self, x: &[f64], lower: &[f64], upper: &[f64], nf: usize) -> bool {
        let n = self.n;
        for ia in 0..nf {
            let i = self.free[ia];
            for ib in 0..nf {
                let j = self.free[ib];
                self.a[ia * nf + ib] = self.h[i * n + j] + self.s[i * n + j];
            }
            self.rhs[ia] = -self.g[i];
        }
        if !cholesky_solve(&mut self.a[..nf * nf], nf, &mut self.rhs[..nf]) {
            return false;
        }
        self.xt.copy_from_slice(x);
        for ia in 0..nf {
            let i = self.free[ia];
            self.xt[i] = (x[i] + self.rhs[ia]).clamp(lower[i], upper[i]);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::super::lm::{DenseResiduals, LevenbergMarquardt, LmSettings, ResidualProblem};
    use super::*;

    /// Large-residual fit of `y = e^{k t}` (plus a free offset `b`) to data it cannot match.
    struct Mismatch {
        t: Vec<f64>,
    }
    impl ResidualProblem for Mismatch {
        fn n_params(&self) -> usize {
            2
        }
        fn n_residuals(&self) -> usize {
            self.t.len()
        }
        fn residuals(&self, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool {
            let m = self.t.len();
            for (i, &t) in self.t.iter().enumerate() {
                r[i] = (x[0] * t).exp() + x[1] - (1.0 + (3.0 * t).cos()) * 0.5 - 0.3 * t;
            }
            if let Some(j) = jac {
                for (i, &t) in self.t.iter().enumerate() {
                    j[i] = t * (x[0] * t).exp();
                    j[m + i] = 1.0;
                }
            }
            true
        }
    }

    fn model() -> DenseResiduals<Mismatch> {
        let t: Vec<f64> = (0..60).map(|i| i as f64 * 0.05).collect();
        DenseResiduals::new(Mismatch { t }, None).unwrap()
    }

    /// The exact gradient of the cost by central differences of the cost.
    fn fd_gradient(m: &mut DenseResiduals<Mismatch>, x: &[f64]) -> [f64; 2] {
        let mut g = [0.0; 2];
        for j in 0..2 {
            let e = 1e-6;
            let (mut p, mut q) = (x.to_vec(), x.to_vec());
            p[j] += e;
            q[j] -= e;
            g[j] = (m.cost(&p).unwrap() - m.cost(&q).unwrap()) / (2.0 * e);
        }
        g
    }

    #[test]
    fn refinement_reaches_the_minimum_from_a_loose_lm_stop_in_few_steps() {
        let inf = f64::INFINITY;
        let (lo, hi) = ([-5.0, -inf], [5.0, inf]);
        let mut m = model();
        let loose = LevenbergMarquardt::new(LmSettings {
            ftol: 1e-4,
            ..LmSettings::default()
        })
        .unwrap();
        let start = loose.minimise(&mut m, &[0.5, 0.0], &lo, &hi).unwrap();
        let s = curvature_correction(&mut m, &start.x, &lo, &hi, &[1.0, 1.0]).unwrap();
        let out = NewtonRefinement::default()
            .refine(&mut m, &start.x, &lo, &hi, &s)
            .unwrap();
        assert_eq!(out.status, LmStatus::StepTolerance, "{out:?}");
        assert!(out.iterations <= 6, "{out:?}");
        assert!(out.cost <= start.cost);
        // The tight minimum of a plain LM run with a tiny tolerance.
        let tight = LevenbergMarquardt::new(LmSettings {
            ftol: 1e-15,
            xtol: 1e-15,
            max_iterations: 1000,
            ..LmSettings::default()
        })
        .unwrap();
        let mut m2 = model();
        let best = tight.minimise(&mut m2, &[0.5, 0.0], &lo, &hi).unwrap();
        for j in 0..2 {
            assert!((out.x[j] - best.x[j]).abs() < 1e-8, "{out:?} {best:?}");
        }
        let g = fd_gradient(&mut m, &out.x);
        assert!(g[0].abs() < 1e-7 && g[1].abs() < 1e-7, "gradient {g:?}");
        // From another start close by, the same point to round-off (path independence).
        let other = NewtonRefinement::default()
            .refine(&mut m, &[out.x[0] + 0.01, out.x[1] - 0.02], &lo, &hi, &s)
            .unwrap();
        assert!((other.x[0] - out.x[0]).abs() < 1e-11, "{other:?} {out:?}");
        assert!((other.x[1] - out.x[1]).abs() < 1e-11, "{other:?} {out:?}");
    }

    #[test]
    fn active_bound_stays_and_bad_corrections_stop_early() {
        let inf = f64::INFINITY;
        // The unconstrained minimum has k > -0.1: the bound k <= -0.5 is active.
        let (lo, hi) = ([-5.0, -inf], [-0.5, inf]);
        let mut m = model();
        // As the fits use it: a loose LM stop inside the box first, then the refinement (at
        // the raw point (-0.6, 0) the Newton matrix is indefinite and no step is taken).
        let loose = LevenbergMarquardt::new(LmSettings {
            ftol: 1e-4,
            ..LmSettings::default()
        })
        .unwrap();
        let start = loose.minimise(&mut m, &[-0.6, 0.0], &lo, &hi).unwrap();
        let s = curvature_correction(&mut m, &start.x, &lo, &hi, &[1.0, 1.0]).unwrap();
        let out = NewtonRefinement::default()
            .refine(&mut m, &start.x, &lo, &hi, &s)
            .unwrap();
        assert!(out.status.is_converged(), "{out:?}");
        assert_eq!(out.x[0], -0.5);
        let g = fd_gradient(&mut m, &out.x);
        assert!(g[1].abs() < 1e-7 && g[0] < 0.0, "{g:?}");
        // A correction that makes the matrix indefinite: no step is taken.
        let bad = vec![-1e6, 0.0, 0.0, -1e6];
        let out = NewtonRefinement::default()
            .refine(&mut m, &[-0.6, 0.0], &lo, &hi, &bad)
            .unwrap();
        assert_eq!(out.status, LmStatus::MaxIterations);
        assert_eq!(out.x, vec![-0.6, 0.0]);
        assert!(
            NewtonRefinement::default()
                .refine(&mut m, &[-0.6, 0.0], &lo, &hi, &[0.0])
                .is_err()
        );
    }
}
