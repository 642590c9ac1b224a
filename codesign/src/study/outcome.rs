//! The outcomes a study reports about a candidate, as values code can match on: why a trial
//! failed ([`TrialFailure`]), why a candidate is not admissible ([`Violation`]) and what ends
//! the admissible interval ([`IntervalLimit`]).
//!
//! In the result document each is the short text documented for it (`"min_decay_rate"`,
//! `"max_peak.x"`, `"class changed"`, `"trial failed: diverged"`, `"bounds"`): `Serialize`
//! writes the `Display` text and `Deserialize` reads it back. The text records the constraint,
//! not the measured value or the limit, so a value read back from a document has those as
//! `NaN` (a class change: no disturbance name, no classes) and a trial failure is kept as its
//! text ([`TrialFailure::Recorded`]).

use std::fmt;
use std::str::FromStr;

use crate::as_text::serde_as_text;
use crate::cost::TailRefusal;
use crate::fit::Family;
use crate::sim::FailReason;

use super::StudyError;

/// Why a candidate's loop could not be set up, so that none of its trials ran.
#[derive(Debug, Clone, PartialEq)]
pub enum SetupFailure {
    /// The component's law, the simulator or the cache refused the candidate.
    Study(StudyError),
    /// The co-design objective's LQR re-design on the adapted plant failed.
    Redesign,
}

impl fmt::Display for SetupFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetupFailure::Study(e) => write!(f, "{e}"),
            SetupFailure::Redesign => write!(f, "the LQR re-design on the adapted plant failed"),
        }
    }
}

/// Why one trial has no cost (an N/A cell).
#[derive(Debug, Clone, PartialEq)]
pub enum TrialFailure {
    /// The candidate's loop could not be set up.
    Setup(SetupFailure),
    /// The simulation ended early (a limit, divergence, the integrator, an undefined force).
    Simulation(FailReason),
    /// The trial completed but its infinite-horizon tail cannot be formed.
    Tail(TailRefusal),
    /// A reason read back from a result document, as its text.
    Recorded(String),
}

impl fmt::Display for TrialFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrialFailure::Setup(s) => write!(f, "{s}"),
            TrialFailure::Simulation(r) => write!(f, "{r}"),
            TrialFailure::Tail(t) => write!(f, "{t}"),
            TrialFailure::Recorded(s) => write!(f, "{s}"),
        }
    }
}

impl FromStr for TrialFailure {
    type Err = std::convert::Infallible;

    /// A reason read back from a document: [`TrialFailure::Recorded`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(TrialFailure::Recorded(s.to_string()))
    }
}

serde_as_text!(TrialFailure);

