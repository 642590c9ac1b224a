//! The exact path: zero-order-hold discretisation of a linear loop on the output grid.
//!
//! Pulses are piecewise-constant inputs: a step without a pulse edge inside takes the pulse's
//! value over the whole step, and a step with an edge strictly inside is split there, so that
//! the forced response `int_0^h e^{A (h - s)} B_w w(s) ds` is exact for any edge position (the
//! sum over the constant pieces of `e^{A (h - b_j)} G(b_j - a_j) w_j`, `G` the zero-order-hold
//! input matrix of the piece).

use nalgebra::DMatrix;
use solvers::ode::{DiscreteLti, zoh};

use super::noise::NoiseSampler;
use super::{Disturbance, LoopSpec, RunCtx, SimError, SimSettings, Trial, TrialStatus, setting};
use crate::control::Controller;

/// A linear loop discretised at the output step.
#[derive(Debug, Clone)]
pub(crate) struct ExactLoop {
    /// `x_{k+1} = Ad x_k + Bd w_k` with `w = [u; 1; tau]` (sampled) or `w = [1; tau]` (continuous).
    lti: DiscreteLti,
    /// The continuous-time generator (`A - B K` continuous, `A` sampled) and the forcing
    /// columns `B_w` of `w`, for the steps split at a pulse edge.
    a_c: DMatrix<f64>,
    bw: DMatrix<f64>,
    controller: Controller,
    sampled: bool,
    x_eq: Vec<f64>,
    /// The DoFs of the forcing columns ([`LoopSpec::pushed`]).
    pushed: Vec<usize>,
    nx: usize,
    nu: usize,
    nd: usize,
}

/// The loop's continuous-time matrices `(A_eff, B, E, c0)`: `x' = A_eff x + B u + c0 + E tau`
/// with every linear component and the matrix adaptation folded into `A_eff`, `E` the columns
/// of the DoFs [`LoopSpec::pushed`] lists (`tau` their forces, in that order). The plant is
/// linearised at the equilibrium with the loop's feed-forward ([`LoopSpec::feedforward`]) and
/// the components' static forces acting (for a URDF robot the accelerations they cause enter
/// `A`; the linear kinds do not depend on them).
pub fn effective_linear(
    spec: &LoopSpec<'_>,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
    let tau_eq = spec.static_forces();
    let u_ff = spec.plant.holding_input(&spec.controller.u_ref, &tau_eq);
    let lin = spec.plant.linearise_with(spec.x_eq, &u_ff, &tau_eq);
    let mut a = lin.a.clone();
    if let Some(d) = spec.delta_a {
        a += d;
    }
    let n = a.nrows();
    let mut c0 = vec![0.0; n];
    for f in spec.forces {
        // F(q, qd) ~ f0 - k (q - q_eq) - c qd about the equilibrium, in the absolute state:
        // the constant part is f0 + k q_eq (exact for laws affine in q, qd)
        let q_eq = spec.x_eq[f.position];
        let (f0, k, c) = f.law.linearise(q_eq);
        for i in 0..n {
            let e = lin.e[(i, f.dof)];
            a[(i, f.position)] -= e * k;
            a[(i, f.velocity)] -= e * c;
            c0[i] += e * (f0 + k * q_eq);
        }
    }
    // the forcing columns of the DoFs a pulse may push
    let e = DMatrix::from_fn(n, spec.pushed.len(), |i, j| lin.e[(i, spec.pushed[j])]);
    (a, lin.b, e, c0)
}

impl ExactLoop {
    pub(crate) fn new(
        spec: &LoopSpec<'_>,
        s: &SimSettings,
        sampled: bool,
    ) -> Result<Self, SimError> {
        let (a, b, e, c0) = effective_linear(spec);
        let n = a.nrows();
        let m = b.ncols();
        let nd = e.ncols();
        let k = &spec.controller.k;
        let (acl, bw) = if sampled {
            let mut bw = DMatrix::zeros(n, m + 1 + nd);
            bw.view_mut((0, 0), (n, m)).copy_from(&b);
            for i in 0..n {
                bw[(i, m)] = c0[i];
            }
            bw.view_mut((0, m + 1), (n, nd)).copy_from(&e);
            (a, bw)
        } else {
            let acl = &a - &b * k;
            let xr = DMatrix::from_column_slice(n, 1, &spec.controller.x_ref);
            let ur = DMatrix::from_column_slice(m, 1, &spec.controller.u_ref);
            let cc = &b * (ur + k * xr);
            let mut bw = DMatrix::zeros(n, 1 + nd);
            for i in 0..n {
                bw[(i, 0)] = c0[i] + cc[(i, 0)];
            }
            bw.view_mut((0, 1), (n, nd)).copy_from(&e);
            (acl, bw)
        };
        let (ad, bd) =
            zoh(&acl, &bw, s.dt).map_err(|err| setting("simulation", err.to_string()))?;
        let lti = DiscreteLti::from_matrices(&ad, &bd)
            .map_err(|err| setting("simulation", err.to_string()))?;
        Ok(ExactLoop {
            lti,
            a_c: acl,
            bw,
            controller: spec.controller.clone(),
            sampled,
            x_eq: spec.x_eq.to_vec(),
            pushed: spec.pushed.to_vec(),
            nx: n,
            nu: m,
            nd,
        })
    }

