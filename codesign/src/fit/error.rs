//! Errors of the fitting and classification step.

/// Why a portrait cannot be fitted. Every variant names the offending sample or setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// `t`, `q` and `qdot` differ in length.
    #[error("portrait columns differ in length: t has {t}, q has {q}, qdot has {qdot}")]
    LengthMismatch {
        /// Samples in `t`.
        t: usize,
        /// Samples in `q`.
        q: usize,
        /// Samples in `qdot`.
        qdot: usize,
    },
    /// A value is NaN or infinite.
    #[error("{column} is not finite at sample {index}")]
    NonFinite {
        /// Which series.
        column: &'static str,
        /// Sample index (0-based).
        index: usize,
    },
    /// Time does not strictly increase.
    #[error("time does not increase at sample {index} (t = {t})")]
    TimeNotIncreasing {
        /// Sample index (0-based) of the first offending sample.
        index: usize,
        /// Its time.
        t: f64,
    },
    /// Fewer samples in the window than the fit needs.
    #[error("the fit window has {found} samples, at least {needed} are needed")]
    TooFewSamples {
        /// Samples in the window.
        found: usize,
        /// Minimum required.
        needed: usize,
    },
    /// The signal does not move in the window.
    #[error("{column} is constant in the fit window: nothing to fit")]
    ConstantSignal {
        /// Which series.
        column: &'static str,
    },
    /// The window start lies outside the record.
    #[error("window start t = {start} is outside the record [{first}, {last}]")]
    WindowOutside {
        /// Requested start.
        start: f64,
        /// First time of the record.
        first: f64,
        /// Last time of the record.
        last: f64,
    },
    /// A setting is out of range.
    #[error("invalid fit setting {name}: {reason}")]
    Setting {
        /// Setting name.
        name: &'static str,
        /// Why it is rejected.
        reason: String,
    },
}
