//! Forward sensitivities of a nonlinear loop's trial to the study's parameters: `S = dx/dp`
//! integrated with the state and the cost, `S' = f_x S + f_p`, and the cost's derivative
//! `d/dt dJ = 2 e^T Gamma S + 2 u^T gamma du`, by the trial's own integrator (Dormand-Prince
//! with its error control over the whole augmented state for continuous feedback, RK4 with the
//! input held for sampled feedback).
//!
//! `f_x` is the closed loop's Jacobian at the current point: the plant's (central differences
//! of its right-hand side in the state, the input and the generalised forces, at the point's own
//! input and forces: accurate to about 1e-9 relative, far inside the integrator's tolerance),
//! the components' `dF/dq`, `dF/dqd`
//! ([`ForceLaw::gradient`](crate::component_law::ForceLaw::gradient)), the matrix adaptation,
//! and the feedback `-K` on the channels not saturated. `f_p` comes from the parameter
//! directions ([`ParamDirection`]): the adaptation's `dM`, each component's `dF/dp` (given as
//! weighted laws, a difference in the parameter, exact for laws affine in it), and the gain's
//! `dK` (co-design). A sampled loop's held input gets `du = -K S(t_k) - dK (y_k - x*)` at every
//! sample, so RK4 on the augmented state is the exact derivative of the trial's own RK4 map.

use solvers::ode::{Dopri5, Dopri5Settings, OdeStatus, OdeSystem, Rk4};

use super::noise::NoiseSampler;
use super::nonlinear::NonlinearLoop;
use super::{Disturbance, Method, RunCtx};
use crate::component_law::AppliedForce;

/// One parameter's direction of a nonlinear loop.
#[derive(Debug, Clone)]
pub struct ParamDirection {
    /// `d delta_A / dp` (row-major `n x n`), for a matrix adaptation.
    pub d_delta: Option<Vec<f64>>,
    /// `dF/dp` of the components as weighted laws at their DoFs: `sum_j w_j F_j(q, qd)`.
    pub d_forces: Vec<(AppliedForce, f64)>,
    /// `dK` (`m x n`, row-major), zero for a fixed gain.
    pub dk: Vec<f64>,
    /// `d u* / dp` (the feed-forward's derivative).
    pub du_ref: Vec<f64>,
}

/// The derivatives of one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSensitivity {
    /// `int e^T Gamma e + u^T gamma u dt` over the window (the sensitivity run's own).
    pub j: f64,
    /// `dJ_window / dp` per direction.
    pub dj: Vec<f64>,
    /// `x(T)`.
    pub x_end: Vec<f64>,
    /// `dx(T) / dp` per direction.
    pub dx_end: Vec<Vec<f64>>,
}

/// The augmented right-hand side `[x; J_s; J_u; (S_i; dJ_s,i; dJ_u,i) per direction]`.
struct SensRhs<'a> {
    l: &'a NonlinearLoop,
    d: &'a Disturbance,
    dirs: &'a [ParamDirection],
    /// The held input and its derivatives (sampled feedback).
    held: Option<(&'a [f64], &'a [Vec<f64>])>,
}

