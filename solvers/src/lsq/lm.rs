//! Levenberg-Marquardt with box bounds (projection plus an active set).
//!
//! The driver follows Nielsen's damping update (H. B. Nielsen, "Damping parameter in Marquardt's
//! method", IMM-REP-1999-05) with Moré's diagonal scaling (the running maximum of the
//! Gauss-Newton diagonal). Each trial step solves `(H + mu D) s = -g` on the free coordinates,
//! is projected onto the box, and is accepted when the gain ratio of actual to predicted
//! reduction is positive. A coordinate sitting on a bound whose gradient points out of the box
//! is frozen for that step, so iterates slide along active bounds.
//!
//! On large-residual problems Gauss-Newton converges only linearly, because `J^T W J` misses
//! the curvature of the residuals. With [`LmSettings::secant`] on, the driver adds a secant
//! estimate `S` of the missing term (the structured update of Dennis, Gay and Welsch,
//! "An adaptive nonlinear least-squares algorithm", ACM TOMS 7, 1981, in its
//! Powell-symmetric-Broyden form with their sizing factor) and steps with `H + S`.
#![allow(clippy::needless_range_loop)] // index loops mirror the formulas in these kernels

use super::LsqError;

/// A least-squares model seen through its cost, gradient and Gauss-Newton matrix.
///
/// `cost(x)` makes `x` the model's current point; `linearise` then reports the gradient
/// `J^T W r` and the Gauss-Newton matrix `J^T W J` (row-major, `dim x dim`) at that point.
/// The driver calls `linearise` only right after a successful `cost`.
pub trait GaussNewtonModel {
    /// Number of parameters.
    fn dim(&self) -> usize;
    /// The cost `1/2 sum w_i r_i^2` at `x`, or `None` if the model cannot be evaluated there.
    fn cost(&mut self, x: &[f64]) -> Option<f64>;
    /// Gradient and Gauss-Newton matrix at the point of the last successful [`Self::cost`].
    fn linearise(&mut self, grad: &mut [f64], gn: &mut [f64]);
    /// A cost at or below which the residual counts as zero (exact fit); default 0.
    fn cost_floor(&self) -> f64 {
        0.0
    }
}

/// A problem given by its residual vector and Jacobian.
pub trait ResidualProblem {
    /// Number of parameters `p`.
    fn n_params(&self) -> usize;
    /// Number of residuals `m`.
    fn n_residuals(&self) -> usize;
    /// Fills `r` (length `m`) and, when asked, the Jacobian `dr/dx` column-major (`jac[j * m + i]`).
    /// Returns `false` if the residuals cannot be evaluated at `x`.
    fn residuals(&self, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool;
}

/// Adapts a [`ResidualProblem`] (with optional weights `w_i >= 0`) to a [`GaussNewtonModel`].
#[derive(Debug, Clone)]
pub struct DenseResiduals<P> {
    problem: P,
    weights: Option<Vec<f64>>,
    r: Vec<f64>,
    jac: Vec<f64>,
}

impl<P: ResidualProblem> DenseResiduals<P> {
    /// Wraps `problem`; `weights`, when given, must have one non-negative finite entry per residual.
    pub fn new(problem: P, weights: Option<Vec<f64>>) -> Result<Self, LsqError> {
        let m = problem.n_residuals();
        let p = problem.n_params();
        if let Some(w) = &weights {
            if w.len() != m {
                return Err(LsqError::Dimension {
                    what: "weights",
                    expected: m,
                    found: w.len(),
                });
            }
            if w.iter().any(|v| !v.is_finite() || *v < 0.0) {
                return Err(LsqError::Setting {
                    name: "weights",
                    reason: "must be finite and non-negative",
                });
            }
        }
        Ok(Self {
            problem,
            weights,
            r: vec![0.0; m],
            jac: vec![0.0; m * p],
        })
    }

    /// The wrapped problem.
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// Residuals at the current point.
    pub fn residuals(&self) -> &[f64] {
        &self.r
    }
}

impl<P: ResidualProblem> GaussNewtonModel for DenseResiduals<P> {
    fn dim(&self) -> usize {
        self.problem.n_params()
    }

