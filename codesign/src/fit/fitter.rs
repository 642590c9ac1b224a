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
//!
//! Every fit ends with a Newton refinement ([`NewtonRefinement`]) on all samples: the exact
//! Gauss-Newton matrix plus the residual curvature it misses, measured by finite differences
//! of the gradient on the coarse stage ([`curvature_correction`]), to a step of `1e-10`
//! relative, so the reported minimum does not depend on the path the iteration took (the
//! Levenberg-Marquardt cost-decrease stop alone leaves `C` up to ~1e-9 relative above it).
//! Where the refinement fails (an indefinite matrix, a step that raises the cost) the damped
//! driver finishes from the refinement's best point.

use solvers::lsq::{
    Buffers, GaussNewtonModel, LevenbergMarquardt, LmOutcome, LmSettings, LmStatus,
    NewtonRefinement, SeparableData, SeparableModel, VarPro, curvature_correction,
};

use super::basis::Grid;
use super::family::{Hints, Scales, Template, Variant};

/// How the rows of a stage are weighted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RowWeights {
    /// Factor of the position rows.
    pub q: f64,
    /// Factor of the velocity rows (0: the velocity rows do not count).
    pub qdot: f64,
    /// Trapezoid weights (the integral of eq 5) or one per sample (a likelihood).
    pub trapezoid: bool,
}

impl RowWeights {
    /// Eq (5): trapezoid weights, position and velocity alike.
    pub const EQ5: RowWeights = RowWeights {
        q: 1.0,
        qdot: 1.0,
        trapezoid: true,
    };
}

/// The window's data as stacked rows: `y = [q; qdot]`, `w = [w_q; w_qdot]`, or `y = q`,
/// `w = w_q` when the velocity rows have weight 0 (position only).
#[derive(Debug, Clone)]
pub(crate) struct Stage {
    pub grid: Grid,
    /// The rows `y` and weights `w`, shared by every template's model.
    pub data: SeparableData,
    pub weights: RowWeights,
}

impl Stage {
    /// The rows of eq (5) (trapezoid weights, `q` and `qdot` alike).
    pub fn new(grid: Grid, q: &[f64], qdot: &[f64]) -> Self {
        Self::weighted(grid, q, qdot, RowWeights::EQ5)
    }

    /// Rows weighted by `weights` (`qdot` is not read when its weight is 0).
    pub fn weighted(grid: Grid, q: &[f64], qdot: &[f64], weights: RowWeights) -> Self {
        let base = if weights.trapezoid {
            grid.trapezoid_weights()
        } else {
            vec![1.0; grid.len()]
        };
        let both = !weights.position_only();
        let mut y = Vec::with_capacity(2 * q.len());
        y.extend_from_slice(q);
        let mut w = Vec::with_capacity(2 * q.len());
        w.extend(base.iter().map(|v| weights.q * v));
        if both {
            y.extend_from_slice(qdot);
            w.extend(base.iter().map(|v| weights.qdot * v));
        }
        Self {
            grid,
            data: SeparableData::new(y, w).expect("stage data are validated"),
            weights,
        }
    }

    /// The stacked rows.
    pub fn y(&self) -> &[f64] {
        self.data.y()
    }

    /// The row weights.
    pub fn w(&self) -> &[f64] {
        self.data.w()
    }

    /// The decimated stage with every `stride`-th sample.
    pub fn decimate(&self, stride: usize) -> Self {
        let n = self.grid.len();
        let (g, idx) = self.grid.decimate(stride);
        let y = self.y();
        let q: Vec<f64> = idx.iter().map(|&i| y[i]).collect();
        let qd: Vec<f64> = if self.weights.position_only() {
            Vec::new()
        } else {
            idx.iter().map(|&i| y[n + i]).collect()
        };
        Stage::weighted(g, &q, &qd, self.weights)
    }
}

impl RowWeights {
    /// Whether the velocity rows do not count (and are left out).
    pub fn position_only(&self) -> bool {
        self.qdot == 0.0
    }
}

/// A template on a grid, as a separable model. With `position_only` the model has the `n`
/// position rows only ([`Template::position_columns`]: the velocity rows are not computed).
struct Columns<'a> {
    template: &'a dyn Template,
    grid: &'a Grid,
    position_only: bool,
}

impl<'a> Columns<'a> {
    fn new(template: &'a dyn Template, stage: &'a Stage) -> Self {
        Self {
            template,
            grid: &stage.grid,
            position_only: stage.weights.position_only(),
        }
    }
}

