//! Settings of the fit and the classification (the `[fit]` table of a problem file).

use serde::{Deserialize, Serialize};

use super::error::FitError;
use super::family::Family;

/// Which part of the record is fitted. Time in the templates runs from the window start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Window {
    /// The whole record.
    #[default]
    Whole,
    /// From the first sample at or after this time (s) to the end.
    From(f64),
    /// From the sample of largest `|qdot|` (the paper's rule for experiments: the peak velocity
    /// right after the disturbance) to the end.
    FromPeakVelocity,
}

/// How the class is decided from the fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DecisionRule {
    /// Bayesian information criterion `n ln(C + floor) + k ln n` over the `n = 2N` residuals
    /// (`k` parameters): a richer family must lower `C` by a factor `n^{-1/n}` per extra
    /// parameter. Copes with nested families (a centre is a spiral with `chi = 0`).
    #[default]
    Bic,
    /// Akaike information criterion `n ln(C + floor) + 2 k` (a weaker penalty than BIC).
    Aic,
    /// Plain `argmin C`, the paper's rule (favours the richer of nested families).
    Argmin,
}

impl DecisionRule {
    /// The rule's name as in files and JSON.
    pub fn name(self) -> &'static str {
        match self {
            DecisionRule::Bic => "bic",
            DecisionRule::Aic => "aic",
            DecisionRule::Argmin => "argmin",
        }
    }
}

impl std::fmt::Display for DecisionRule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Settings of [`super::classify`]. Every field has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitSettings {
    /// Families to fit (default: all six, [`Family::ALL`]).
    pub families: Vec<Family>,
    /// Lowest frequency of a spiral or centre, rad/s (default `pi / T`: at least half a cycle
    /// in the window of length `T`).
    pub w_min: Option<f64>,
    /// Smallest `|l1 - l2|` of a node or saddle, 1/s (default `1 / T`).
    pub delta: Option<f64>,
    /// The window (default the whole record).
    pub window: Window,
    /// Divide `q` and `qdot` by the peak `|q|` in the window before fitting, so that `C` is
    /// comparable across amplitudes (default false). Amplitudes are reported in data units.
    pub normalise: bool,
    /// Decision rule (default BIC).
    pub rule: DecisionRule,
    /// Also fit the growing variants of spiral, star, improper and node (default false: the
    /// paper fits the stable ones only; the saddle is always fitted).
    pub include_unstable: bool,
    /// Levenberg-Marquardt runs per family variant, from the best candidate starts (default 2).
    pub starts: usize,
    /// Iteration limit of each Levenberg-Marquardt run (default 60).
    pub max_iterations: usize,
    /// Relative cost-change tolerance of the iteration (default 1e-8).
    pub tolerance: f64,
    /// Relative noise floor of the information criteria: `floor = noise_floor * integral
    /// (q^2 + qdot^2) dt` (default 1e-10), so that exact fits of nested families tie.
    pub noise_floor: f64,
    /// Fewest samples in the window (default 20).
    pub min_samples: usize,
    /// Samples of the coarse stage that chooses the starts on long records; the best coarse fit
    /// is then polished on all samples (default 128; 0 disables the coarse stage).
    pub coarse_samples: usize,
    /// Fit the families in parallel with rayon (default true; results do not depend on it).
    pub parallel: bool,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            families: Family::ALL.to_vec(),
            w_min: None,
            delta: None,
            window: Window::Whole,
            normalise: false,
            rule: DecisionRule::Bic,
            include_unstable: false,
            starts: 2,
            max_iterations: 60,
            tolerance: 1e-8,
            noise_floor: 1e-10,
            min_samples: 20,
            coarse_samples: 128,
            parallel: true,
        }
    }
}

impl FitSettings {
    /// Checks every field; called by [`super::classify`] before any work.
    pub fn validate(&self) -> Result<(), FitError> {
        let bad = |name: &'static str, reason: &str| {
            Err(FitError::Setting {
                name,
                reason: reason.to_string(),
            })
        };
        if self.families.is_empty() {
            return bad("families", "at least one family is needed");
        }
        for (i, f) in self.families.iter().enumerate() {
            if self.families[..i].contains(f) {
                return Err(FitError::Setting {
                    name: "families",
                    reason: format!("{f} is listed twice"),
                });
            }
        }
        if let Some(w) = self.w_min
            && !(w.is_finite() && w > 0.0)
        {
            return bad("w_min", "must be finite and positive");
        }
        if let Some(d) = self.delta
            && !(d.is_finite() && d > 0.0)
        {
            return bad("delta", "must be finite and positive");
        }
        if let Window::From(t) = self.window
            && !t.is_finite()
        {
            return bad("window", "the start time must be finite");
        }
        if self.starts == 0 {
            return bad("starts", "must be at least 1");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1");
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0) {
            return bad("tolerance", "must be in (0, 1)");
        }
        if !(self.noise_floor.is_finite() && self.noise_floor >= 0.0) {
            return bad("noise_floor", "must be finite and non-negative");
        }
        if self.min_samples < 8 {
            return bad(
                "min_samples",
                "must be at least 8 (a family has up to 4 parameters)",
            );
        }
        if self.coarse_samples != 0 && self.coarse_samples < 32 {
            return bad("coarse_samples", "must be 0 (off) or at least 32");
        }
        Ok(())
    }
}
