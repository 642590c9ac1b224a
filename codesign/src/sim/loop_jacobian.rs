//! The analytic Jacobian of a continuous URDF loop's right-hand side, for the Rosenbrock route
//! (Rodas5P's order needs the exact Jacobian; finite differences cost one right-hand side per
//! state).
//!
//! With `x = (q, v)`, `x' = (v, qdd)` and `qdd = fd(q, v, tau(x, t))`, where the joints are
//! driven by the feedback `u = u_ff(t) - K (x - x_ref(t))` on the actuated joints and the
//! component forces `f(q_i, qd_i)`:
//!
//! ```text
//! d qdd / dx = [d fd/dq, d fd/dv] + M^-1 (S (-K) + d tau_components / dx)
//! ```
//!
//! (`fd`'s partials from [`ForwardJacobian`], exact; the components' by a forward difference
//! of each scalar law, two evaluations each). A plant matrix adaptation `delta` adds itself;
//! the integrated cost's rows are `2 Gamma_s e` and `2 gamma_s u (-K)` (`_s`: the symmetric
//! part), its columns zero. Loops this does not cover (another plant kind, a saturated or
//! integrating law, computed torque, a held input) keep the finite-difference Jacobian.

use solvers::rbd::ForwardJacobian;

use super::nonlinear::NonlinearLoop;
use crate::plant::Plant;

impl NonlinearLoop {
    /// Whether [`analytic_jacobian`](Self::analytic_jacobian) covers this loop's continuous
    /// feedback: a URDF plant under a linear feedback law `u_ff - K (x - x_ref)` (no
    /// saturation, no integrators, not computed torque).
    pub(super) fn has_analytic_jacobian(&self) -> bool {
        matches!(self.plant, Plant::Urdf(_))
            && self.controller.saturation.is_none()
            && self.ni() == 0
            && (self.tracking.is_none() || self.separable_feedforward)
    }

    /// Writes `df/dx` at `x` (row-major `dim x dim`, `dim = nx + 2` with the integrated cost)
    /// given `f = f(t, x)`, the input `u` at `x` and the cost's error reference `e_ref`;
    /// `work` holds `nv (nx + 1)` numbers. `false` (nothing usable written) where the mass
    /// matrix cannot be factored.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn analytic_jacobian(
        &self,
        x: &[f64],
        f: &[f64],
        u: &[f64],
        e_ref: &[f64],
        fj: &mut ForwardJacobian,
        work: &mut [f64],
        jac: &mut [f64],
    ) -> bool {
        let Plant::Urdf(p) = &self.plant else {
            return false;
        };
        let (nx, dim) = (self.nx, self.dim());
        let nv = nx / 2;
        let (qdd, dtau) = work.split_at_mut(nv);
        // the robot's own acceleration: `f` less the adaptation's linear term
        for i in 0..nv {
            qdd[i] = f[nv + i];
            if let Some(m) = &self.delta_rm {
                let row = &m[(nv + i) * nx..(nv + i + 1) * nx];
                qdd[i] -= row.iter().zip(&x[..nx]).map(|(a, b)| a * b).sum::<f64>();
            }
        }
        if fj.compute(p.model(), &x[..nv], &x[nv..nx], qdd).is_err() {
            return false;
        }
        // d tau / dx (nv x nx): the feedback on the actuated joints, the components
        dtau.fill(0.0);
        let k = &self.controller.k;
        for (kk, &j) in p.actuated().iter().enumerate() {
            for c in 0..nx {
                dtau[j * nx + c] -= k[(kk, c)];
            }
        }
        for fc in &self.forces {
            let (q, qd) = (x[fc.position], x[fc.velocity]);
            let f0 = fc.law.force(q, qd);
            for (s, z) in [(fc.position, q), (fc.velocity, qd)] {
                let h = (f64::EPSILON * z.abs().max(1e-5)).sqrt();
                let zh = z + h;
                let fh = if s == fc.position {
                    fc.law.force(zh, qd)
                } else {
                    fc.law.force(q, zh)
                };
                dtau[fc.dof * nx + s] += (fh - f0) / (zh - z);
            }
        }
        jac.fill(0.0);
        for i in 0..nv {
            jac[i * dim + nv + i] = 1.0;
            let row = &mut jac[(nv + i) * dim..(nv + i) * dim + nx];
            row[..nv].copy_from_slice(&fj.ddq_dq()[i * nv..(i + 1) * nv]);
            row[nv..].copy_from_slice(&fj.ddq_dv()[i * nv..(i + 1) * nv]);
        }
        let mut col = [0.0; 64];
        let col = if nv <= 64 {
            &mut col[..nv]
        } else {
            return false;
        };
        for c in 0..nx {
            for i in 0..nv {
                col[i] = dtau[i * nx + c];
            }
            if col.iter().all(|&v| v == 0.0) {
                continue;
            }
            fj.solve_mass(col);
            for i in 0..nv {
                jac[(nv + i) * dim + c] += col[i];
            }
        }
        if let Some(m) = &self.delta_rm {
            for i in 0..nx {
                for j in 0..nx {
                    jac[i * dim + j] += m[i * nx + j];
                }
            }
        }
        if let Some(cost) = &self.cost {
            let (rs, ri) = (nx, nx + 1);
            let (g, gu) = (&cost.gamma_x, &cost.gamma_u);
            for j in 0..nx {
                let mut s = 0.0;
                for i in 0..nx {
                    s += (g[(i, j)] + g[(j, i)]) * (x[i] - e_ref[i]);
                }
                jac[rs * dim + j] = s;
            }
            let m = u.len();
            for kk in 0..m {
                let mut dri = 0.0;
                for l in 0..m {
                    dri += (gu[(kk, l)] + gu[(l, kk)]) * u[l];
                }
                if dri != 0.0 {
                    for j in 0..nx {
                        jac[ri * dim + j] -= dri * k[(kk, j)];
                    }
                }
            }
        }
        true
    }
}
