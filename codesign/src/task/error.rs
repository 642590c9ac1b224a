//! [`TaskError`]: what is wrong with a task's reference, for the problem layer to locate.

/// A reference that cannot be built. The problem layer names the key
/// (`task.reference.<joint>...`); the message says what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// Fewer than two waypoints.
    #[error("has {got} waypoint(s): expected at least 2 [t, q] points")]
    TooFewWaypoints {
        /// How many were given.
        got: usize,
    },
    /// A waypoint's time or value is NaN or infinite.
    #[error("waypoint {index} is not two finite numbers")]
    NonFiniteWaypoint {
        /// 0-based index.
        index: usize,
    },
    /// A waypoint time below zero (the task's clock starts at 0).
    #[error("time {time} is negative: the task's clock starts at t = 0")]
    NegativeTime {
        /// 0-based index.
        index: usize,
        /// The time.
        time: f64,
    },
    /// A waypoint time not after the one before it.
    #[error(
        "time {time} is not later than the previous waypoint's {previous}: waypoint times must increase"
    )]
    TimesNotIncreasing {
        /// 0-based index of the offending waypoint.
        index: usize,
        /// Its time.
        time: f64,
        /// The previous waypoint's time.
        previous: f64,
    },
    /// A periodic list that does not start at 0.
    #[error(
        "a periodic list repeats with its last time as the period, so it starts at t = 0, not {first}"
    )]
    PeriodicStart {
        /// The first time.
        first: f64,
    },
    /// A periodic list that does not end where it starts.
    #[error(
        "a periodic list must end where it starts (the last value {last} differs from the first {first})"
    )]
    NotClosed {
        /// The first value.
        first: f64,
        /// The last value.
        last: f64,
    },
    /// A spline that does not start at 0.
    #[error(
        "a spline starts at t = 0 (the first waypoint is at {first} s): before its first point it would move on with its end slope"
    )]
    SplineStart {
        /// The first time.
        first: f64,
    },
    /// A spline (or recording) that ends before the task does.
    #[error(
        "ends at {last} s, before task.duration = {duration} s: past its last point a spline would move on with its end slope (add a point at or after {duration} s, shorten the task, or use profile = \"minimum_jerk\")"
    )]
    SplineTooShort {
        /// The last time (s).
        last: f64,
        /// The task's duration (s).
        duration: f64,
    },
    /// A name in an expression other than `t`.
    #[error(
        "unknown name {name:?} at column {column}: a reference is an expression in t (and the constant pi)"
    )]
    UnknownName {
        /// The name.
        name: String,
        /// 1-based column.
        column: usize,
    },
    /// An expression that does not parse.
    #[error("{0}")]
    Expression(#[from] solvers::expr::ExprError),
    /// A reference, its velocity or acceleration is not finite somewhere on the task.
    #[error("its {what} is not finite at t = {t} s")]
    NotFinite {
        /// `value`, `velocity` or `acceleration`.
        what: &'static str,
        /// The first time found (s).
        t: f64,
    },
    /// A recorded reference does not close for a periodic task.
    #[error(
        "with periodic = true the record must end where it starts, but it starts at {first} and ends at {last} ({percent:.1}% of its range apart; at most 5% are closed by meeting half-way): trim it to whole cycles"
    )]
    RecordNotClosed {
        /// The first value.
        first: f64,
        /// The last value.
        last: f64,
        /// The gap as a percentage of the record's range.
        percent: f64,
    },
    /// A task duration that is not finite and `> 0`.
    #[error("duration {duration} s: expected a finite number > 0")]
    Duration {
        /// The duration.
        duration: f64,
    },
    /// A target state index beyond the plant's state.
    #[error("{name}: state {state} is not one of the plant's {states}")]
    NoSuchState {
        /// The reference.
        name: String,
        /// The index.
        state: usize,
        /// Number of states.
        states: usize,
    },
    /// Two references that set one state.
    #[error("{name} and {other} both set one state: reference a DoF or its states, not both")]
    SetTwice {
        /// The later reference.
        name: String,
        /// The earlier one.
        other: String,
    },
    /// Samples a spline cannot pass through.
    #[error("{0}")]
    Spline(#[from] solvers::interp::InterpError),
    /// A recording that cannot be read or used.
    #[error("{0}")]
    Recording(String),
}