    pub(crate) fn run(
        &self,
        ctx: &RunCtx<'_>,
        d: &Disturbance,
        noise: &mut NoiseSampler<'_>,
        trial: &mut Trial,
    ) {
        if let Some(dof) = d.unpushed(&self.pushed) {
            for i in 0..self.nx {
                trial.x[i] = self.x_eq[i] + d.offset.get(i).copied().unwrap_or(0.0);
            }
            trial.rows = 1;
            trial.status = TrialStatus::Failed {
                reason: super::FailReason::UnpreparedPulse { dof },
                t: 0.0,
            };
            return;
        }
        if !self.sampled {
            return self.run_continuous(ctx, d, trial);
        }
        let (n, m, nd) = (self.nx, self.nu, self.nd);
        let s = ctx.settings;
        let steps = s.n_samples();
        let dt = s.dt;
        // scratch sized from the loop, once per trial (none per step)
        let wlen = if self.sampled { m + 1 + nd } else { 1 + nd };
        let mut w = vec![0.0; wlen];
        let mut y = vec![0.0; n];
        let mut u = vec![0.0; m];
        let ratio = ctx.ratio.unwrap_or(1);
        for i in 0..n {
            trial.x[i] = self.x_eq[i] + d.offset.get(i).copied().unwrap_or(0.0);
        }
        for k in 0..steps {
            let (head, tail) = trial.x.split_at_mut((k + 1) * n);
            let xk = &head[k * n..];
            // input at sample k
            if self.sampled {
                if k % ratio == 0 {
                    noise.measure(xk, &mut y);
                    self.controller.control(&y, &mut u[..m]);
                }
            } else {
                self.controller.control(xk, &mut u[..m]);
            }
            trial.u[k * m..(k + 1) * m].copy_from_slice(&u[..m]);
            trial.rows = k + 1;
            if let Some(reason) = ctx.check(xk) {
                trial.status = TrialStatus::Failed {
                    reason,
                    t: k as f64 * dt,
                };
                return;
            }
            if k + 1 == steps {
                break;
            }
            let off = if self.sampled {
                w[..m].copy_from_slice(&u[..m]);
                m
            } else {
                0
            };
            w[off] = 1.0;
            w[off + 1..off + 1 + nd].fill(0.0);
            let t0 = k as f64 * dt;
            let next = &mut tail[..n];
            match self.split_forcing(d, t0, dt, off) {
                None => {
                    d.add_forces_on(t0 + 0.5 * dt, &self.pushed, &mut w[off + 1..off + 1 + nd]);
                    // lengths are right by construction
                    let _ = self.lti.step(xk, &w[..wlen], next);
                }
                Some(forced) => {
                    // the held input through its columns, the pulses and constant exactly
                    w[off..off + 1 + nd].fill(0.0);
                    let _ = self.lti.step(xk, &w[..wlen], next);
                    for i in 0..n {
                        next[i] += forced[i];
                    }
                }
            }
        }
    }
}

