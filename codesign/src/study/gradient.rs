//! Exact gradients `dJ/dp` of a study's objective at a candidate, without the settling term:
//! mean `J` over the trials for `objective = "fixed"`, the same with the LQR re-designed at
//! every candidate for `"codesign"` (then `dK/dp` from the Riccati sensitivity).
//!
//! Linear loops (the exact path): the parameter directions of the adapted linearisation
//! (`dA`, `dc0`: the matrix adaptation's `M` exactly; a component's linearised coefficients by a
//! central difference in its parameter, exact to rounding for the laws affine in their
//! parameters, which every built-in stiffness and damping is) and of the gain
//! ([`solvers::riccati::care_sensitivity`], or [`solvers::riccati::dare_sensitivity`] of the
//! zero-order-hold plant, its derivative by [`solvers::ode::expm_derivative`]) give the
//! directions of the window model ([`crate::cost::WindowModel::cost_gradient`]) and of the tail
//! `z^T P z` (`2 z^T P dz + z^T dP z`, `dP` from the Lyapunov or Stein sensitivity, `dz = dx(T) -
//! dx_ss`). Nonlinear loops integrate forward sensitivities with their state
//! (`crate::sim`'s sensitivity path) and hand the result to [`GradientNote`]'s callers the same way.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use solvers::ode::{expm_derivative, interval_cost_derivatives};
use solvers::riccati::{LyapunovOperator, care_sensitivity, dare_sensitivity};

use super::analysis::{Analysis, LinearParts};
use super::evaluate::StudyRunner;
use crate::control::{Controller, ControllerOrigin, RiccatiEquation};
use crate::cost::{HeldInput, Horizon, LinearLoop, Tail, WindowDirection, WindowModel, generator};
use crate::problem::{AdaptationDef, Objective};
use crate::sim::{Trial, trial_seed};

/// What a reported gradient leaves out, or why there is none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GradientNote {
    /// `settle_weight > 0`: the settling term jumps where a peak enters or leaves the band, so
    /// the objective is not smooth; the gradient is that of the objective without it.
    WithoutSettlingTerm,
    /// A nonlinear loop's gradient is formed only where it is asked for (a gradient-based
    /// search, the reported optimum).
    NotRequested,
    /// A nonlinear loop's forward sensitivities were asked for but could not be formed (a
    /// trial stopped, or the loop's linearisation or tail is missing).
    SensitivityFailed,
    /// The loop tracks a task, or its controller is computed torque or a PID with an
    /// integral: the exact gradients assume the regulation law `u = u* - K (x - x*)`, so
    /// none is reported and the search runs derivative-free.
    TrackingLaw,
}

impl std::fmt::Display for GradientNote {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            GradientNote::WithoutSettlingTerm => {
                "the gradient leaves out the settling term (settle_weight > 0): the objective is not smooth where a peak enters or leaves the band"
            }
            GradientNote::NotRequested => "not computed for this nonlinear loop's point",
            GradientNote::SensitivityFailed => {
                "the forward sensitivities of this nonlinear loop could not be formed"
            }
            GradientNote::TrackingLaw => {
                "not formed along a task or for computed torque or a PID's integral (the exact gradients assume the regulation law u = u* - K (x - x*)): the search runs derivative-free"
            }
        })
    }
}

