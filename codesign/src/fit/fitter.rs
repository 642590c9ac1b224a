//! Fitting one family to a window by variable projection (eq 5).
//!
//! The residuals are `q - qhat` and `qdot - qhatdot` on the window's samples, weighted by the
//! trapezoid rule, so `C = sum_i w_i ((q_i - qhat_i)^2 + (qdot_i - qhatdot_i)^2)` is the
//! integral of eq (5) on any (also uneven) grid. The amplitudes are eliminated
//! ([`solvers::lsq::VarPro`]); Levenberg-Marquardt iterates the one or two nonlinear
//! parameters inside the family's box.
//!
//! Starts: the family's candidate starts (a deterministic grid plus the linear model's
//! eigenvalues and the zero-crossing frequency) are ranked by their cost, and Levenberg-
//! Marquardt runs from the best few. On long records this runs on a decimated copy of the
//! window (every `s`-th sample, at least 16 per period of the crossing frequency), and the best
//! coarse fit is then polished on all samples.

use solvers::lsq::{
    GaussNewtonModel, LevenbergMarquardt, LmSettings, LmStatus, SeparableModel, VarPro,
};

use super::basis::Grid;
use super::family::{Hints, Scales, Template, Variant};

/// The window's data as stacked rows: `y = [q; qdot]`, `w = [w; w]`.
#[derive(Debug, Clone)]
pub(crate) struct Stage {
    pub grid: Grid,
    pub y: Vec<f64>,
    pub w: Vec<f64>,
}

impl Stage {
    pub fn new(grid: Grid, q: &[f64], qdot: &[f64]) -> Self {
        let wt = grid.trapezoid_weights();
        let mut y = Vec::with_capacity(2 * q.len());
        y.extend_from_slice(q);
        y.extend_from_slice(qdot);
        let mut w = Vec::with_capacity(2 * q.len());
        w.extend_from_slice(&wt);
        w.extend_from_slice(&wt);
        Self { grid, y, w }
    }

    /// The decimated stage with every `stride`-th sample.
    pub fn decimate(&self, stride: usize) -> Self {
        let n = self.grid.len();
        let (g, idx) = self.grid.decimate(stride);
        let q: Vec<f64> = idx.iter().map(|&i| self.y[i]).collect();
        let qd: Vec<f64> = idx.iter().map(|&i| self.y[n + i]).collect();
        Stage::new(g, &q, &qd)
    }
}

/// A template on a grid, as a separable model.
struct Columns<'a> {
    template: &'a dyn Template,
    grid: &'a Grid,
}

impl SeparableModel for Columns<'_> {
    fn n_nonlinear(&self) -> usize {
        self.template.n_nonlinear()
    }
    fn n_linear(&self) -> usize {
        self.template.n_linear()
    }
    fn n_rows(&self) -> usize {
        2 * self.grid.len()
    }
    fn columns(&mut self, theta: &[f64], phi: &mut [f64]) -> bool {
        if theta.iter().any(|v| !v.is_finite()) {
            return false;
        }
        self.template.columns(theta, self.grid, phi);
        true
    }
    fn derivatives(&mut self, theta: &[f64], phi: &[f64], dphi: &mut [f64]) {
        self.template.derivatives(theta, self.grid, phi, dphi);
    }
}

/// Result of fitting one variant of one family.
#[derive(Debug, Clone)]
pub(crate) struct VariantFit {
    pub theta: Vec<f64>,
    pub c: Vec<f64>,
    /// `C` of eq (5) on all samples of the window.
    pub cost: f64,
    pub status: LmStatus,
    pub evaluations: usize,
    pub iterations: usize,
}

/// Options of the fit driver (from [`super::FitSettings`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Options {
    pub starts: usize,
    pub max_iterations: usize,
    pub tolerance: f64,
}