impl ExactLoop {
    /// The exact forced response over `[t0, t0 + h]` of the constant and pulse columns of
    /// `B_w` (from column `off` on: `[1; tau]`) when a pulse edge falls strictly inside the
    /// step, `None` otherwise (the pulses are then constant over the step).
    pub(crate) fn split_forcing(
        &self,
        d: &Disturbance,
        t0: f64,
        h: f64,
        off: usize,
    ) -> Option<Vec<f64>> {
        let cuts = interior_edges(d, t0, h);
        if cuts.is_empty() {
            return None;
        }
        let n = self.nx;
        let nd = self.nd;
        let cols = self.bw.columns(off, 1 + nd).into_owned();
        let mut bounds = Vec::with_capacity(cuts.len() + 2);
        bounds.push(0.0);
        bounds.extend(cuts);
        bounds.push(h);
        let mut acc = nalgebra::DVector::zeros(n);
        for piece in bounds.windows(2) {
            let (a, b) = (piece[0], piece[1]);
            let mut w = nalgebra::DVector::zeros(1 + nd);
            w[0] = 1.0;
            let mut tau = vec![0.0; nd];
            d.add_forces_on(t0 + 0.5 * (a + b), &self.pushed, &mut tau);
            for j in 0..nd {
                w[1 + j] = tau[j];
            }
            // e^{A (h - b)} G(b - a) w, with the pieces' matrices exact (the expm of each)
            let (_, g) = zoh(&self.a_c, &cols, b - a).ok()?;
            let (phi_rest, _) = zoh(&self.a_c, &DMatrix::zeros(n, 0), h - b).ok()?;
            acc += phi_rest * (g * w);
        }
        Some(acc.iter().copied().collect())
    }
}

