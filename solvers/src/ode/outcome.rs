//! Outcome, status and statistics of an integration run, shared by the integrators.

/// Why an integration run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OdeStatus {
    /// The run reached the final time.
    Completed,
    /// Stop event `index` fired at time `t` (see [`StopEvents`](super::StopEvents) for the
    /// sign convention).
    Event {
        /// Index of the event function that changed sign first.
        index: usize,
        /// The located crossing time.
        t: f64,
    },
    /// The step-count limit was reached at time `t`.
    MaxSteps {
        /// Time of the last accepted step.
        t: f64,
    },
    /// The step size fell below the round-off level of the time at `t` (a singularity or a
    /// very stiff problem).
    StepSizeTooSmall {
        /// Time of the last accepted step.
        t: f64,
    },
    /// The right-hand side produced a NaN or an infinity that step rejection could not cure
    /// (the solution blew up) at time `t`.
    NonFinite {
        /// Time of the last accepted (finite) state.
        t: f64,
    },
}

impl OdeStatus {
    /// True for [`OdeStatus::Completed`] and [`OdeStatus::Event`]: the run ended as asked, not
    /// because the integrator failed.
    pub fn is_success(&self) -> bool {
        matches!(self, OdeStatus::Completed | OdeStatus::Event { .. })
    }
}

/// Work counters of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OdeStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (error too large or non-finite trial).
    pub rejected: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evals: usize,
}

/// The result of an integration run.
///
/// The output rows `0..n_out` of the caller's buffer hold the state at `t_out[0..n_out]`; rows
/// after that were not reached (an event, or a failure) and are left untouched. The state at
/// `t_end` is available from the integrator (`state()`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdeOutcome {
    /// Why the run ended.
    pub status: OdeStatus,
    /// Number of output rows written.
    pub n_out: usize,
    /// The time the run ended at (final time, event time, or time of failure).
    pub t_end: f64,
    /// Work counters.
    pub stats: OdeStats,
}
