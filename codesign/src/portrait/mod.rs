//! Step 1's output, the portrait a fit sees: the trial-averaged trajectory `(q(t), qdot(t))`
//! of one DoF, from simulated trials or from recordings.
//!
//! The paper classifies the portrait averaged over the trials of one disturbance (section V: 20
//! trials per disturbance); studies and `codesign fit` both build it here ([`average`]: one
//! averaging of aligned trials), so the fit sees the same thing whichever way the data came in.

pub mod average;

use std::collections::HashMap;
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

pub use average::{AverageSettings, Averaged, GridRule, Trial, average_trials};

use crate::fit::{Classification, FitSettings, Portrait, Window, classify};
use crate::sim::Disturbance;

/// A trial-averaged portrait of one DoF.
#[derive(Debug, Clone, PartialEq)]
pub struct AveragedPortrait {
    /// Time (s).
    pub t: Vec<f64>,
    /// Mean position.
    pub q: Vec<f64>,
    /// Mean velocity.
    pub qdot: Vec<f64>,
}

impl AveragedPortrait {
    /// The borrowed view the fit takes.
    pub fn view(&self) -> Portrait<'_> {
        Portrait::new(&self.t, &self.q, &self.qdot)
    }

    /// Its size and extent, for reports.
    pub fn summary(&self, disturbance: &str, trials: usize) -> PortraitSummary {
        let peak = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        PortraitSummary {
            disturbance: disturbance.to_string(),
            trials,
            samples: self.t.len(),
            duration: match (self.t.first(), self.t.last()) {
                (Some(a), Some(b)) => b - a,
                _ => 0.0,
            },
            q_peak: peak(&self.q),
            qdot_peak: peak(&self.qdot),
        }
    }
}

/// What a portrait is made of (reported from the portrait stage on).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PortraitSummary {
    /// The disturbance whose trials were averaged.
    pub disturbance: String,
    /// Trials averaged (the completed ones).
    pub trials: usize,
    /// Samples.
    pub samples: usize,
    /// Time covered (s).
    pub duration: f64,
    /// Peak absolute value of the averaged position (state units).
    pub q_peak: f64,
    /// Peak |qdot| of the averaged velocity.
    pub qdot_peak: f64,
}

/// The average over simulated `trials` (completed, on the output grid `grid`) of the DoF's
/// position and velocity states: [`average_trials`] on their shared grid. `None` without
/// trials (or with fewer than two samples).
pub fn average_simulated(
    trials: &[&crate::sim::Trial],
    position: usize,
    velocity: usize,
    grid: &[f64],
) -> Option<AveragedPortrait> {
    let columns: Vec<(Vec<f64>, Vec<f64>)> = trials
        .iter()
        .map(|tr| (tr.state(position).collect(), tr.state(velocity).collect()))
        .collect();
    let series: Vec<Trial<'_>> = trials
        .iter()
        .zip(&columns)
        .map(|(tr, (q, qdot))| Trial {
            t: &grid[..tr.rows.min(grid.len())],
            q: &q[..tr.rows],
            qdot: &qdot[..tr.rows],
            start: 0,
        })
        .collect();
    let m = average_trials(&series, &AverageSettings::shared()).ok()?;
    Some(AveragedPortrait {
        t: m.t,
        q: m.q,
        qdot: m.qdot,
    })
}

/// Most classifications [`ClassMemo`] keeps (a run meets the same portrait again a few times;
/// the rest are fitted as usual once it is full).
const MEMO_ENTRIES: usize = 256;

/// The classifications of a run by their exact input: a portrait met again bit for bit (the
/// baseline and a grid point at the same value, a verification's re-simulation of the
/// optimum) with the same settings is not fitted again. The fit is a pure function of the
/// portrait and the settings, so a hit returns exactly what the fit would: results do not
/// depend on which thread got there first.
#[derive(Debug, Default)]
pub struct ClassMemo {
    entries: Mutex<MemoMap>,
}

/// Portrait bits (`t`, `q`, `qdot` one after another) to the settings and classification.
type MemoMap = HashMap<Vec<u64>, Vec<(FitSettings, Option<Classification>)>>;

impl ClassMemo {
    /// [`classify`] of `p` under `s` (`None` where the fit refuses the portrait), from the memo
    /// where this exact input was classified before.
    pub fn classify(&self, p: &AveragedPortrait, s: &FitSettings) -> Option<Classification> {
        let key: Vec<u64> =
            p.t.iter()
                .chain(&p.q)
                .chain(&p.qdot)
                .map(|v| v.to_bits())
                .collect();
        let lock = || self.entries.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, c)) = lock()
            .get(&key)
            .and_then(|v| v.iter().find(|(fs, _)| fs == s))
        {
            return c.clone();
        }
        let c = classify(&p.view(), s).ok();
        let mut m = lock();
        if m.len() < MEMO_ENTRIES {
            m.entry(key).or_default().push((s.clone(), c.clone()));
        }
        c
    }
}

/// The fit settings for one disturbance's portrait: the problem's, with the paper's rule for
/// pulse experiments (fit from the peak velocity on) where the window is left at "whole".
pub fn fit_settings_for(fit: &FitSettings, disturbance: &Disturbance) -> FitSettings {
    let mut fs = fit.clone();
    if fs.window == Window::Whole && !disturbance.pulses.is_empty() {
        fs.window = Window::FromPeakVelocity;
    }
    fs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Trial, TrialStatus};

    fn trial(x: Vec<f64>) -> Trial {
        Trial {
            status: TrialStatus::Completed,
            rows: x.len() / 2,
            nx: 2,
            nu: 1,
            u: vec![0.0; x.len() / 2],
            x,
            integral: None,
        }
    }

    #[test]
    fn averages_position_and_velocity_states() {
        let a = trial(vec![1.0, 10.0, 2.0, 20.0]);
        let b = trial(vec![3.0, 30.0, 4.0, 40.0]);
        let p = average_simulated(&[&a, &b], 0, 1, &[0.0, 0.5, 1.0]).unwrap();
        assert_eq!(p.t, vec![0.0, 0.5]);
        assert_eq!(p.q, vec![2.0, 3.0]);
        assert_eq!(p.qdot, vec![20.0, 30.0]);
        let s = p.summary("d", 2);
        assert_eq!((s.samples, s.trials), (2, 2));
        assert!((s.duration - 0.5).abs() < 1e-15 && s.q_peak == 3.0 && s.qdot_peak == 30.0);
        assert!(average_simulated(&[], 0, 1, &[0.0]).is_none());
    }
}