fn lm(o: &Options) -> LevenbergMarquardt {
    LevenbergMarquardt::new(LmSettings {
        max_iterations: o.max_iterations,
        ftol: o.tolerance,
        xtol: 1e-10,
        initial_damping: 1e-3,
        secant: true,
    })
    .expect("fit options are validated")
}

/// Fits one variant: rank the candidate starts on `coarse` (or `fine`), run LM from the best
/// `starts`, polish the winner on `fine`.
pub(crate) fn fit_variant(
    template: &dyn Template,
    variant: Variant,
    scales: &Scales,
    hints: &Hints,
    fine: &Stage,
    coarse: Option<&Stage>,
    o: &Options,
) -> VariantFit {
    let (lo, hi) = template.bounds(scales, variant);
    let candidates = template.starts(scales, hints, variant);
    let solver = lm(o);
    let first = coarse.unwrap_or(fine);
    let mut evaluations = 0;
    let mut iterations = 0;
    let mut vp = VarPro::new(
        Columns {
            template,
            grid: &first.grid,
        },
        first.y.clone(),
        first.w.clone(),
    )
    .expect("stage data are validated");
    // Rank the candidates by cost (ties keep their order, so the result is deterministic).
    let mut ranked: Vec<(f64, usize)> = candidates
        .iter()
        .enumerate()
        .map(|(i, th)| {
            evaluations += 1;
            (vp.cost(th).unwrap_or(f64::INFINITY), i)
        })
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best: Option<(f64, Vec<f64>, LmStatus)> = None;
    for &(_, i) in ranked.iter().take(o.starts) {
        let Ok(out) = solver.minimise(&mut vp, &candidates[i], &lo, &hi) else {
            continue;
        };
        evaluations += out.evaluations;
        iterations += out.iterations;
        if best.as_ref().is_none_or(|b| out.cost < b.0) {
            best = Some((out.cost, out.x, out.status));
        }
    }
    let (_, mut theta, mut status) = best.unwrap_or_else(|| {
        (
            f64::INFINITY,
            candidates[ranked[0].1].clone(),
            LmStatus::NotFinite,
        )
    });
    // Whether the model's current point is `theta` (the polish leaves it there).
    let mut at_theta = false;
    let mut fine_vp = if coarse.is_some() {
        let mut f = VarPro::new(
            Columns {
                template,
                grid: &fine.grid,
            },
            fine.y.clone(),
            fine.w.clone(),
        )
        .expect("stage data are validated");
        if let Ok(out) = solver.minimise(&mut f, &theta, &lo, &hi) {
            evaluations += out.evaluations;
            iterations += out.iterations;
            at_theta = out.cost.is_finite();
            theta = out.x;
            status = out.status;
        }
        f
    } else {
        vp
    };
    let finite = at_theta || {
        evaluations += 1;
        fine_vp.cost(&theta).is_some()
    };
    let cost = if finite {
        2.0 * fine_vp.direct_cost()
    } else {
        f64::INFINITY
    };
    let c = fine_vp.linear().to_vec();
    VariantFit {
        theta,
        c,
        cost,
        status,
        evaluations,
        iterations,
    }
}

/// Evaluates a template with amplitudes `c` at times `t` (from the window start):
/// returns `(qhat, qhatdot)`.
pub(crate) fn evaluate(
    template: &dyn Template,
    theta: &[f64],
    c: &[f64],
    t: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let grid = Grid {
        t: t.to_vec(),
        step: None,
    };
    let n = t.len();
    let k = template.n_linear();
    let mut phi = vec![0.0; 2 * n * k];
    template.columns(theta, &grid, &mut phi);
    let mut q = vec![0.0; n];
    let mut qd = vec![0.0; n];
    for l in 0..k {
        let col = &phi[l * 2 * n..(l + 1) * 2 * n];
        for i in 0..n {
            q[i] += c[l] * col[i];
            qd[i] += c[l] * col[n + i];
        }
    }
    (q, qd)
}