    fn cost(&mut self, x: &[f64]) -> Option<f64> {
        if !self.problem.residuals(x, &mut self.r, Some(&mut self.jac)) {
            return None;
        }
        let c = match &self.weights {
            Some(w) => 0.5 * self.r.iter().zip(w).map(|(r, w)| w * r * r).sum::<f64>(),
            None => 0.5 * self.r.iter().map(|r| r * r).sum::<f64>(),
        };
        c.is_finite().then_some(c)
    }

    fn linearise(&mut self, grad: &mut [f64], gn: &mut [f64]) {
        let m = self.r.len();
        let p = self.problem.n_params();
        let w = |i: usize| self.weights.as_ref().map_or(1.0, |w| w[i]);
        for a in 0..p {
            let ja = &self.jac[a * m..(a + 1) * m];
            grad[a] = (0..m).map(|i| w(i) * ja[i] * self.r[i]).sum();
            for b in a..p {
                let jb = &self.jac[b * m..(b + 1) * m];
                let v = (0..m).map(|i| w(i) * ja[i] * jb[i]).sum();
                gn[a * p + b] = v;
                gn[b * p + a] = v;
            }
        }
    }
}

/// Settings of [`LevenbergMarquardt`].
#[derive(Debug, Clone, PartialEq)]
pub struct LmSettings {
    /// Maximum number of accepted-or-rejected trial steps (default 100).
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by at most `ftol * cost` (default 1e-12).
    pub ftol: f64,
    /// Stop when a step is at most `xtol * (max|x_i| + xtol)` in every coordinate (default 1e-10).
    pub xtol: f64,
    /// Initial damping relative to the largest Gauss-Newton diagonal entry (default 1e-3).
    pub initial_damping: f64,
    /// Augment the Gauss-Newton matrix with a secant estimate of the residual curvature
    /// (default true; speeds up large-residual problems).
    pub secant: bool,
}

impl Default for LmSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            ftol: 1e-12,
            xtol: 1e-10,
            initial_damping: 1e-3,
            secant: true,
        }
    }
}

impl LmSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), LsqError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if self.max_iterations == 0 {
            return Err(LsqError::Setting {
                name: "max_iterations",
                reason: "must be at least 1",
            });
        }
        if !pos(self.ftol) || !pos(self.xtol) || !pos(self.initial_damping) {
            return Err(LsqError::Setting {
                name: "ftol/xtol/initial_damping",
                reason: "must be finite and positive",
            });
        }
        Ok(())
    }
}

/// Why [`LevenbergMarquardt::minimise`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LmStatus {
    /// The relative cost reduction fell below `ftol`.
    CostTolerance,
    /// The step fell below `xtol`.
    StepTolerance,
    /// Every coordinate is on a bound with the gradient pointing outward.
    BoundStationary,
    /// The cost reached the model's zero-residual floor.
    ZeroResidual,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The model could not be evaluated at the start point.
    NotFinite,
}

impl LmStatus {
    /// Whether the status is a convergence criterion (not a limit or a failure).
    pub fn is_converged(self) -> bool {
        !matches!(self, LmStatus::MaxIterations | LmStatus::NotFinite)
    }
}

/// Result of a Levenberg-Marquardt run.
#[derive(Debug, Clone, PartialEq)]
pub struct LmOutcome {
    /// Best point found (inside the bounds).
    pub x: Vec<f64>,
    /// Cost at `x` (`1/2 sum w r^2`); infinite when the start could not be evaluated.
    pub cost: f64,
    /// Why the iteration stopped.
    pub status: LmStatus,
    /// Trial steps taken.
    pub iterations: usize,
    /// Cost evaluations (including the start).
    pub evaluations: usize,
}

/// Bounded Levenberg-Marquardt driver; holds only its settings.
#[derive(Debug, Clone, PartialEq)]
pub struct LevenbergMarquardt {
    settings: LmSettings,
}

impl LevenbergMarquardt {
    /// A driver with validated settings.
    pub fn new(settings: LmSettings) -> Result<Self, LsqError> {
        settings.validate()?;
        Ok(Self { settings })
    }

    /// The settings.
    pub fn settings(&self) -> &LmSettings {
        &self.settings
    }

