//! The structured Jacobian of a continuous URDF loop's right-hand side, for the Rosenbrock
//! route: finite differences of the whole right-hand side cost one forward dynamics (and the
//! law) per state; this costs one inverse dynamics per state (about half as much), a mass
//! matrix and its Cholesky factor. Measured on the 3 s UR5 task trial (`examples/ur5_trial.rs`):
//! 107 k instructions per Jacobian against about 150 k, the trial 670 M against 787 M.
//!
//! With `x = (q, v)`, `x' = (v, qdd)` and `qdd = fd(q, v, tau(x, t))`, where the joints are
//! driven by the feedback `u = u_ff(t) - K (x - x_ref(t))` on the actuated joints and the
//! component forces `f(q_i, qd_i)`:
//!
//! ```text
//! d qdd / dx = [d fd/dq, d fd/dv] + M^-1 (S (-K) + d tau_components / dx)
//! ```
//!
//! (`fd`'s partials from [`ForwardJacobian`], by forward differences of the inverse dynamics
//! at the step of the finite-difference Jacobian they replace; the feedback's exact; the
//! components' by a forward difference of each scalar law, two evaluations each). A plant matrix adaptation `delta` adds itself;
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

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::super::{LoopSpec, Path, Prepared};
    use crate::component_law::{AppliedForce, ForceLaw};
    use crate::problem::{Problem, Source};

    const UR5: &str = r#"
[plant]
kind = "urdf"
file = "robots/ur5/ur5_robot.urdf"
operating_point = { shoulder_lift_joint = -1.0, elbow_joint = 1.0, wrist_1_joint = -1.5708 }

[controller]
CONTROLLER

[simulation]
horizon = 3.0
dt = 0.01
method = "rosenbrock"

TASK

[cost]
state_weight = [1.0, 2.0, 0.5, 1.0, 1.0, 1.0, 0.1, 0.0, 0.2, 0.0, 0.0, 0.3]
input_weight = [0.1, 0.01, 0.0, 0.2, 0.0, 0.0]
settle_weight = 0.0
"#;

    const TASK: &str = r#"[task]
reference = { shoulder_lift_joint = { waypoints = [[0.0, -1.0], [0.8, -0.4], [3.0, -1.0]] }, wrist_3_joint = "0.2*sin(2*pi*0.5*t)" }"#;

    /// The analytic Jacobian against central differences of the right-hand side, at a state
    /// off the reference with the joints moving, along a task (PD + inverse dynamics) and
    /// regulating (LQR), with a spring-damper at the shoulder; `None` for computed torque.
    fn check(controller: &str, task: &str) -> Option<f64> {
        let text = UR5.replace("CONTROLLER", controller).replace("TASK", task);
        let src = Source {
            name: "jac.toml",
            text: &text,
        };
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems");
        let p = Problem::from_source(&src, "jac", Some(&dir)).unwrap();
        let forces = [AppliedForce {
            dof: 1,
            position: 1,
            velocity: 7,
            law: ForceLaw::Linear {
                k: 40.0,
                c: 3.0,
                q0: -1.0,
            },
        }];
        let spec = LoopSpec {
            plant: &p.plant,
            controller: &p.controller,
            delta_a: None,
            forces: &forces,
            limits: &p.limits,
            x_eq: &p.x_eq,
            task: p.task.as_ref(),
            pushed: &p.pushed,
        };
        let prepared = Prepared::new(&spec, &p.sim)
            .unwrap()
            .integrating_cost(&p.cost.running());
        let Path::Nonlinear(l) = &prepared.path else {
            panic!("a nonlinear loop");
        };
        let mut x = vec![0.0; l.dim()];
        let offsets = [
            0.1, -0.9, 1.2, -1.4, -1.5, 0.3, 0.5, -0.7, 0.4, 1.1, -0.6, 0.8,
        ];
        x[..12].copy_from_slice(&offsets);
        let (analytic, fd) = l.jacobians(&p.disturbances[0].0, 0.37, &x);
        let analytic = analytic?;
        let scale = fd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let n = l.dim();
        for j in n - 2..n {
            assert!(
                (0..n).all(|i| analytic[i * n + j] == 0.0),
                "cost column {j}"
            );
        }
        Some(
            analytic
                .iter()
                .zip(&fd)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
                / scale,
        )
    }

    #[test]
    fn analytic_jacobian_matches_central_differences() {
        let pd = "kind = \"pd\"\nkp = 2000.0\nkd = 100.0\nfeedforward = \"inverse_dynamics\"";
        let lqr = "kind = \"lqr\"\nq = [100.0, 100.0, 100.0, 100.0, 100.0, 100.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\nr = [0.01, 0.01, 0.01, 0.01, 0.01, 0.01]";
        for (law, task) in [(pd, TASK), (lqr, "")] {
            let e = check(law, task).expect("an analytic Jacobian");
            assert!(
                e < 1e-6,
                "{law}: largest difference {e:e} of the largest entry"
            );
        }
        let ct = "kind = \"computed_torque\"\nkp = 400.0\nkd = 40.0";
        assert!(check(ct, TASK).is_none());
    }
}