/// Why a gradient could not be formed (the point then has none).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GradientFailure {
    /// The loop's linearisation or window model is missing.
    #[error("the loop cannot be formed")]
    NoLoop,
    /// A matrix exponential failed.
    #[error("{0}")]
    Exponential(#[from] solvers::ode::OdeError),
    /// A Lyapunov, Stein or Riccati sensitivity failed.
    #[error("{0}")]
    Riccati(#[from] solvers::riccati::RiccatiError),
    /// The closed loop's steady state is singular.
    #[error("the closed loop has no steady state")]
    Singular,
}

/// One parameter's direction of the adapted loop.
#[derive(Debug, Clone)]
pub struct LoopDirection {
    /// `dA`.
    pub da: DMatrix<f64>,
    /// `dc0`.
    pub dc0: DVector<f64>,
    /// `dK` (zero for a fixed gain).
    pub dk: DMatrix<f64>,
}

/// Relative step of the central difference of a component's linearised coefficients.
const COEFF_STEP: f64 = 1e-6;

impl StudyRunner<'_> {
    /// `(dA, dc0)` of the adapted linearisation along each parameter, and `dK` of the
    /// controller (non-zero for the co-design objective's re-designed LQR).
    pub fn loop_directions(
        &self,
        p: &[f64],
        lin: &LinearParts,
        c: &Controller,
    ) -> Result<Vec<LoopDirection>, GradientFailure> {
        let mut dirs = self.plant_directions(p, lin.a.nrows(), c.k.nrows())?;
        if self.objective == Objective::Codesign
            && let ControllerOrigin::Lqr(design) = &c.origin
        {
            let dk = if std::ptr::eq(self.nominal, self.problem) {
                gain_derivatives(lin, design, &dirs)?
            } else {
                // an environment's runner: the gain is designed on the nominal plant
                let nominal = StudyRunner::new(self.nominal, self.index, self.cache);
                let nlin = nominal
                    .adapted()
                    .linear_parts(p)
                    .map_err(|_| GradientFailure::NoLoop)?;
                let ndirs = nominal.plant_directions(p, nlin.a.nrows(), c.k.nrows())?;
                gain_derivatives(&nlin, design, &ndirs)?
            };
            for (d, k) in dirs.iter_mut().zip(dk) {
                d.dk = k;
            }
        }
        Ok(dirs)
    }

    /// The adapted plant's `(dA, dc0)` along each parameter, with `dK = 0`.
    fn plant_directions(
        &self,
        p: &[f64],
        n: usize,
        m: usize,
    ) -> Result<Vec<LoopDirection>, GradientFailure> {
        let mut dirs = Vec::with_capacity(p.len());
        for i in 0..p.len() {
            let (da, dc0) = match &self.study.adaptation {
                AdaptationDef::Matrix(mat) => (mat.clone(), DVector::zeros(n)),
                AdaptationDef::Component { .. } | AdaptationDef::Components { .. } => {
                    self.coefficient_derivative(p, i)?
                }
            };
            dirs.push(LoopDirection {
                da,
                dc0,
                dk: DMatrix::zeros(m, n),
            });
        }
        Ok(dirs)
    }

    /// The difference stencil of parameter `i` at `p`: `(p with p_i moved, weight)` pairs whose
    /// weighted sum of a function's values is its derivative in `p_i` (central, or one-sided of
    /// second order at a bound; exact for functions affine in `p_i`).
    pub fn stencil(&self, p: &[f64], i: usize) -> Vec<(Vec<f64>, f64)> {
        let (lo, hi) = self.study.params[i].bounds;
        let h = COEFF_STEP * p[i].abs().max((hi - lo).abs()).max(1e-3);
        let at = |v: f64| {
            let mut q = p.to_vec();
            q[i] = v;
            q
        };
        let x = p[i];
        if x - h >= lo && x + h <= hi {
            return vec![(at(x + h), 0.5 / h), (at(x - h), -0.5 / h)];
        }
        let s = if x + 2.0 * h <= hi { h } else { -h };
        vec![
            (at(x), -1.5 / s),
            (at(x + s), 2.0 / s),
            (at(x + 2.0 * s), -0.5 / s),
        ]
    }

    /// A component's `(dA, dc0)` along parameter `i`: the [`StudyRunner::stencil`] of the
    /// linearised coefficients.
    fn coefficient_derivative(
        &self,
        p: &[f64],
        i: usize,
    ) -> Result<(DMatrix<f64>, DVector<f64>), GradientFailure> {
        let n = self.problem.plant.nx();
        let mut da = DMatrix::zeros(n, n);
        let mut dc = DVector::zeros(n);
        for (q, w) in self.stencil(p, i) {
            let l = self
                .adapted()
                .linear_parts(&q)
                .map_err(|_| GradientFailure::NoLoop)?;
            da += l.a * w;
            dc += DVector::from_vec(l.c0) * w;
        }
        Ok((da, dc))
    }

    /// The exact gradient of mean `J` (without the settling term) over the trials of a linear
    /// loop at `p` under `c`; `trials` pairs each trial with its `(disturbance, trial)` job.
    pub fn linear_gradient(
        &self,
        p: &[f64],
        c: &Controller,
        trials: &[(&Trial, (usize, usize))],
        an: &Analysis,
    ) -> Result<Vec<f64>, GradientFailure> {
        let prob = self.problem;
        let model = an.window.as_ref().ok_or(GradientFailure::NoLoop)?;
        let lin = self
            .adapted()
            .linear_parts(p)
            .map_err(|_| GradientFailure::NoLoop)?;
        let dirs = self.loop_directions(p, &lin, c)?;
        let wdirs = window_directions(prob, &lin, c, &dirs);
        let tail = match prob.cost.horizon {
            Horizon::Infinite => {
                let t = an.tail.as_ref().map_err(|_| GradientFailure::NoLoop)?;
                let op = an.lyapunov.as_ref();
                Some((t, tail_directions(prob, &lin, c, t, op, &dirs)?))
            }
            Horizon::Simulation => None,
        };
        let dks: Vec<DMatrix<f64>> = dirs.iter().map(|d| d.dk.clone()).collect();
        let mut sum = vec![0.0; p.len()];
        for &(tr, (d, t)) in trials {
            let dist = &prob.disturbances[d].0;
            let y = c
                .sample_period
                .map(|_| self.measured(tr, model, c, trial_seed(prob.seed, d, t)));
            let held = y.as_ref().map(|y| HeldInput {
                ratio: ratio(c, model),
                k: &c.k,
                dk: &dks,
                x_ref: &c.x_ref,
                u_ref: &c.u_ref,
                saturation: c.saturation.as_deref(),
                y,
            });
            let g = model.cost_gradient(&tr.x, &tr.u, tr.rows, dist, &wdirs, held)?;
            for (si, gi) in sum.iter_mut().zip(&g.dj) {
                *si += gi;
            }
            if let Some((tail, td)) = &tail {
                let n = tr.nx;
                let last = &tr.x[(tr.rows - 1) * n..tr.rows * n];
                let z = DVector::from_iterator(n, (0..n).map(|j| last[j] - tail.x_ss[j]));
                let pz = &tail.p * &z;
                for i in 0..p.len() {
                    let dz = &g.dx_end[i] - &td[i].1;
                    sum[i] += 2.0 * pz.dot(&dz) + z.dot(&(&td[i].0 * &z));
                }
            }
        }
        let count = trials.len().max(1) as f64;
        Ok(sum.into_iter().map(|s| s / count).collect())
    }

    /// The states a sampled controller measured at each output row of a trial: the trial's
    /// own noise replayed from its seed (the samples draw in row order, as the exact path did).
    fn measured(&self, tr: &Trial, model: &WindowModel, c: &Controller, seed: u64) -> Vec<f64> {
        let n = tr.nx;
        let mut y = tr.x.clone();
        let mut sampler = self.problem.noise.sampler(seed);
        let r = ratio(c, model);
        for k in (0..tr.rows).step_by(r) {
            let mut yk = vec![0.0; n];
            sampler.measure(&tr.x[k * n..(k + 1) * n], &mut yk);
            y[k * n..(k + 1) * n].copy_from_slice(&yk);
        }
        y
    }
}

