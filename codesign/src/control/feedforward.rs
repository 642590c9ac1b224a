//! [`Feedforward`]: what a tracking controller adds to its feedback, computed from the
//! reference alone through the nominal plant ([`NominalDynamics`]).
//!
//! - `none`: nothing.
//! - `gravity`: the input that holds the reference pose at rest: `S^T g(q_ref)` for a URDF robot
//!   (at the operating point this is the gravity feed-forward `u0 = g(q0)` every URDF loop has
//!   had), `B_u^+ K q_ref` for a mechanical plant, zero for the cart-pole (gravity acts only at
//!   its unactuated pivot), and `B^+ (-A x_hold)` for a state-space plant (`x_hold` the
//!   reference with its DoFs' velocities zero).
//! - `inverse_dynamics`: the input the reference needs, `S^T ID(q_ref, qd_ref, qdd_ref)` (damping
//!   and friction of the nominal model included), or `B^+ (xdot_ref - A x_ref)` for a
//!   state-space plant (least squares where `B` cannot follow the reference exactly).
//!
//! The default is `gravity`. In a regulation loop (no task; the reference at rest at the
//! operating point) `gravity` and `inverse_dynamics` give the plant's feed-forward `u0`
//! ([`crate::plant::Plant::default_feedforward`]) and `none` gives zero.

use serde::{Deserialize, Serialize};

use super::dynamics::{LawScratch, NominalDynamics};
use crate::task::ReferencePoint;

/// The feed-forward of a `lqr`, `gains` or `pd` controller (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Feedforward {
    /// No feed-forward.
    None,
    /// The input that holds the reference pose at rest.
    #[default]
    Gravity,
    /// The input the reference trajectory needs (inverse dynamics).
    InverseDynamics,
}

impl Feedforward {
    /// The name as in problem files.
    pub fn name(self) -> &'static str {
        match self {
            Feedforward::None => "none",
            Feedforward::Gravity => "gravity",
            Feedforward::InverseDynamics => "inverse_dynamics",
        }
    }
}

impl NominalDynamics {
    /// The feed-forward input `u` of `kind` at the reference point `r` (no allocation).
    #[inline]
    pub fn feedforward(
        &self,
        kind: Feedforward,
        r: &ReferencePoint,
        s: &mut LawScratch,
        u: &mut [f64],
    ) {
        if kind == Feedforward::None {
            u.fill(0.0);
            return;
        }
        if !self.has_joints() {
            let hold = kind == Feedforward::Gravity;
            self.state_feedforward(&r.x, &r.xdot, hold, &mut s.r, u);
            return;
        }
        self.load_joints(&r.x, s);
        for i in 0..self.nv() {
            let (_, v) = self.dof_states(i);
            s.a[i] = r.xdot[v];
        }
        if kind == Feedforward::Gravity {
            s.qd.fill(0.0);
            s.a.fill(0.0);
        }
        let LawScratch {
            ws, q, qd, a, tau, ..
        } = s;
        self.inverse_dynamics(q, qd, a, ws, tau);
        self.inputs_for(tau, u);
    }
}