    /// Minimises the model's cost over the box `[lower, upper]` from `x0` (projected into the
    /// box). On return the model's current point is the returned `x`.
    pub fn minimise<M: GaussNewtonModel + ?Sized>(
        &self,
        model: &mut M,
        x0: &[f64],
        lower: &[f64],
        upper: &[f64],
    ) -> Result<LmOutcome, LsqError> {
        let n = model.dim();
        check_start(n, x0, lower, upper)?;
        let s = &self.settings;
        let mut x: Vec<f64> = (0..n).map(|i| x0[i].clamp(lower[i], upper[i])).collect();
        let mut evaluations = 1;
        let Some(mut f) = model.cost(&x).filter(|f| f.is_finite()) else {
            return Ok(LmOutcome {
                x,
                cost: f64::INFINITY,
                status: LmStatus::NotFinite,
                iterations: 0,
                evaluations,
            });
        };
        let floor = model.cost_floor();
        let mut g = vec![0.0; n];
        let mut h = vec![0.0; n * n];
        model.linearise(&mut g, &mut h);
        let mut dscale: Vec<f64> = (0..n).map(|i| h[i * n + i]).collect();
        let hmax = dscale.iter().cloned().fold(0.0, f64::max);
        let mut mu = s.initial_damping * if hmax > 0.0 { hmax } else { 1.0 };
        let mut nu = 2.0;
        let mut model_at_x = true;
        let mut free = vec![0usize; n];
        let mut a = vec![0.0; n * n];
        let mut rhs = vec![0.0; n];
        let mut xt = vec![0.0; n];
        let mut step = vec![0.0; n];
        // Secant correction S and the Gauss-Newton-plus-S matrix the steps use.
        let mut sec = vec![0.0; n * n];
        let mut heff = h.clone();
        let mut g_old = vec![0.0; n];
        let mut iterations = 0;
        let status = 'outer: loop {
            if f <= floor {
                break LmStatus::ZeroResidual;
            }
            for i in 0..n {
                dscale[i] = dscale[i].max(h[i * n + i]);
            }
            let nf = {
                let mut k = 0;
                for i in 0..n {
                    let out_low = x[i] <= lower[i] && g[i] > 0.0;
                    let out_high = x[i] >= upper[i] && g[i] < 0.0;
                    if !(out_low || out_high) {
                        free[k] = i;
                        k += 1;
                    }
                }
                k
            };
            if nf == 0 {
                break LmStatus::BoundStationary;
            }
            loop {
                if iterations >= s.max_iterations {
                    break 'outer LmStatus::MaxIterations;
                }
                iterations += 1;
                for (ia, &i) in free[..nf].iter().enumerate() {
                    for (ib, &j) in free[..nf].iter().enumerate() {
                        a[ia * nf + ib] = heff[i * n + j];
                    }
                    let d = if dscale[i] > 0.0 { dscale[i] } else { 1.0 };
                    a[ia * nf + ia] += mu * d;
                    rhs[ia] = -g[i];
                }
                if !cholesky_solve(&mut a[..nf * nf], nf, &mut rhs[..nf]) {
                    mu *= nu;
                    nu *= 2.0;
                    continue;
                }
                xt.copy_from_slice(&x);
                for (ia, &i) in free[..nf].iter().enumerate() {
                    xt[i] = (x[i] + rhs[ia]).clamp(lower[i], upper[i]);
                }
                let mut smax: f64 = 0.0;
                let mut xmax: f64 = 0.0;
                for i in 0..n {
                    step[i] = xt[i] - x[i];
                    smax = smax.max(step[i].abs());
                    xmax = xmax.max(x[i].abs());
                }
                if smax <= s.xtol * (xmax + s.xtol) {
                    break 'outer LmStatus::StepTolerance;
                }
                let mut pred = 0.0;
                for i in 0..n {
                    let hs: f64 = (0..n).map(|j| heff[i * n + j] * step[j]).sum();
                    pred -= step[i] * (g[i] + 0.5 * hs);
                }
                evaluations += 1;
                model_at_x = false;
                let ft = model.cost(&xt).filter(|v| v.is_finite());
                let accepted = match ft {
                    Some(ft) if pred > 0.0 && ft < f => Some((ft, (f - ft) / pred)),
                    _ => None,
                };
                match accepted {
                    Some((ft, rho)) => {
                        let small = f - ft <= s.ftol * f;
                        x.copy_from_slice(&xt);
                        f = ft;
                        model_at_x = true;
                        if small {
                            // the run ends here: the linearisation at x would go unread
                            break 'outer LmStatus::CostTolerance;
                        }
                        g_old.copy_from_slice(&g);
                        model.linearise(&mut g, &mut h);
                        if s.secant {
                            secant_update(&mut sec, &h, &step, &g, &g_old, n);
                        }
                        for (e, (hv, sv)) in heff.iter_mut().zip(h.iter().zip(&sec)) {
                            *e = hv + sv;
                        }
                        mu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                        nu = 2.0;
                        break;
                    }
                    None => {
                        mu *= nu;
                        nu *= 2.0;
                    }
                }
            }
        };
        if !model_at_x {
            evaluations += 1;
            // Restore the model's current point; it was finite here before.
            let _ = model.cost(&x);
        }
        Ok(LmOutcome {
            x,
            cost: f,
            status,
            iterations,
            evaluations,
        })
    }
}