/// Output steps per sample of a sampled controller.
fn ratio(c: &Controller, model: &WindowModel) -> usize {
    c.sample_period
        .map_or(1, |h| (h / model.dt()).round().max(1.0) as usize)
}

/// `dK` of the LQR design along each direction (`dB = 0`: a component or a matrix adaptation
/// changes `A` only).
fn gain_derivatives(
    lin: &LinearParts,
    design: &crate::control::LqrDesign,
    dirs: &[LoopDirection],
) -> Result<Vec<DMatrix<f64>>, GradientFailure> {
    let (a, b) = (&lin.a, &lin.b);
    let (n, m) = (a.nrows(), b.ncols());
    let r = &design.spec.r;
    match (design.equation, design.spec.discrete_period) {
        (RiccatiEquation::Dare, Some(h)) => {
            let mc = hold_block(a, b);
            let (e, _) = expm_derivative(&mc, &DMatrix::zeros(n + m, n + m), h)?;
            let ad = e.view((0, 0), (n, n)).into_owned();
            let bd = e.view((0, n), (n, m)).into_owned();
            let mut dd = Vec::with_capacity(dirs.len());
            for d in dirs {
                let (_, de) = expm_derivative(&mc, &hold_block(&d.da, &DMatrix::zeros(n, m)), h)?;
                dd.push((
                    de.view((0, 0), (n, n)).into_owned(),
                    de.view((0, n), (n, m)).into_owned(),
                ));
            }
            let s = dare_sensitivity(&ad, &bd, r, &design.x, &design.k, &dd)?;
            Ok(s.into_iter().map(|s| s.dk).collect())
        }
        _ => {
            let dd: Vec<_> = dirs
                .iter()
                .map(|d| (d.da.clone(), DMatrix::zeros(n, m)))
                .collect();
            let s = care_sensitivity(a, b, r, &design.x, &design.k, &dd)?;
            Ok(s.into_iter().map(|s| s.dk).collect())
        }
    }
}