impl SensRhs<'_> {
    fn block(&self) -> usize {
        self.l.nx + 2
    }

    /// Central-difference Jacobians of the plant's right-hand side in `x`, `u` and `tau`.
    fn jacobians(&self, x: &[f64], u: &[f64], tau: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let l = self.l;
        let (n, m, nd) = (l.nx, l.nu, l.nd);
        let plant = &l.plant;
        let mut fp = vec![0.0; n];
        let mut fm = vec![0.0; n];
        let step = |v: f64| 1e-6 * v.abs().max(1.0);
        let mut col = |which: usize, j: usize, out: &mut [f64], cols: usize| {
            let (mut xx, mut uu, mut tt) = (x.to_vec(), u.to_vec(), tau.to_vec());
            let v = [x, u, tau][which][j];
            let h = step(v);
            let set =
                |xx: &mut Vec<f64>, uu: &mut Vec<f64>, tt: &mut Vec<f64>, val: f64| match which {
                    0 => xx[j] = val,
                    1 => uu[j] = val,
                    _ => tt[j] = val,
                };
            set(&mut xx, &mut uu, &mut tt, v + h);
            plant.rhs(&xx, &uu, &tt, &mut fp);
            set(&mut xx, &mut uu, &mut tt, v - h);
            plant.rhs(&xx, &uu, &tt, &mut fm);
            for i in 0..n {
                out[i * cols + j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        };
        let mut jx = vec![0.0; n * n];
        let mut ju = vec![0.0; n * m];
        let mut jt = vec![0.0; n * nd];
        for j in 0..n {
            col(0, j, &mut jx, n);
        }
        for j in 0..m {
            col(1, j, &mut ju, m);
        }
        for j in 0..nd {
            col(2, j, &mut jt, nd);
        }
        (jx, ju, jt)
    }
}

impl OdeSystem for SensRhs<'_> {
    fn dim(&self) -> usize {
        self.block() * (1 + self.dirs.len())
    }

    fn rhs(&self, t: f64, z: &[f64], dz: &mut [f64]) {
        let l = self.l;
        let (n, m, nd) = (l.nx, l.nu, l.nd);
        let x = &z[..n];
        let mut ubuf = vec![0.0; m];
        let u: &[f64] = match self.held {
            Some((h, _)) => h,
            None => {
                l.controller.control(x, &mut ubuf);
                &ubuf
            }
        };
        let mut tau = vec![0.0; nd];
        for f in &l.forces {
            tau[f.dof] += f.law.force(x[f.position], x[f.velocity]);
        }
        self.d.add_forces(t, &mut tau);
        l.plant.rhs(x, u, &tau, &mut dz[..n]);
        if let Some(dm) = l.delta_rm.as_deref() {
            for i in 0..n {
                dz[i] += (0..n).map(|j| dm[i * n + j] * x[j]).sum::<f64>();
            }
        }
        let cost = l
            .cost
            .as_ref()
            .expect("a sensitivity run integrates the cost");
        let (rs, ri) = cost.rates(x, u);
        dz[n] = rs;
        dz[n + 1] = ri;
        let (jx, ju, jt) = self.jacobians(x, u, &tau);
        let a = self.open_loop_jacobian(x, jx, &jt);
        let pass = self.passing(x);
        let e: Vec<f64> = (0..n).map(|i| x[i] - cost.reference[i]).collect();
        let b = self.block();
        let mut du = vec![0.0; m];
        let mut dtau = vec![0.0; nd];
        for (di, dir) in self.dirs.iter().enumerate() {
            let off = b * (1 + di);
            let s = &z[off..off + n];
            self.input_derivative(di, x, s, &pass, &mut du);
            dtau.fill(0.0);
            for (f, w) in &dir.d_forces {
                dtau[f.dof] += w * f.law.force(x[f.position], x[f.velocity]);
            }
            // S' = f_x S + f_u du + f_tau dtau (+ d delta_A x)
            for i in 0..n {
                let mut acc = 0.0;
                for r in 0..n {
                    acc += a[i * n + r] * s[r];
                }
                for j in 0..m {
                    acc += ju[i * m + j] * du[j];
                }
                for j in 0..nd {
                    acc += jt[i * nd + j] * dtau[j];
                }
                if let Some(dd) = &dir.d_delta {
                    acc += (0..n).map(|r| dd[i * n + r] * x[r]).sum::<f64>();
                }
                dz[off + i] = acc;
            }
            dz[off + n] = 2.0 * quad_mixed(&cost.gamma_x, &e, s);
            dz[off + n + 1] = 2.0 * quad_mixed(&cost.gamma_u, u, &du);
        }
    }
}

impl SensRhs<'_> {
    /// The channels where continuous feedback passes (not saturated); every channel of a held
    /// input (its derivative was set at the sample).
    fn passing(&self, x: &[f64]) -> Vec<bool> {
        let c = &self.l.controller;
        let mut pass = vec![true; self.l.nu];
        if self.held.is_none()
            && let Some(lim) = &c.saturation
        {
            for (j, p) in pass.iter_mut().enumerate().take(self.l.nu) {
                let v: f64 = c.u_ref[j]
                    - (0..self.l.nx)
                        .map(|i| c.k[(j, i)] * (x[i] - c.x_ref[i]))
                        .sum::<f64>();
                *p = v.abs() <= lim[j];
            }
        }
        pass
    }

    /// The plant's state Jacobian with the components' `dF/dq`, `dF/dqd` through `f_tau` and
    /// the matrix adaptation (the feedback enters through `du`).
    fn open_loop_jacobian(&self, x: &[f64], jx: Vec<f64>, jt: &[f64]) -> Vec<f64> {
        let l = self.l;
        let (n, nd) = (l.nx, l.nd);
        let mut a = jx;
        if let Some(dm) = l.delta_rm.as_deref() {
            for (ai, di) in a.iter_mut().zip(dm) {
                *ai += di;
            }
        }
        for f in &l.forces {
            let (_, dq, dqd) = f.law.gradient(x[f.position], x[f.velocity]);
            for i in 0..n {
                a[i * n + f.position] += jt[i * nd + f.dof] * dq;
                a[i * n + f.velocity] += jt[i * nd + f.dof] * dqd;
            }
        }
        a
    }

    /// The input's derivative along direction `di`: the held one, or continuous feedback's
    /// `du* - dK (x - x*) - K S` on the channels that pass.
    fn input_derivative(&self, di: usize, x: &[f64], s: &[f64], pass: &[bool], du: &mut [f64]) {
        if let Some((_, dus)) = self.held {
            du.copy_from_slice(&dus[di]);
            return;
        }
        let (n, c, dir) = (self.l.nx, &self.l.controller, &self.dirs[di]);
        for (j, v) in du.iter_mut().enumerate() {
            *v = if pass[j] {
                dir.du_ref[j]
                    - (0..n)
                        .map(|r| dir.dk[j * n + r] * (x[r] - c.x_ref[r]) + c.k[(j, r)] * s[r])
                        .sum::<f64>()
            } else {
                0.0
            };
        }
    }
}

