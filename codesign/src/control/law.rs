//! [`ControlLaw`]: what a [`Controller`] computes along a task, as a function of the state
//! `x`, the reference point `(x_ref, xdot_ref)` (for a joint, `q_ref`, `qd_ref` and `qdd_ref`)
//! and, for a PID, its integrator state `z` ([`Controller::track`]).
//!
//! - `lqr` and `gains`: `u = u_ff(ref) - K (x - x_ref)` (LQR designed at the operating point,
//!   tracking the error `e = x - x_ref`);
//! - `pd`: the same with `K` from `kp`, `kd` ([`PdGains::gain_matrix`]), plus `ki z` with
//!   anti-windup ([`super::pd`]);
//! - `computed_torque`: [`ComputedTorque::control`].
//!
//! The feed-forward `u_ff` is [`Feedforward`]'s through the nominal plant. The command is then
//! saturated. Nothing here allocates: the caller owns the [`LawScratch`] and the buffers.
//!
//! A controller built by [`Controller::new`] alone regulates with its constant `u_ref`
//! (`ControlLaw::StateFeedback { feedforward: None }`), as every loop did before tasks.

use std::sync::Arc;

use super::Controller;
use super::computed_torque::ComputedTorque;
use super::dynamics::{LawScratch, NominalDynamics};
use super::feedforward::Feedforward;
use super::pd::PdGains;
use crate::task::ReferencePoint;

/// A feed-forward kind with the nominal dynamics it is computed on.
#[derive(Debug, Clone)]
pub struct FeedforwardLaw {
    /// The kind.
    pub kind: Feedforward,
    /// The nominal plant.
    pub dynamics: Arc<NominalDynamics>,
}

/// The law a controller applies (see the module docs).
#[derive(Debug, Clone)]
pub enum ControlLaw {
    /// `u = u_ff - K (x - x_ref)`; without a feed-forward law, `u_ff` is the constant `u_ref`.
    StateFeedback {
        /// The feed-forward (`None`: the controller's `u_ref`).
        feedforward: Option<FeedforwardLaw>,
    },
    /// PD or PID on the actuated joints.
    Pd {
        /// The feed-forward.
        feedforward: FeedforwardLaw,
        /// The gains.
        gains: PdGains,
    },
    /// Computed torque.
    ComputedTorque(Box<ComputedTorque>),
}

impl ControlLaw {
    /// The kind's name as in problem files (`lqr` and `gains` are both state feedback).
    pub fn kind(&self) -> &'static str {
        match self {
            ControlLaw::StateFeedback { .. } => "state_feedback",
            ControlLaw::Pd { .. } => "pd",
            ControlLaw::ComputedTorque(_) => "computed_torque",
        }
    }

    /// The nominal dynamics the law uses, if any.
    pub fn dynamics(&self) -> Option<&NominalDynamics> {
        match self {
            ControlLaw::StateFeedback { feedforward } => feedforward.as_ref().map(|f| &*f.dynamics),
            ControlLaw::Pd { feedforward, .. } => Some(&feedforward.dynamics),
            ControlLaw::ComputedTorque(c) => Some(c.dynamics()),
        }
    }

    /// The feed-forward kind (`None` for computed torque, which has its own model term, and for
    /// a bare regulation loop).
    pub fn feedforward(&self) -> Option<Feedforward> {
        match self {
            ControlLaw::StateFeedback { feedforward } => feedforward.as_ref().map(|f| f.kind),
            ControlLaw::Pd { feedforward, .. } => Some(feedforward.kind),
            ControlLaw::ComputedTorque(_) => None,
        }
    }

    /// Number of integrator states `z` ([`Controller::track`]'s `z` and `dz`).
    pub fn integrators(&self) -> usize {
        match self {
            ControlLaw::Pd { gains, .. } => gains.integrators(),
            _ => 0,
        }
    }
}

