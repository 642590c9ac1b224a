//! What `codesign check` validates but a run cannot simulate yet: an infinite cost horizon
//! along a `[task]`. A run refuses it with a [`NotSimulated`] (exit 2) instead of silently
//! simulating something else. (Tasks, a PID's integral and computed torque, refused here
//! before, are simulated since issue 24 part 2.)

use serde::Serialize;

use super::error::{ProblemError, Source};
use super::spec::ProblemSpec;
use crate::control::Controller;

/// A table or key a run cannot simulate yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Unsimulated {
    /// A `[task]`: trials along references.
    Task,
    /// A PID's integral (`controller.ki`).
    Integral,
    /// `controller.kind = "computed_torque"`.
    ComputedTorque,
}

/// A run's refusal of what it cannot simulate yet: which feature, and the located error
/// (file, line, key) naming it.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{error}")]
pub struct NotSimulated {
    /// What cannot be simulated.
    pub what: Unsimulated,
    /// Where the file asks for it, and what to do instead.
    pub error: ProblemError,
}

/// The first thing of a validated file that a run cannot simulate yet: an infinite cost
/// horizon along a task (the tail `z(T)^T P z(T)` is a regulation loop's free response about
/// the operating point, not a task's). Tasks, a PID's integral and computed torque are
/// simulated ([`crate::sim`]'s tracking loops).
pub(super) fn not_simulated(
    src: &Source<'_>,
    spec: &ProblemSpec,
    _controller: &Controller,
) -> Option<NotSimulated> {
    spec.task.as_ref()?;
    let horizon = spec.cost.horizon.as_ref()?;
    if *horizon.get_ref() != crate::cost::Horizon::Infinite {
        return None;
    }
    let error = src.at(
        horizon.span(),
        "cost.horizon",
        "\"infinite\" is not simulated along a task (its tail is the free response about the \
         operating point): use horizon = \"simulation\" with [task]",
    );
    Some(NotSimulated {
        what: Unsimulated::Task,
        error,
    })
}
