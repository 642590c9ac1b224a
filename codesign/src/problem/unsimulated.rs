//! What `codesign check` validates but a run cannot simulate yet (issue 24, part 1): a
//! `[task]`, a PID's integral, a computed-torque controller. A run refuses them with a
//! [`NotSimulated`] (exit 2) instead of silently simulating something else.

use serde::Serialize;

use super::error::{ProblemError, Source};
use super::spec::ProblemSpec;
use crate::control::ControlLaw;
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

/// The first thing of a validated file that a run cannot simulate yet.
pub(super) fn not_simulated(
    src: &Source<'_>,
    spec: &ProblemSpec,
    controller: &Controller,
) -> Option<NotSimulated> {
    const LATER: &str = "`codesign check` validates it; `run` simulates it in a coming version";
    if spec.task.is_some() {
        let error = src.key(
            "task",
            format!(
                "tasks are not simulated yet: {LATER} (remove [task] to run the study as \
                 regulation about the operating point)"
            ),
        );
        return Some(NotSimulated {
            what: Unsimulated::Task,
            error,
        });
    }
    if controller.law().integrators() > 0 {
        let e = format!("a PID's integral is not simulated yet: {LATER} (remove ki for a PD)");
        let error = match &spec.controller.ki {
            Some(k) => src.at(k.span(), "controller.ki", e),
            None => src.key("controller.ki", e),
        };
        return Some(NotSimulated {
            what: Unsimulated::Integral,
            error,
        });
    }
    if let ControlLaw::ComputedTorque(_) = controller.law() {
        let error = src.at(
            spec.controller.kind.span(),
            "controller.kind",
            format!("computed torque is not simulated yet: {LATER}"),
        );
        return Some(NotSimulated {
            what: Unsimulated::ComputedTorque,
            error,
        });
    }
    None
}