/// Checks the lengths of a start and its box, the bounds and the start's finiteness.
pub(crate) fn check_start(
    n: usize,
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
) -> Result<(), LsqError> {
    for (what, v) in [("x0", x0), ("lower", lower), ("upper", upper)] {
        if v.len() != n {
            return Err(LsqError::Dimension {
                what,
                expected: n,
                found: v.len(),
            });
        }
    }
    for i in 0..n {
        if lower[i].is_nan() || upper[i].is_nan() || lower[i] > upper[i] {
            return Err(LsqError::Bounds {
                index: i,
                lower: lower[i],
                upper: upper[i],
            });
        }
        if !x0[i].is_finite() {
            return Err(LsqError::NonFiniteStart { index: i });
        }
    }
    Ok(())
}

/// Dennis-Gay-Welsch update of the secant term `S` (row-major `n x n`) after the step `s`, with
/// the new Gauss-Newton matrix `h` and the gradients before and after the step. The target is
/// `(h + S) s = g_new - g_old`; `S` is first shrunk by `min(1, |s^T y#| / |s^T S s|)`.
pub(crate) fn secant_update(
    sec: &mut [f64],
    h: &[f64],
    s: &[f64],
    g_new: &[f64],
    g_old: &[f64],
    n: usize,
) {
    let ss: f64 = s.iter().map(|v| v * v).sum();
    if ss.is_nan() || ss <= 0.0 {
        return;
    }
    // y# = (g_new - g_old) - h s: the change of the gradient the Gauss-Newton model misses.
    let ysh: Vec<f64> = (0..n)
        .map(|i| g_new[i] - g_old[i] - (0..n).map(|j| h[i * n + j] * s[j]).sum::<f64>())
        .collect();
    let sys: f64 = s.iter().zip(&ysh).map(|(a, b)| a * b).sum();
    let ssec: f64 = (0..n)
        .map(|i| s[i] * (0..n).map(|j| sec[i * n + j] * s[j]).sum::<f64>())
        .sum();
    if ssec.abs() > 0.0 {
        let tau = (sys.abs() / ssec.abs()).min(1.0);
        sec.iter_mut().for_each(|v| *v *= tau);
    }
    let r: Vec<f64> = (0..n)
        .map(|i| ysh[i] - (0..n).map(|j| sec[i * n + j] * s[j]).sum::<f64>())
        .collect();
    let rs: f64 = r.iter().zip(s).map(|(a, b)| a * b).sum();
    for i in 0..n {
        for j in 0..n {
            sec[i * n + j] += (r[i] * s[j] + s[i] * r[j]) / ss - rs * s[i] * s[j] / (ss * ss);
        }
    }
    if sec.iter().any(|v| !v.is_finite()) {
        sec.fill(0.0);
    }
}