impl SeparableModel for Columns<'_> {
    fn n_nonlinear(&self) -> usize {
        self.template.n_nonlinear()
    }
    fn n_linear(&self) -> usize {
        self.template.n_linear()
    }
    fn n_rows(&self) -> usize {
        if self.position_only {
            self.grid.len()
        } else {
            2 * self.grid.len()
        }
    }
    fn columns(&mut self, theta: &[f64], phi: &mut [f64]) -> bool {
        if theta.iter().any(|v| !v.is_finite()) {
            return false;
        }
        if self.position_only {
            self.template.position_columns(theta, self.grid, phi);
        } else {
            self.template.columns(theta, self.grid, phi);
        }
        true
    }
    fn derivatives(&mut self, theta: &[f64], phi: &[f64], dphi: &mut [f64]) {
        if self.position_only {
            self.template
                .position_derivatives(theta, self.grid, phi, dphi);
        } else {
            self.template.derivatives(theta, self.grid, phi, dphi);
        }
    }
    fn combined_derivatives(
        &mut self,
        theta: &[f64],
        phi: &[f64],
        c: &[f64],
        u: &mut [f64],
    ) -> bool {
        if self.position_only {
            self.template.position_combined(theta, self.grid, phi, c, u)
        } else {
            self.template.combined(theta, self.grid, phi, c, u)
        }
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
    /// Points of a log-spaced scan of the box added to the starts of one-parameter families,
    /// whose Levenberg-Marquardt runs then start from the local minima of the candidates' cost
    /// (0: off, the plain best-`starts` ranking).
    pub scan: usize,
}

/// `n` log-spaced values with the sign of the box `[lo, hi]` (which contains no zero in its
/// interior), magnitudes from `small` (or the box edge nearest 0) to the far edge capped at
/// `large`.
fn scan_grid(lo: f64, hi: f64, small: f64, large: f64, n: usize) -> Vec<f64> {
    let (sign, a, b) = if hi <= 0.0 {
        (-1.0, -hi, -lo)
    } else {
        (1.0, lo.max(0.0), hi)
    };
    let from = a.max(small);
    let to = b.min(large);
    if to <= from || to.is_nan() || from.is_nan() || n < 2 {
        return Vec::new();
    }
    Scales::log_grid(from, to, n)
        .into_iter()
        .map(|v| sign * v)
        .collect()
}

/// The candidates (one parameter each) at local minima of `costs` along the parameter,
/// cheapest first, up to `k`, each with its basin: from the nearest local maximum on the left
/// to the nearest on the right (or the box `[lo, hi]`). A Levenberg-Marquardt run held inside
/// the basin cannot jump to another one.
fn local_minima(
    candidates: &[Vec<f64>],
    costs: &[f64],
    k: usize,
    lo: f64,
    hi: f64,
) -> Vec<(usize, f64, f64)> {
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&a, &b| {
        candidates[a][0]
            .total_cmp(&candidates[b][0])
            .then(a.cmp(&b))
    });
    let c = |p: usize| costs[order[p]];
    let last = order.len() - 1;
    let mut minima: Vec<(usize, f64, f64)> = (0..order.len())
        .filter(|&p| {
            c(p).is_finite() && (p == 0 || c(p) <= c(p - 1)) && (p == last || c(p) <= c(p + 1))
        })
        .map(|p| {
            let mut l = p;
            while l > 0 && c(l - 1) >= c(l) {
                l -= 1;
            }
            let mut r = p;
            while r < last && c(r + 1) >= c(r) {
                r += 1;
            }
            let left = if l == 0 { lo } else { candidates[order[l]][0] };
            let right = if r == last {
                hi
            } else {
                candidates[order[r]][0]
            };
            (order[p], left.max(lo), right.min(hi))
        })
        .collect();
    minima.sort_by(|a, b| costs[a.0].total_cmp(&costs[b.0]).then(a.0.cmp(&b.0)));
    minima.truncate(k);
    minima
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

/// One Levenberg-Marquardt run: cost, point, status, index into the picks.
type Run = (f64, Vec<f64>, LmStatus, usize);

/// Model evaluations and solver iterations spent so far.
#[derive(Default)]
struct Spent {
    evaluations: usize,
    iterations: usize,
}

impl Spent {
    fn add(&mut self, out: &solvers::lsq::LmOutcome) {
        self.evaluations += out.evaluations;
        self.iterations += out.iterations;
    }
}

/// Work vectors handed from one fit to the next (their contents never matter).
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    coarse: Buffers,
    fine: Buffers,
}

/// The separable model of `template` on `stage`, on the work vectors `buffers` (taken).
fn model<'a>(
    template: &'a dyn Template,
    stage: &'a Stage,
    buffers: &mut Buffers,
) -> VarPro<'a, Columns<'a>> {
    VarPro::with_buffers(
        Columns::new(template, stage),
        &stage.data,
        std::mem::take(buffers),
    )
    .expect("stage data are validated")
}