impl Controller {
    /// The law.
    pub fn law(&self) -> &ControlLaw {
        &self.law
    }

    /// The same controller with another law.
    pub fn with_law(mut self, law: ControlLaw) -> Self {
        self.law = law;
        self
    }

    /// Buffers for [`track`](Self::track) (one per trial or thread).
    pub fn scratch(&self) -> LawScratch {
        match self.law.dynamics() {
            Some(d) => d.scratch(),
            None => NominalDynamics::empty_scratch(),
        }
    }

    /// The command `u` at state `x` and reference point `r`, and the integrator's rate `dz`
    /// for its state `z` (both of length [`ControlLaw::integrators`], empty without an
    /// integral). No allocation.
    #[inline]
    pub fn track(
        &self,
        x: &[f64],
        r: &ReferencePoint,
        z: &[f64],
        s: &mut LawScratch,
        u: &mut [f64],
        dz: &mut [f64],
    ) {
        if self.track_feedforward(r, s, u) {
            self.track_after_feedforward(x, r, z, u, dz);
        } else if let ControlLaw::ComputedTorque(c) = &self.law {
            c.control(x, r, s, u);
            self.saturate(u);
        }
    }

    /// The part of [`track`](Self::track) that depends on the reference point alone: the
    /// feed-forward, into `u`. `false` (nothing written) for a law whose model term depends on
    /// the state (computed torque). [`track_after_feedforward`](Self::track_after_feedforward)
    /// completes the command; the two give `track`'s value bit for bit, so a caller that
    /// evaluates the law many times at one reference (an implicit integrator's Jacobian) may
    /// keep the feed-forward.
    #[inline]
    pub fn track_feedforward(&self, r: &ReferencePoint, s: &mut LawScratch, u: &mut [f64]) -> bool {
        match &self.law {
            ControlLaw::StateFeedback { feedforward } => match feedforward {
                Some(f) => f.dynamics.feedforward(f.kind, r, s, u),
                None => u.copy_from_slice(&self.u_ref),
            },
            ControlLaw::Pd { feedforward, .. } => {
                feedforward.dynamics.feedforward(feedforward.kind, r, s, u)
            }
            ControlLaw::ComputedTorque(_) => return false,
        }
        true
    }

    /// The rest of [`track`](Self::track) from the feed-forward in `u`
    /// ([`track_feedforward`](Self::track_feedforward)): the feedback, a PID's integral and
    /// rate `dz`, the saturation. Nothing for computed torque.
    #[inline]
    pub fn track_after_feedforward(
        &self,
        x: &[f64],
        r: &ReferencePoint,
        z: &[f64],
        u: &mut [f64],
        dz: &mut [f64],
    ) {
        match &self.law {
            ControlLaw::StateFeedback { .. } => self.subtract_feedback(x, &r.x, u),
            ControlLaw::Pd { gains, .. } => {
                self.subtract_feedback(x, &r.x, u);
                gains.integrate(x, &r.x, z, self.saturation.as_deref(), u, dz);
            }
            ControlLaw::ComputedTorque(_) => return,
        }
        self.saturate(u);
    }

    /// Clamps `u` to the saturation limits, if any.
    #[inline]
    fn saturate(&self, u: &mut [f64]) {
        if let Some(lim) = &self.saturation {
            for (ui, l) in u.iter_mut().zip(lim) {
                *ui = ui.clamp(-l, *l);
            }
        }
    }

    /// `u -= K (x - x_ref)`.
    #[inline]
    fn subtract_feedback(&self, x: &[f64], x_ref: &[f64], u: &mut [f64]) {
        let n = self.nx();
        for (i, ui) in u.iter_mut().enumerate() {
            let row = &self.k_rm[i * n..(i + 1) * n];
            let mut s = 0.0;
            for j in 0..n {
                s += row[j] * (x[j] - x_ref[j]);
            }
            *ui -= s;
        }
    }
}
