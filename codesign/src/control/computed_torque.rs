//! [`ComputedTorque`]: `u = M(q) (qdd_ref + kd edot + kp e) + h(q, qd)` of the nominal model
//! (`h` = Coriolis, centrifugal, gravity, damping and friction), `e = q_ref - q`: the inverse
//! dynamics evaluated at the measured state with the commanded acceleration, so that on the
//! nominal plant every actuated joint's error obeys `edd + kd edot + kp e = 0`.
//!
//! `kp` (1/s^2) and `kd` (1/s) are per input, for the joint it drives; an unactuated joint is
//! commanded its reference acceleration, and only the actuated joints' torques are applied
//! ([`NominalDynamics::inputs_for`]): exact feedback linearisation when every joint is actuated,
//! the collocated part of it otherwise (the cart-pole's cart).
//!
//! Its linear equivalent at the operating point, for the loop's margins and reports
//! ([`ComputedTorque::linear_gain`]): with `P` the map from generalised forces to inputs,
//! `M0 = M(q0)` and the inverse dynamics' Jacobians at rest,
//! `K = P [M0 Kp - dtau/dq, M0 Kd - dtau/dqd]`, `Kp`, `Kd` diagonal over the DoFs.

use std::sync::Arc;

use nalgebra::DMatrix;

use super::ControllerError;
use super::dynamics::{LawScratch, NominalDynamics};
use crate::task::ReferencePoint;

/// A computed-torque law (see the module docs).
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    /// Proportional gains (1/s^2), per input.
    pub kp: Vec<f64>,
    /// Derivative gains (1/s), per input.
    pub kd: Vec<f64>,
    /// Per input: the DoF it drives.
    pub dofs: Vec<usize>,
    dynamics: Arc<NominalDynamics>,
}

impl ComputedTorque {
    /// Checks the gains (one per input, finite, `>= 0`) against the plant with joints.
    pub fn new(
        kp: Vec<f64>,
        kd: Vec<f64>,
        dofs: Vec<usize>,
        dynamics: Arc<NominalDynamics>,
    ) -> Result<Self, ControllerError> {
        if !dynamics.has_joints() {
            return Err(ControllerError::Value {
                what: "controller.kind".into(),
                message: "computed torque needs a plant with joints".into(),
            });
        }
        let joints = dofs.iter().map(|&i| dynamics.dof_states(i)).collect();
        let g = super::PdGains::new(kp, kd, None, joints)?;
        Ok(ComputedTorque {
            kp: g.kp,
            kd: g.kd,
            dofs,
            dynamics,
        })
    }

    /// The nominal dynamics.
    pub fn dynamics(&self) -> &NominalDynamics {
        &self.dynamics
    }

    /// The (unsaturated) command at state `x` and reference `r` (no allocation).
    #[inline]
    pub fn control(&self, x: &[f64], r: &ReferencePoint, s: &mut LawScratch, u: &mut [f64]) {
        let d = &*self.dynamics;
        d.load_joints(x, s);
        for i in 0..d.nv() {
            s.a[i] = r.xdot[d.dof_states(i).1];
        }
        for (j, &i) in self.dofs.iter().enumerate() {
            let (p, v) = d.dof_states(i);
            s.a[i] += self.kd[j] * (r.x[v] - x[v]) + self.kp[j] * (r.x[p] - x[p]);
        }
        let LawScratch {
            ws, q, qd, a, tau, ..
        } = s;
        d.inverse_dynamics(q, qd, a, ws, tau);
        d.inputs_for(tau, u);
    }

    /// The linear-equivalent state-feedback gain at rest at `x_eq` (module docs), `nu x nx`.
    pub fn linear_gain(&self, x_eq: &[f64]) -> DMatrix<f64> {
        let d = &*self.dynamics;
        let n = d.nv();
        let q0: Vec<f64> = (0..n).map(|i| x_eq[d.dof_states(i).0]).collect();
        let (m0, dq, dv) = d.at_rest(&q0);
        let mut kp = DMatrix::zeros(n, n);
        let mut kd = DMatrix::zeros(n, n);
        for (j, &i) in self.dofs.iter().enumerate() {
            kp[(i, i)] = self.kp[j];
            kd[(i, i)] = self.kd[j];
        }
        let p = d.input_map();
        let kq = &p * (&m0 * kp - dq);
        let kv = &p * (&m0 * kd - dv);
        let mut k = DMatrix::zeros(p.nrows(), x_eq.len());
        for i in 0..n {
            let (pi, vi) = d.dof_states(i);
            for r in 0..p.nrows() {
                k[(r, pi)] = kq[(r, i)];
                k[(r, vi)] = kv[(r, i)];
            }
        }
        k
    }
}