/// Fits one variant: rank the candidate starts on `coarse` (or `fine`), run LM from the best
/// `starts`, polish the winner on `fine`.
#[allow(clippy::too_many_arguments)] // the family, its boxes, the two stages, the options and the work vectors
pub(crate) fn fit_variant(
    template: &dyn Template,
    variant: Variant,
    scales: &Scales,
    hints: &Hints,
    fine: &Stage,
    coarse: Option<&Stage>,
    o: &Options,
    scratch: &mut Scratch,
) -> VariantFit {
    let (lo, hi) = template.bounds(scales, variant);
    let mut candidates = template.starts(scales, hints, variant);
    let scan = o.scan > 0 && template.n_nonlinear() == 1;
    if scan {
        let grid = scan_grid(
            lo[0],
            hi[0],
            0.02 / scales.span,
            (300.0 / scales.span).max(scales.w_min),
            o.scan,
        );
        candidates.extend(grid.into_iter().map(|v| vec![v]));
    }
    let solver = lm(o);
    let first = coarse.unwrap_or(fine);
    let mut spent = Spent::default();
    let mut vp = model(template, first, &mut scratch.coarse);
    let (ranked, costs) = rank(&mut vp, &candidates, &mut spent);
    // Each start with the bounds of its run: the box, or the start's bracket in a scan.
    let picks: Vec<(usize, Vec<f64>, Vec<f64>)> = if scan {
        local_minima(&candidates, &costs, o.starts + 2, lo[0], hi[0])
            .into_iter()
            .map(|(i, a, b)| (i, vec![a], vec![b]))
            .collect()
    } else {
        ranked
            .iter()
            .take(o.starts)
            .map(|r| (r.1, lo.clone(), hi.clone()))
            .collect()
    };
    let mut runs: Vec<Run> = Vec::new();
    for (j, (i, a, b)) in picks.iter().enumerate() {
        let Ok(out) = solver.minimise(&mut vp, &candidates[*i], a, b) else {
            continue;
        };
        spent.add(&out);
        runs.push((out.cost, out.x, out.status, j));
    }
    let best = runs
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.0.total_cmp(&b.1.0).then(a.0.cmp(&b.0)))
        .map(|(i, _)| i);
    let (_, mut theta, mut status, j_best) = match best {
        Some(i) => runs[i].clone(),
        None => (
            f64::INFINITY,
            candidates[ranked[0].1].clone(),
            LmStatus::NotFinite,
            usize::MAX,
        ),
    };
    let typical = vec![1.0 / scales.span; lo.len()];
    let polish = Polish {
        solver: &solver,
        picks: &picks,
        lo: &lo,
        hi: &hi,
        typical: &typical,
    };
    // Whether the model's current point is `theta` (the polish leaves it there).
    let mut at_theta = false;
    let mut fine_vp = match coarse {
        Some(_) => {
            let mut f = model(template, fine, &mut scratch.fine);
            at_theta = if scan && runs.len() > 1 {
                polish.best_two(&mut vp, &mut f, &runs, &mut theta, &mut status, &mut spent)
            } else {
                polish.winner(&mut vp, &mut f, &mut theta, &mut status, &mut spent)
            };
            scratch.coarse = vp.into_buffers();
            f
        }
        None => {
            if best.is_some() {
                let (a, b) = match picks.get(j_best) {
                    Some((_, a, b)) if scan => (a.as_slice(), b.as_slice()),
                    _ => (lo.as_slice(), hi.as_slice()),
                };
                at_theta = polish.in_place(&mut vp, a, b, &mut theta, &mut status, &mut spent);
            }
            vp
        }
    };
    let finite = at_theta || {
        spent.evaluations += 1;
        fine_vp.cost(&theta).is_some()
    };
    let cost = if finite {
        2.0 * fine_vp.direct_cost()
    } else {
        f64::INFINITY
    };
    let c = fine_vp.linear().to_vec();
    let into = match coarse {
        Some(_) => &mut scratch.fine,
        None => &mut scratch.coarse,
    };
    *into = fine_vp.into_buffers();
    VariantFit {
        theta,
        c,
        cost,
        status,
        evaluations: spent.evaluations,
        iterations: spent.iterations,
    }
}

/// The candidates ranked by cost (ties keep their order, so the result is deterministic), and
/// the cost of each candidate in the given order.
fn rank<M: SeparableModel>(
    vp: &mut VarPro<'_, M>,
    candidates: &[Vec<f64>],
    spent: &mut Spent,
) -> (Vec<(f64, usize)>, Vec<f64>) {
    let mut ranked: Vec<(f64, usize)> = candidates
        .iter()
        .enumerate()
        .map(|(i, th)| {
            spent.evaluations += 1;
            (vp.cost(th).unwrap_or(f64::INFINITY), i)
        })
        .collect();
    let costs: Vec<f64> = ranked.iter().map(|r| r.0).collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    (ranked, costs)
}