/// Solves `A x = b` in place for a symmetric positive-definite `A` (row-major `n x n`, lower
/// triangle overwritten by the Cholesky factor). Returns `false` if a pivot is not positive.
pub(crate) fn cholesky_solve(a: &mut [f64], n: usize, b: &mut [f64]) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / d;
        }
    }
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= a[i * n + k] * b[k];
        }
        b[i] = v / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= a[k * n + i] * b[k];
        }
        b[i] = v / a[i * n + i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10 (x2 - x1^2), 1 - x1), minimum (1, 1).
    struct Rosenbrock;
    impl ResidualProblem for Rosenbrock {
        fn n_params(&self) -> usize {
            2
        }
        fn n_residuals(&self) -> usize {
            2
        }
        fn residuals(&self, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool {
            r[0] = 10.0 * (x[1] - x[0] * x[0]);
            r[1] = 1.0 - x[0];
            if let Some(j) = jac {
                j[0] = -20.0 * x[0];
                j[1] = -1.0;
                j[2] = 10.0;
                j[3] = 0.0;
            }
            true
        }
    }

    fn lm() -> LevenbergMarquardt {
        LevenbergMarquardt::new(LmSettings::default()).unwrap()
    }

    #[test]
    fn rosenbrock_unbounded() {
        let mut m = DenseResiduals::new(Rosenbrock, None).unwrap();
        let inf = f64::INFINITY;
        let out = lm()
            .minimise(&mut m, &[-1.2, 1.0], &[-inf, -inf], &[inf, inf])
            .unwrap();
        assert!(out.status.is_converged(), "{out:?}");
        assert!(
            (out.x[0] - 1.0).abs() < 1e-8 && (out.x[1] - 1.0).abs() < 1e-8,
            "{out:?}"
        );
        assert!(out.cost < 1e-20);
    }

    #[test]
    fn rosenbrock_with_active_bound() {
        // With x1 <= 0.5 the constrained minimiser of (1-x1)^2 + 100 (x2-x1^2)^2 is (0.5, 0.25).
        let mut m = DenseResiduals::new(Rosenbrock, None).unwrap();
        let inf = f64::INFINITY;
        let out = lm()
            .minimise(&mut m, &[-1.2, 1.0], &[-inf, -inf], &[0.5, inf])
            .unwrap();
        assert!(out.status.is_converged(), "{out:?}");
        assert!(
            (out.x[0] - 0.5).abs() < 1e-12 && (out.x[1] - 0.25).abs() < 1e-8,
            "{out:?}"
        );
        assert!((out.cost - 0.125).abs() < 1e-10);
    }

    /// Weighted linear regression y = p0 + p1 t: LM must reproduce the normal-equation answer.
    struct Line {
        t: Vec<f64>,
        y: Vec<f64>,
    }
    impl ResidualProblem for Line {
        fn n_params(&self) -> usize {
            2
        }
        fn n_residuals(&self) -> usize {
            self.t.len()
        }
        fn residuals(&self, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool {
            let m = self.t.len();
            for i in 0..m {
                r[i] = x[0] + x[1] * self.t[i] - self.y[i];
            }
            if let Some(j) = jac {
                for i in 0..m {
                    j[i] = 1.0;
                    j[m + i] = self.t[i];
                }
            }
            true
        }
    }

    #[test]
    fn weighted_line_matches_closed_form() {
        let t: Vec<f64> = (0..7).map(|i| i as f64).collect();
        let y = vec![1.0, 2.9, 5.2, 7.1, 8.8, 11.2, 13.0];
        let w = vec![1.0, 2.0, 1.0, 3.0, 1.0, 2.0, 1.0];
        // Closed form of the weighted normal equations.
        let (sw, st, stt, sy, sty) = t.iter().zip(&y).zip(&w).fold(
            (0.0, 0.0, 0.0, 0.0, 0.0),
            |(a, b, c, d, e), ((t, y), w)| {
                (a + w, b + w * t, c + w * t * t, d + w * y, e + w * t * y)
            },
        );
        let det = sw * stt - st * st;
        let p1 = (sw * sty - st * sy) / det;
        let p0 = (sy - p1 * st) / sw;
        let mut m = DenseResiduals::new(Line { t, y }, Some(w)).unwrap();
        let inf = f64::INFINITY;
        let out = lm()
            .minimise(&mut m, &[0.0, 0.0], &[-inf, -inf], &[inf, inf])
            .unwrap();
        assert!(out.status.is_converged());
        assert!(
            (out.x[0] - p0).abs() < 1e-9 && (out.x[1] - p1).abs() < 1e-9,
            "{out:?}"
        );
    }

    /// Large-residual fit of y = e^{k t} to data that it cannot match: the secant term must
    /// reach the same minimum in fewer iterations than plain Gauss-Newton damping.
    struct Mismatch {
        t: Vec<f64>,
    }
    impl ResidualProblem for Mismatch {
        fn n_params(&self) -> usize {
            1
        }
        fn n_residuals(&self) -> usize {
            self.t.len()
        }
        fn residuals(&self, x: &[f64], r: &mut [f64], jac: Option<&mut [f64]>) -> bool {
            for (i, &t) in self.t.iter().enumerate() {
                r[i] = (x[0] * t).exp() - (1.0 + (3.0 * t).cos()) * 0.5 - 0.3 * t;
            }
            if let Some(j) = jac {
                for (i, &t) in self.t.iter().enumerate() {
                    j[i] = t * (x[0] * t).exp();
                }
            }
            true
        }
    }

    #[test]
    fn secant_term_speeds_up_large_residual_problems() {
        let t: Vec<f64> = (0..40).map(|i| i as f64 * 0.05).collect();
        let run = |secant: bool| {
            let mut m = DenseResiduals::new(Mismatch { t: t.clone() }, None).unwrap();
            let lm = LevenbergMarquardt::new(LmSettings {
                secant,
                ..LmSettings::default()
            })
            .unwrap();
            lm.minimise(&mut m, &[0.5], &[-5.0], &[5.0]).unwrap()
        };
        let (with, without) = (run(true), run(false));
        assert!(with.status.is_converged() && without.status.is_converged());
        assert!(
            (with.x[0] - without.x[0]).abs() < 1e-6,
            "{with:?} {without:?}"
        );
        assert!(
            with.iterations <= without.iterations,
            "{with:?} {without:?}"
        );
        // Stationarity of the minimum: the exact derivative of the cost vanishes there.
        let mut m = DenseResiduals::new(Mismatch { t: t.clone() }, None).unwrap();
        let e = 1e-6;
        let fd =
            (m.cost(&[with.x[0] + e]).unwrap() - m.cost(&[with.x[0] - e]).unwrap()) / (2.0 * e);
        assert!(fd.abs() < 1e-6, "gradient {fd}");
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut m = DenseResiduals::new(Rosenbrock, None).unwrap();
        let e = lm().minimise(&mut m, &[0.0], &[0.0], &[1.0]).unwrap_err();
        assert!(matches!(e, LsqError::Dimension { what: "x0", .. }));
        let e = lm()
            .minimise(&mut m, &[0.0, 0.0], &[1.0, 0.0], &[0.0, 1.0])
            .unwrap_err();
        assert!(matches!(e, LsqError::Bounds { index: 0, .. }));
        let e = lm()
            .minimise(&mut m, &[f64::NAN, 0.0], &[0.0, 0.0], &[1.0, 1.0])
            .unwrap_err();
        assert!(matches!(e, LsqError::NonFiniteStart { index: 0 }));
        assert!(
            LevenbergMarquardt::new(LmSettings {
                ftol: -1.0,
                ..LmSettings::default()
            })
            .is_err()
        );
        assert!(DenseResiduals::new(Rosenbrock, Some(vec![1.0])).is_err());
    }

    #[test]
    fn iteration_limit_is_a_status() {
        let mut m = DenseResiduals::new(Rosenbrock, None).unwrap();
        let lm = LevenbergMarquardt::new(LmSettings {
            max_iterations: 2,
            ..LmSettings::default()
        })
        .unwrap();
        let inf = f64::INFINITY;
        let out = lm
            .minimise(&mut m, &[-1.2, 1.0], &[-inf, -inf], &[inf, inf])
            .unwrap();
        assert_eq!(out.status, LmStatus::MaxIterations);
        assert!(!out.status.is_converged());
        assert_eq!(out.iterations, 2);
    }

    #[test]
    fn cholesky_solves_spd() {
        let mut a = vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let a0 = a.clone();
        let mut b = vec![1.0, -2.0, 0.5];
        let b0 = b.clone();
        assert!(cholesky_solve(&mut a, 3, &mut b));
        for i in 0..3 {
            let r: f64 = (0..3).map(|j| a0[i * 3 + j] * b[j]).sum::<f64>() - b0[i];
            assert!(r.abs() < 1e-14);
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve(&mut bad, 2, &mut [1.0, 1.0]));
    }
}
