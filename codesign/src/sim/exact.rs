//! The exact path: zero-order-hold discretisation of a linear loop on the output grid.

use nalgebra::DMatrix;
use solvers::ode::{DiscreteLti, zoh};

use super::noise::NoiseSampler;
use super::{
    Disturbance, LoopSpec, MAX_CHANNELS, RunCtx, SimError, SimSettings, Trial, TrialStatus, setting,
};
use crate::control::Controller;

/// A linear loop discretised at the output step.
#[derive(Debug, Clone)]
pub(crate) struct ExactLoop {
    /// `x_{k+1} = Ad x_k + Bd w_k` with `w = [u; 1; tau]` (sampled) or `w = [1; tau]` (continuous).
    lti: DiscreteLti,
    controller: Controller,
    sampled: bool,
    x_eq: Vec<f64>,
    nx: usize,
    nu: usize,
    nd: usize,
}

/// The loop's continuous-time matrices: `x' = A_eff x + B u + c0 + E tau` with every linear
/// component and the matrix adaptation folded into `A_eff`.
/// `(A_eff, B, E, c0)` of a linear loop.
pub fn effective_linear(
    spec: &LoopSpec<'_>,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
    let lin = spec.plant.linearise(spec.x_eq, &vec![0.0; spec.plant.nu()]);
    let mut a = lin.a.clone();
    if let Some(d) = spec.delta_a {
        a += d;
    }
    let n = a.nrows();
    let mut c0 = vec![0.0; n];
    for f in spec.forces {
        let (f0, k, c) = f.law.linearise(0.0);
        for i in 0..n {
            let e = lin.e[(i, f.dof)];
            a[(i, f.position)] -= e * k;
            a[(i, f.velocity)] -= e * c;
            c0[i] += e * f0;
        }
    }
    (a, lin.b, lin.e, c0)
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
            controller: spec.controller.clone(),
            sampled,
            x_eq: spec.x_eq.to_vec(),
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
        let (n, m, nd) = (self.nx, self.nu, self.nd);
        let s = ctx.settings;
        let steps = s.n_samples();
        let dt = s.dt;
        let mut w = [0.0; 2 * MAX_CHANNELS + 1];
        let wlen = if self.sampled { m + 1 + nd } else { 1 + nd };
        let mut y = vec![0.0; n];
        let mut u = [0.0; MAX_CHANNELS];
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
            d.add_mean_forces(t0, t0 + dt, &mut w[off + 1..off + 1 + nd]);
            let next = &mut tail[..n];
            // lengths are right by construction
            let _ = self.lti.step(xk, &w[..wlen], next);
        }
    }
}