/// Polishing the coarse stage's result on all samples.
struct Polish<'a> {
    solver: &'a LevenbergMarquardt,
    picks: &'a [(usize, Vec<f64>, Vec<f64>)],
    lo: &'a [f64],
    hi: &'a [f64],
    /// Typical magnitudes of the parameters (finite-difference steps of the correction).
    typical: &'a [f64],
}

impl Polish<'_> {
    /// The curvature correction measured on `model` at `x` inside `[a, b]`.
    fn correction<M: SeparableModel>(
        &self,
        model: &mut VarPro<'_, M>,
        x: &[f64],
        a: &[f64],
        b: &[f64],
        spent: &mut Spent,
    ) -> Option<Vec<f64>> {
        spent.evaluations += x.len() + 2;
        curvature_correction(model, x, a, b, self.typical)
    }

    /// Finishes the fit on `f` from `x0` inside `[a, b]`: the Newton refinement with the
    /// correction `s`, or the damped driver from the refinement's best point where it stops
    /// early (or without a correction).
    fn finish<M: SeparableModel>(
        &self,
        s: Option<&[f64]>,
        f: &mut VarPro<'_, M>,
        x0: &[f64],
        a: &[f64],
        b: &[f64],
        spent: &mut Spent,
    ) -> Option<LmOutcome> {
        let mut from = x0.to_vec();
        if let Some(s) = s
            && let Ok(out) = NewtonRefinement::default().refine(f, x0, a, b, s)
        {
            spent.add(&out);
            if out.status.is_converged() {
                return Some(out);
            }
            if out.status != LmStatus::NotFinite {
                from = out.x;
            }
        }
        let out = self.solver.minimise(f, &from, a, b).ok()?;
        spent.add(&out);
        Some(out)
    }

    /// The coarse samples may rank two basins the wrong way round, and their optimum lies off
    /// the fine one: polish the two runs best on all samples, each inside its basin, and keep
    /// the better. Returns whether the model is left at the winner.
    fn best_two<C: SeparableModel, M: SeparableModel>(
        &self,
        coarse: &mut VarPro<'_, C>,
        f: &mut VarPro<'_, M>,
        runs: &[Run],
        theta: &mut Vec<f64>,
        status: &mut LmStatus,
        spent: &mut Spent,
    ) -> bool {
        let mut order: Vec<(f64, usize)> = runs
            .iter()
            .enumerate()
            .map(|(i, r)| {
                spent.evaluations += 1;
                (f.cost(&r.1).unwrap_or(f64::INFINITY), i)
            })
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut best_fine = f64::INFINITY;
        for &(_, i) in order.iter().take(2) {
            let (_, x0, _, j) = &runs[i];
            let (_, a, b) = &self.picks[*j];
            let s = self.correction(coarse, x0, a, b, spent);
            if let Some(out) = self.finish(s.as_deref(), f, x0, a, b, spent)
                && out.cost < best_fine
            {
                best_fine = out.cost;
                *theta = out.x;
                *status = out.status;
            }
        }
        // Leave the model at the winner.
        best_fine.is_finite() && {
            spent.evaluations += 1;
            f.cost(theta).is_some()
        }
    }

    /// Polishes `theta` inside the box. Returns whether the model is left at the result.
    fn winner<C: SeparableModel, M: SeparableModel>(
        &self,
        coarse: &mut VarPro<'_, C>,
        f: &mut VarPro<'_, M>,
        theta: &mut Vec<f64>,
        status: &mut LmStatus,
        spent: &mut Spent,
    ) -> bool {
        let s = self.correction(coarse, theta, self.lo, self.hi, spent);
        let Some(out) = self.finish(s.as_deref(), f, theta, self.lo, self.hi, spent) else {
            return false;
        };
        let at = out.cost.is_finite();
        *theta = out.x;
        *status = out.status;
        at
    }

    /// Without a coarse stage: refines the winner of the runs on their own samples inside
    /// `[a, b]` (the runs' own result stands where the refinement cannot start). Returns
    /// whether the model is left at `theta`.
    fn in_place<M: SeparableModel>(
        &self,
        vp: &mut VarPro<'_, M>,
        a: &[f64],
        b: &[f64],
        theta: &mut Vec<f64>,
        status: &mut LmStatus,
        spent: &mut Spent,
    ) -> bool {
        let Some(s) = self.correction(vp, theta, a, b, spent) else {
            return false;
        };
        let Ok(out) = NewtonRefinement::default().refine(vp, theta, a, b, &s) else {
            return false;
        };
        spent.add(&out);
        if out.status == LmStatus::NotFinite {
            return false;
        }
        // Not above the runs' cost: keep the refined point, and its status when it converged.
        if out.status.is_converged() {
            *status = out.status;
        }
        *theta = out.x;
        true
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