/// Why a candidate is not admissible: the first rule of [`super::sweep::Admissibility`] it
/// breaks, with the value measured and the limit it breaks.
///
/// The text (`Display`, and the document's `violation`) is the constraint's key:
/// `trial failed[: reason]`, `unstable`, `min_decay_rate`, `min_gain_margin_db`,
/// `min_phase_margin_deg`, `settle_within_horizon`, `max_rms_u`, `max_peak.<state>` or
/// `class changed`.
#[derive(Debug, Clone, PartialEq)]
pub enum Violation {
    /// A trial failed (the first failed trial's reason; `None`: no trial has a cost).
    TrialFailed(Option<TrialFailure>),
    /// The linearised closed loop is unstable.
    Unstable {
        /// Its spectral abscissa (1/s).
        spectral_abscissa: f64,
    },
    /// The decay rate (`-` spectral abscissa) is below `constraints.min_decay_rate`.
    MinDecayRate {
        /// The decay rate (1/s).
        value: f64,
        /// The required minimum (1/s).
        limit: f64,
    },
    /// The gain margin is below `constraints.min_gain_margin_db` (or undefined).
    MinGainMarginDb {
        /// The gain margin (dB), `None` where it is undefined.
        value: Option<f64>,
        /// The required minimum (dB).
        limit: f64,
    },
    /// The phase margin is below `constraints.min_phase_margin_deg` (or undefined).
    MinPhaseMarginDeg {
        /// The phase margin (degrees), `None` where it is undefined.
        value: Option<f64>,
        /// The required minimum (degrees).
        limit: f64,
    },
    /// A trial did not settle within the horizon (`constraints.settle_within_horizon`).
    SettleWithinHorizon,
    /// A trial's RMS input exceeds `constraints.max_rms_u`.
    MaxRmsU {
        /// The largest RMS u of the trials.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// A trial's peak error in a state exceeds `constraints.max_peak.<state>`.
    MaxPeak {
        /// The state's name.
        state: String,
        /// The largest peak |error| of the trials.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// A disturbance's trial-averaged portrait lost the baseline's class (step 5), or has none.
    ClassChanged {
        /// The first such disturbance's name.
        disturbance: String,
        /// The baseline's class there.
        from: Option<Family>,
        /// The candidate's class there.
        to: Option<Family>,
    },
}

impl Violation {
    /// How far the measured value lies past its limit (positive; in the constraint's units),
    /// for the numeric constraints; `None` for the others, `NaN` when read back from a document.
    pub fn excess(&self) -> Option<f64> {
        match self {
            Violation::MinDecayRate { value, limit } => Some(limit - value),
            Violation::MinGainMarginDb { value, limit }
            | Violation::MinPhaseMarginDeg { value, limit } => value.map(|v| limit - v),
            Violation::MaxRmsU { value, limit } | Violation::MaxPeak { value, limit, .. } => {
                Some(value - limit)
            }
            _ => None,
        }
    }
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Violation::TrialFailed(None) => write!(f, "trial failed"),
            Violation::TrialFailed(Some(r)) => write!(f, "trial failed: {r}"),
            Violation::Unstable { .. } => write!(f, "unstable"),
            Violation::MinDecayRate { .. } => write!(f, "min_decay_rate"),
            Violation::MinGainMarginDb { .. } => write!(f, "min_gain_margin_db"),
            Violation::MinPhaseMarginDeg { .. } => write!(f, "min_phase_margin_deg"),
            Violation::SettleWithinHorizon => write!(f, "settle_within_horizon"),
            Violation::MaxRmsU { .. } => write!(f, "max_rms_u"),
            Violation::MaxPeak { state, .. } => write!(f, "max_peak.{state}"),
            Violation::ClassChanged { .. } => write!(f, "class changed"),
        }
    }
}

/// Text that is no violation's key.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown violation {0:?}")]
pub struct UnknownViolation(pub String);

impl FromStr for Violation {
    type Err = UnknownViolation;

    /// The violation a document's key names (values and limits `NaN`: the key records none).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let nan = f64::NAN;
        if let Some(reason) = s.strip_prefix("trial failed: ") {
            return Ok(Violation::TrialFailed(Some(TrialFailure::Recorded(
                reason.to_string(),
            ))));
        }
        if let Some(state) = s.strip_prefix("max_peak.") {
            return Ok(Violation::MaxPeak {
                state: state.to_string(),
                value: nan,
                limit: nan,
            });
        }
        Ok(match s {
            "trial failed" => Violation::TrialFailed(None),
            "unstable" => Violation::Unstable {
                spectral_abscissa: nan,
            },
            "min_decay_rate" => Violation::MinDecayRate {
                value: nan,
                limit: nan,
            },
            "min_gain_margin_db" => Violation::MinGainMarginDb {
                value: None,
                limit: nan,
            },
            "min_phase_margin_deg" => Violation::MinPhaseMarginDeg {
                value: None,
                limit: nan,
            },
            "settle_within_horizon" => Violation::SettleWithinHorizon,
            "max_rms_u" => Violation::MaxRmsU {
                value: nan,
                limit: nan,
            },
            "class changed" => Violation::ClassChanged {
                disturbance: String::new(),
                from: None,
                to: None,
            },
            other => return Err(UnknownViolation(other.to_string())),
        })
    }
}

serde_as_text!(Violation);

/// What ends the admissible interval on one side (and, at an optimum on that end, the active
/// constraint): the parameter's bounds, or the violation just beyond the end.
#[derive(Debug, Clone, PartialEq)]
pub enum IntervalLimit {
    /// The parameter's search bounds (text `bounds`).
    Bounds,
    /// The first candidate beyond the end breaks this rule.
    Violation(Violation),
}

impl fmt::Display for IntervalLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IntervalLimit::Bounds => write!(f, "bounds"),
            IntervalLimit::Violation(v) => write!(f, "{v}"),
        }
    }
}

impl FromStr for IntervalLimit {
    type Err = UnknownViolation;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "bounds" => Ok(IntervalLimit::Bounds),
            v => v.parse().map(IntervalLimit::Violation),
        }
    }
}

