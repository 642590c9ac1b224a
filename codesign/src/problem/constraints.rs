//! `[constraints]` (problem-wide) and `study.constraints` (per study): what makes a candidate
//! design admissible besides completed trials and a kept class (steps 4-5).
//!
//! Defaults keep a user from ever being handed a marginally stable design:
//! - the closed loop's decay rate (minus its spectral abscissa) at least [`DEFAULT_DECAY_FRACTION`]
//!   of the baseline's: the slowest mode may slow down by at most a factor of 4, so a design
//!   never trades the controller's settling for a smaller J over a finite window;
//! - the classic 6 dB gain margin and 30 degree phase margin at the plant input, or the
//!   baseline's own margins where those are lower (a design never has less margin than both the
//!   classic figures and the controller it starts from).
//!
//! Explicit values are absolute and replace the defaults; a study's table overrides the
//! problem's key by key.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::error::{ProblemError, Source};
use super::matrix::number;
use super::simulation::state_index;
use crate::plant::Plant;

/// Default minimum decay rate, as a fraction of the baseline's.
pub const DEFAULT_DECAY_FRACTION: f64 = 0.25;
/// Default minimum gain margin (dB).
pub const DEFAULT_GAIN_MARGIN_DB: f64 = 6.0;
/// Default minimum phase margin (degrees).
pub const DEFAULT_PHASE_MARGIN_DEG: f64 = 30.0;

/// A constraints table as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSpec {
    /// Minimum decay rate of the linearised closed loop (1/s, >= 0).
    pub min_decay_rate: Option<Spanned<f64>>,
    /// Minimum decay rate as a fraction of the baseline's (in [0, 1]).
    pub min_decay_fraction: Option<Spanned<f64>>,
    /// Minimum gain margin either way at the plant input (dB, >= 0).
    pub min_gain_margin_db: Option<Spanned<f64>>,
    /// Minimum phase margin at the plant input (degrees, in [0, 180)).
    pub min_phase_margin_deg: Option<Spanned<f64>>,
    /// A trial that never enters its settling band is infeasible.
    pub settle_within_horizon: Option<bool>,
    /// Maximum RMS input of any trial.
    pub max_rms_u: Option<Spanned<f64>>,
    /// Maximum peak |x_i - x*_i| of any trial, per state name.
    #[serde(default)]
    pub max_peak: BTreeMap<String, Spanned<f64>>,
}

/// A lower bound: absolute, or a fraction of the baseline's value, or the default rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// This value.
    Absolute(f64),
    /// This fraction of the baseline's value.
    FractionOfBaseline(f64),
    /// The classic value, or the baseline's own where lower.
    ClassicOrBaseline(f64),
}

/// The constraints of one study, before the baseline resolves the relative ones.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraints {
    /// Decay rate.
    pub decay: Bound,
    /// Gain margin (dB).
    pub gain_margin_db: Bound,
    /// Phase margin (degrees).
    pub phase_margin_deg: Bound,
    /// Trials must settle within the horizon.
    pub settle_within_horizon: bool,
    /// Maximum RMS u.
    pub max_rms_u: Option<f64>,
    /// `(state index, name, maximum peak error)`.
    pub max_peak: Vec<(usize, String, f64)>,
}

impl Default for Constraints {
    fn default() -> Self {
        Constraints {
            decay: Bound::FractionOfBaseline(DEFAULT_DECAY_FRACTION),
            gain_margin_db: Bound::ClassicOrBaseline(DEFAULT_GAIN_MARGIN_DB),
            phase_margin_deg: Bound::ClassicOrBaseline(DEFAULT_PHASE_MARGIN_DEG),
            settle_within_horizon: false,
            max_rms_u: None,
            max_peak: Vec::new(),
        }
    }
}

/// Applies a constraints table (key `base`, e.g. `constraints` or `study[0].constraints`) over
/// `into`.
pub fn apply(
    src: &Source<'_>,
    base: &str,
    spec: &ConstraintsSpec,
    plant: &Plant,
    into: &mut Constraints,
) -> Result<(), ProblemError> {
    let key = |k: &str| format!("{base}.{k}");
    if let (Some(_), Some(f)) = (&spec.min_decay_rate, &spec.min_decay_fraction) {
        return Err(src.at(
            f.span(),
            key("min_decay_fraction"),
            "give min_decay_rate (absolute, 1/s) or min_decay_fraction (of the baseline's), not both",
        ));
    }
    if let Some(v) = &spec.min_decay_rate {
        into.decay = Bound::Absolute(number(
            src,
            v,
            &key("min_decay_rate"),
            |x| x >= 0.0,
            ">= 0 (1/s)",
        )?);
    }
    if let Some(v) = &spec.min_decay_fraction {
        into.decay = Bound::FractionOfBaseline(number(
            src,
            v,
            &key("min_decay_fraction"),
            |x| (0.0..=1.0).contains(&x),
            "in [0, 1] (a fraction of the baseline's decay rate)",
        )?);
    }
    if let Some(v) = &spec.min_gain_margin_db {
        into.gain_margin_db = Bound::Absolute(number(
            src,
            v,
            &key("min_gain_margin_db"),
            |x| x >= 0.0,
            ">= 0 (dB)",
        )?);
    }
    if let Some(v) = &spec.min_phase_margin_deg {
        into.phase_margin_deg = Bound::Absolute(number(
            src,
            v,
            &key("min_phase_margin_deg"),
            |x| (0.0..180.0).contains(&x),
            "in [0, 180) (degrees)",
        )?);
    }
    if let Some(b) = spec.settle_within_horizon {
        into.settle_within_horizon = b;
    }
    if let Some(v) = &spec.max_rms_u {
        into.max_rms_u = Some(number(src, v, &key("max_rms_u"), |x| x > 0.0, "> 0")?);
    }
    for (name, v) in &spec.max_peak {
        let k = key(&format!("max_peak.{name}"));
        let i = state_index(src, plant, name, v.span(), &k)?;
        let lim = number(src, v, &k, |x| x > 0.0, "> 0")?;
        into.max_peak.retain(|(j, _, _)| *j != i);
        into.max_peak.push((i, name.clone(), lim));
    }
    Ok(())
}