/// `[[A, B], [0, 0]]`.
fn hold_block(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, m) = (a.nrows(), b.ncols());
    let mut mc = DMatrix::zeros(n + m, n + m);
    mc.view_mut((0, 0), (n, n)).copy_from(a);
    mc.view_mut((0, n), (n, m)).copy_from(b);
    mc
}

/// The window model's directions: the generator and the map `T` are affine in `(A, c0, K)`, so
/// their difference along a unit direction is exact.
fn window_directions(
    prob: &crate::problem::Problem,
    lin: &LinearParts,
    c: &Controller,
    dirs: &[LoopDirection],
) -> Vec<WindowDirection> {
    let sampled = c.sample_period.is_some();
    let base = LinearLoop {
        a: &lin.a,
        b: &lin.b,
        e: &lin.e,
        pushed: &prob.pushed,
        c0: &lin.c0,
        k: &c.k,
        x_ref: &c.x_ref,
        u_ref: &c.u_ref,
        sampled,
    };
    let reference = &prob.cost.reference;
    let (m0, t0) = generator(&base, reference);
    let (n, nu) = (lin.a.nrows(), lin.b.ncols());
    let mut gs = DMatrix::zeros(n + nu, n + nu);
    gs.view_mut((0, 0), (n, n)).copy_from(&prob.cost.gamma_x);
    let mut gu = DMatrix::zeros(n + nu, n + nu);
    gu.view_mut((n, n), (nu, nu)).copy_from(&prob.cost.gamma_u);
    dirs.iter()
        .map(|d| {
            let a1 = &lin.a + &d.da;
            let c1: Vec<f64> = lin
                .c0
                .iter()
                .zip(d.dc0.iter())
                .map(|(x, y)| x + y)
                .collect();
            let k1 = &c.k + &d.dk;
            let pert = LinearLoop {
                a: &a1,
                c0: &c1,
                k: &k1,
                ..base
            };
            let (m1, t1) = generator(&pert, reference);
            let dt = t1 - &t0;
            let sym = |g: &DMatrix<f64>| {
                let x = dt.transpose() * g * &t0;
                &x + x.transpose()
            };
            WindowDirection {
                dm: m1 - &m0,
                dws: sym(&gs),
                dwu: sym(&gu),
            }
        })
        .collect()
}