serde_as_text!(IntervalLimit);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{IntegratorStop, LimitKind};

    fn all() -> Vec<Violation> {
        vec![
            Violation::TrialFailed(None),
            Violation::TrialFailed(Some(TrialFailure::Simulation(FailReason::Diverged))),
            Violation::TrialFailed(Some(TrialFailure::Simulation(FailReason::Limit {
                state: "x".into(),
                kind: LimitKind::Rail,
            }))),
            Violation::TrialFailed(Some(TrialFailure::Simulation(FailReason::Integrator(
                IntegratorStop::MaxSteps,
            )))),
            Violation::TrialFailed(Some(TrialFailure::Tail(TailRefusal::Unstable {
                spectral_abscissa: 0.62247,
            }))),
            Violation::TrialFailed(Some(TrialFailure::Setup(SetupFailure::Redesign))),
            Violation::Unstable {
                spectral_abscissa: 0.5,
            },
            Violation::MinDecayRate {
                value: 0.2,
                limit: 0.285,
            },
            Violation::MinGainMarginDb {
                value: Some(3.0),
                limit: 6.0,
            },
            Violation::MinPhaseMarginDeg {
                value: None,
                limit: 30.0,
            },
            Violation::SettleWithinHorizon,
            Violation::MaxRmsU {
                value: 2.0,
                limit: 1.5,
            },
            Violation::MaxPeak {
                state: "theta".into(),
                value: 0.4,
                limit: 0.3,
            },
            Violation::ClassChanged {
                disturbance: "push".into(),
                from: Some(Family::Spiral),
                to: Some(Family::Node),
            },
        ]
    }

    #[test]
    fn every_violation_writes_its_documented_key_and_reads_it_back() {
        let keys = [
            "trial failed",
            "trial failed: diverged",
            "trial failed: rail limit (x)",
            "trial failed: integrator: step-count guard reached",
            "trial failed: infinite horizon: the linearised closed loop is unstable (spectral abscissa 6.2247e-1): J grows without bound",
            "trial failed: the LQR re-design on the adapted plant failed",
            "unstable",
            "min_decay_rate",
            "min_gain_margin_db",
            "min_phase_margin_deg",
            "settle_within_horizon",
            "max_rms_u",
            "max_peak.theta",
            "class changed",
        ];
        for (v, key) in all().iter().zip(keys) {
            assert_eq!(v.to_string(), key);
            let json = serde_json::to_string(v).unwrap();
            assert_eq!(json, serde_json::to_string(key).unwrap());
            let back: Violation = serde_json::from_str(&json).unwrap();
            assert_eq!(back.to_string(), key, "{v:?}");
            assert_eq!(
                std::mem::discriminant(&back),
                std::mem::discriminant(v),
                "{key}"
            );
            assert_eq!(serde_json::to_string(&back).unwrap(), json);
        }
        assert!("min_decay".parse::<Violation>().is_err());
        assert!(serde_json::from_str::<Violation>("\"maximum\"").is_err());
    }

    #[test]
    fn values_and_limits_are_kept_in_the_library_and_not_invented_on_read_back() {
        let v = &all()[7];
        assert!((v.excess().unwrap() - 0.085).abs() < 1e-12);
        assert!((all()[12].excess().unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(all()[9].excess(), None);
        let back: Violation = "min_decay_rate".parse().unwrap();
        assert!(back.excess().unwrap().is_nan());
        match "max_peak.theta".parse::<Violation>().unwrap() {
            Violation::MaxPeak { state, value, .. } => {
                assert_eq!(state, "theta");
                assert!(value.is_nan());
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn interval_limits_are_bounds_or_a_violation() {
        let l = [
            IntervalLimit::Bounds,
            IntervalLimit::Violation(all()[7].clone()),
            IntervalLimit::Violation(all()[13].clone()),
        ];
        let json = serde_json::to_string(&l).unwrap();
        assert_eq!(json, r#"["bounds","min_decay_rate","class changed"]"#);
        let back: Vec<IntervalLimit> = serde_json::from_str(&json).unwrap();
        assert_eq!(back[0], IntervalLimit::Bounds);
        assert!(matches!(
            back[1],
            IntervalLimit::Violation(Violation::MinDecayRate { .. })
        ));
        assert!(matches!(
            back[2],
            IntervalLimit::Violation(Violation::ClassChanged { .. })
        ));
    }
}