/// `a^T W b`.
fn quad_mixed(w: &nalgebra::DMatrix<f64>, a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..a.len() {
        for j in 0..b.len() {
            s += a[i] * w[(i, j)] * b[j];
        }
    }
    s
}

impl NonlinearLoop {
    /// The trial of disturbance `d` with its forward sensitivities along `dirs` (`None` if the
    /// trial fails: a limit, divergence, or the integrator's stop).
    pub(crate) fn run_sensitivity(
        &self,
        ctx: &RunCtx<'_>,
        d: &Disturbance,
        noise: &mut NoiseSampler<'_>,
        dirs: &[ParamDirection],
    ) -> Option<TrialSensitivity> {
        self.cost.as_ref()?;
        // a tracking loop, and a loop on the Rosenbrock path (its trials are not Dormand-Prince's:
        // the caller differentiates them otherwise)
        if self.tracking.is_some() || self.method == Method::Rosenbrock {
            return None;
        }
        let (n, m) = (self.nx, self.nu);
        let b = n + 2;
        let dim = b * (1 + dirs.len());
        let mut z = vec![0.0; dim];
        for (i, zi) in z.iter_mut().enumerate().take(n) {
            *zi = self.x_eq[i] + d.offset.get(i).copied().unwrap_or(0.0);
        }
        let s = ctx.settings;
        if self.method == Method::Rk4 {
            let steps = s.n_samples();
            let h = s.dt / s.substeps as f64;
            let ratio = ctx.ratio.unwrap_or(1);
            let mut rk = Rk4::new(dim).ok()?;
            let mut y = vec![0.0; n];
            let mut held = vec![0.0; m];
            let mut dheld = vec![vec![0.0; m]; dirs.len()];
            for k in 0..steps {
                ctx.check(&z[..n]).map_or(Some(()), |_| None)?;
                if k + 1 == steps {
                    break;
                }
                if k % ratio == 0 {
                    noise.measure(&z[..n], &mut y);
                    self.controller.control(&y, &mut held);
                    self.held_derivative(&y, &z, dirs, &mut dheld);
                }
                let sys = SensRhs {
                    l: self,
                    d,
                    dirs,
                    held: Some((&held, &dheld)),
                };
                let t0 = k as f64 * s.dt;
                for j in 0..s.substeps {
                    let _ = rk.step_inplace(&sys, t0 + j as f64 * h, &mut z, h);
                }
            }
        } else {
            let settings = Dopri5Settings {
                rtol: s.rtol,
                atol: s.atol,
                max_steps: s.max_steps,
                ..Default::default()
            };
            let mut ode = Dopri5::new(dim, settings).ok()?;
            let sys = SensRhs {
                l: self,
                d,
                dirs,
                held: None,
            };
            let grid = s.grid();
            let end = *grid.last()?;
            let mut out = vec![0.0; dim];
            let events = super::nonlinear::LimitEvents {
                limits: ctx.limits,
                divergence: s.divergence,
                n,
            };
            let bps = d.breakpoints(s.horizon);
            let o = ode
                .integrate(&sys, 0.0, &z, &[end], &mut out, &events, &bps)
                .ok()?;
            if o.status != OdeStatus::Completed {
                return None;
            }
            z = out;
        }
        Some(TrialSensitivity {
            j: z[n] + z[n + 1],
            dj: (0..dirs.len())
                .map(|i| z[b * (1 + i) + n] + z[b * (1 + i) + n + 1])
                .collect(),
            x_end: z[..n].to_vec(),
            dx_end: (0..dirs.len())
                .map(|i| z[b * (1 + i)..b * (1 + i) + n].to_vec())
                .collect(),
        })
    }

    /// The held input's derivative at a sample: `du = du* - dK (y - x*) - K S`, zero where the
    /// input saturates.
    fn held_derivative(&self, y: &[f64], z: &[f64], dirs: &[ParamDirection], out: &mut [Vec<f64>]) {
        let (n, m) = (self.nx, self.nu);
        let c = &self.controller;
        let b = n + 2;
        for (i, dir) in dirs.iter().enumerate() {
            let s = &z[b * (1 + i)..b * (1 + i) + n];
            for j in 0..m {
                let v: f64 = c.u_ref[j]
                    - (0..n)
                        .map(|r| c.k[(j, r)] * (y[r] - c.x_ref[r]))
                        .sum::<f64>();
                let saturated = c.saturation.as_ref().is_some_and(|lim| v.abs() > lim[j]);
                out[i][j] = if saturated {
                    0.0
                } else {
                    dir.du_ref[j]
                        - (0..n)
                            .map(|r| dir.dk[j * n + r] * (y[r] - c.x_ref[r]) + c.k[(j, r)] * s[r])
                            .sum::<f64>()
                };
            }
        }
    }
}