/// Pulse edges strictly inside `(t0, t0 + h)`, sorted (an edge within a hair of the step's
/// ends belongs to the grid).
pub(crate) fn interior_edges(d: &Disturbance, t0: f64, h: f64) -> Vec<f64> {
    let tol = 1e-9 * h;
    let mut v: Vec<f64> = d
        .pulses
        .iter()
        .flat_map(|p| [p.start, p.start + p.duration])
        .map(|t| t - t0)
        .filter(|&s| s > tol && s < h - tol)
        .collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// `out = A x + c` for any `n`.
#[inline(always)]
fn propagate_dyn(n: usize, a: &[f64], c: &[f64], x: &[f64], out: &mut [f64]) {
    for i in 0..n {
        let row = &a[i * n..(i + 1) * n];
        let mut acc = c[i];
        for j in 0..n {
            acc += row[j] * x[j];
        }
        out[i] = acc;
    }
}

impl ExactLoop {
    /// Continuous feedback: the closed loop is autonomous between pulses, `x_{k+1} = Phi x_k + c
    /// (+ Gamma_tau tau_k)`, propagated with fixed-size kernels; limits are checked on the
    /// trajectory afterwards (an LTI state past a limit is never fed back).
    fn run_continuous(&self, ctx: &RunCtx<'_>, d: &Disturbance, trial: &mut Trial) {
        let (n, m, nd) = (self.nx, self.nu, self.nd);
        let s = ctx.settings;
        let steps = s.n_samples();
        let dt = s.dt;
        let ad = &self.lti.ad;
        let bd = &self.lti.bd;
        let w = 1 + nd;
        let c: Vec<f64> = (0..n).map(|i| bd[i * w]).collect();
        let mut ck = c.clone();
        let mut tau = vec![0.0; nd];
        // pulse windows, as step ranges
        let pulse_steps: Vec<(usize, usize)> = d
            .pulses
            .iter()
            .map(|p| {
                (
                    (p.start / dt).floor() as usize,
                    ((p.start + p.duration) / dt).ceil() as usize,
                )
            })
            .collect();
        for i in 0..n {
            trial.x[i] = self.x_eq[i] + d.offset.get(i).copied().unwrap_or(0.0);
        }
        let x0: Vec<f64> = trial.x[..n].to_vec();
        let mut forcing = |k: usize, ck: &mut [f64]| -> bool {
            if !pulse_steps.iter().any(|&(a, b)| k >= a && k <= b) {
                return false;
            }
            let t0 = k as f64 * dt;
            if let Some(forced) = self.split_forcing(d, t0, dt, 0) {
                ck[..n].copy_from_slice(&forced);
                return true;
            }
            tau[..nd].fill(0.0);
            d.add_forces_on(t0 + 0.5 * dt, &self.pushed, &mut tau[..nd]);
            for i in 0..n {
                let mut acc = c[i];
                for j in 0..nd {
                    acc += bd[i * w + 1 + j] * tau[j];
                }
                ck[i] = acc;
            }
            true
        };
        match n {
            2 => run_fixed::<2>(ad, &c, &x0, steps, &mut trial.x, &pulse_steps, &mut forcing),
            4 => run_fixed::<4>(ad, &c, &x0, steps, &mut trial.x, &pulse_steps, &mut forcing),
            6 => run_fixed::<6>(ad, &c, &x0, steps, &mut trial.x, &pulse_steps, &mut forcing),
            8 => run_fixed::<8>(ad, &c, &x0, steps, &mut trial.x, &pulse_steps, &mut forcing),
            _ => {
                for k in 0..steps.saturating_sub(1) {
                    let (head, tail) = trial.x.split_at_mut((k + 1) * n);
                    let xk = &head[k * n..];
                    let next = &mut tail[..n];
                    let cvec: &[f64] = if forcing(k, &mut ck) { &ck } else { &c };
                    propagate_dyn(n, ad, cvec, xk, next);
                }
            }
        }
        // u = u* - K (x - x*) = (u* + K x*) - K x (no saturation on this path)
        if self.controller.saturation.is_none() {
            let kk = &self.controller.k;
            for r in 0..m {
                let off = self.controller.u_ref[r]
                    + (0..n)
                        .map(|j| kk[(r, j)] * self.controller.x_ref[j])
                        .sum::<f64>();
                let krow: Vec<f64> = (0..n).map(|j| kk[(r, j)]).collect();
                for (xk, uk) in trial.x.chunks_exact(n).zip(trial.u.chunks_exact_mut(m)) {
                    let mut acc = 0.0;
                    for j in 0..n {
                        acc += krow[j] * xk[j];
                    }
                    uk[r] = off - acc;
                }
            }
        } else {
            for (xk, uk) in trial.x.chunks_exact(n).zip(trial.u.chunks_exact_mut(m)) {
                self.controller.control(xk, uk);
            }
        }
        trial.rows = steps;
        // without state limits, one vectorised pass decides (NaN fails `<=`)
        let lim = ctx.settings.divergence;
        if ctx.limits.is_empty() && trial.x[..steps * n].iter().all(|v| v.abs() <= lim) {
            return;
        }
        for k in 0..steps {
            let xk = &trial.x[k * n..(k + 1) * n];
            if let Some(reason) = ctx.check(xk) {
                trial.rows = k + 1;
                trial.status = TrialStatus::Failed {
                    reason,
                    t: k as f64 * dt,
                };
                return;
            }
        }
    }
}

/// One step `x <- A x + c` with fixed `N`, products summed pairwise to shorten the dependency
/// chain between steps.
#[inline(always)]
fn step_fixed<const N: usize>(rows: &[[f64; N]; N], c: &[f64; N], x: &[f64; N]) -> [f64; N] {
    let mut next = [0.0; N];
    for i in 0..N {
        let r = &rows[i];
        let mut p = [0.0; N];
        for j in 0..N {
            p[j] = r[j] * x[j];
        }
        let mut width = N;
        while width > 1 {
            let half = width / 2;
            for j in 0..half {
                p[j] += p[width - 1 - j];
            }
            width -= half;
        }
        next[i] = p[0] + c[i];
    }
    next
}

/// The whole propagation with the state in registers (`N` fixed): `x_{k+1} = A x_k + c_k`; the
/// forcing closure is called only on steps inside a pulse window (`windows`, inclusive step
/// ranges), so the steps between pulses run a call-free loop.
#[inline(always)]
fn run_fixed<const N: usize>(
    a: &[f64],
    c: &[f64],
    x0: &[f64],
    steps: usize,
    out: &mut [f64],
    windows: &[(usize, usize)],
    forcing: &mut impl FnMut(usize, &mut [f64]) -> bool,
) {
    let a = &a[..N * N];
    let mut rows = [[0.0; N]; N];
    for i in 0..N {
        rows[i].copy_from_slice(&a[i * N..(i + 1) * N]);
    }
    let mut cc = [0.0; N];
    cc.copy_from_slice(&c[..N]);
    let mut x = [0.0; N];
    x.copy_from_slice(&x0[..N]);
    let mut ck = [0.0; N];
    let out = &mut out[..steps * N];
    out[..N].copy_from_slice(&x);
    let last = steps.saturating_sub(1);
    let mut k = 0;
    while k < last {
        // the next step at which a pulse window starts (or the end)
        let next_window = windows
            .iter()
            .filter(|w| w.1 >= k)
            .map(|w| w.0.max(k))
            .min()
            .unwrap_or(last)
            .min(last);
        // call-free stretch
        let mut chunks = out[(k + 1) * N..(next_window + 1) * N].chunks_exact_mut(N);
        for o in &mut chunks {
            x = step_fixed(&rows, &cc, &x);
            o.copy_from_slice(&x);
        }
        k = next_window;
        if k >= last {
            break;
        }
        let cv = if forcing(k, &mut ck) { ck } else { cc };
        x = step_fixed(&rows, &cv, &x);
        out[(k + 1) * N..(k + 2) * N].copy_from_slice(&x);
        k += 1;
    }
}