/// One direction of the tail: `(dP, dx_ss)`.
pub(super) type TailDirection = (DMatrix<f64>, DVector<f64>);

/// `(dP, dx_ss)` of the tail along each direction; `op`, where given, is the continuous loop's
/// Lyapunov operator already factored by the analysis ([`Analysis::lyapunov`]).
pub(super) fn tail_directions(
    prob: &crate::problem::Problem,
    lin: &LinearParts,
    c: &Controller,
    tail: &Tail,
    op: Option<&LyapunovOperator>,
    dirs: &[LoopDirection],
) -> Result<Vec<TailDirection>, GradientFailure> {
    let (a, b, k) = (&lin.a, &lin.b, &c.k);
    let (n, m) = (a.nrows(), b.ncols());
    let (gx, gu) = (&prob.cost.gamma_x, &prob.cost.gamma_u);
    let acl = a - b * k;
    let lu = acl.clone().lu();
    let x_ss = DVector::from_column_slice(&tail.x_ss);
    let xr = DVector::from_column_slice(&c.x_ref);
    let steady = |d: &LoopDirection| -> Result<DVector<f64>, GradientFailure> {
        let dacl = &d.da - b * &d.dk;
        let dd = &d.dc0 + b * (&d.dk * &xr);
        lu.solve(&(-(dacl * &x_ss + dd)))
            .ok_or(GradientFailure::Singular)
    };
    match c.sample_period {
        None => {
            let own;
            let op = match op {
                Some(op) => op,
                None => {
                    own = LyapunovOperator::continuous(&acl)?;
                    &own
                }
            };
            dirs.iter()
                .map(|d| {
                    let dacl = &d.da - b * &d.dk;
                    let x = d.dk.transpose() * gu * k;
                    let dw = &x + x.transpose();
                    Ok((op.solution_derivative(&tail.p, &dacl, &dw)?, steady(d)?))
                })
                .collect()
        }
        Some(h) => {
            let mc = hold_block(a, b);
            let mut w = DMatrix::zeros(n + m, n + m);
            w.view_mut((0, 0), (n, n)).copy_from(gx);
            w.view_mut((n, n), (m, m)).copy_from(gu);
            let (e, _) = expm_derivative(&mc, &DMatrix::zeros(n + m, n + m), h)?;
            let ad = e.view((0, 0), (n, n)).into_owned();
            let bd = e.view((0, n), (n, m)).into_owned();
            let phi = &ad - &bd * k;
            let op = LyapunovOperator::discrete(&phi)?;
            let mut z = DMatrix::zeros(n + m, n);
            z.view_mut((0, 0), (n, n)).fill_with_identity();
            z.view_mut((n, 0), (m, n)).copy_from(&(-k));
            dirs.iter()
                .map(|d| {
                    let dmc = hold_block(&d.da, &DMatrix::zeros(n, m));
                    let zero = DMatrix::zeros(n + m, n + m);
                    let (base, dv) = interval_cost_derivatives(&mc, &w, &[(dmc, zero)], h)?;
                    let (wd, dwd) = (&base.q, &dv[0].dq);
                    let dad = dv[0].dphi.view((0, 0), (n, n)).into_owned();
                    let dbd = dv[0].dphi.view((0, n), (n, m)).into_owned();
                    let dphi = dad - &dbd * k - &bd * &d.dk;
                    let mut dz = DMatrix::zeros(n + m, n);
                    dz.view_mut((n, 0), (m, n)).copy_from(&(-&d.dk));
                    let x = dz.transpose() * wd * &z;
                    let dw = &x + x.transpose() + z.transpose() * dwd * &z;
                    Ok((op.solution_derivative(&tail.p, &dphi, &dw)?, steady(d)?))
                })
                .collect()
        }
    }
}
