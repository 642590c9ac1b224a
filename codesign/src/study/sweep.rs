//! The sweep stage: the baseline and every grid point (the Cartesian product of the parameters'
//! grids) evaluated at once, and the admissibility rule the later stages judge candidates by.

use serde::{Deserialize, Serialize};

use super::STABILITY_TOL;
use super::evaluate::{EvalPoint, StudyRunner};
use crate::fit::Family;
use crate::problem::{Bound, Constraints};

/// The constraints of a study with the relative ones resolved against its baseline (reported
/// in the result as `constraints`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Resolved {
    /// Minimum decay rate (1/s).
    pub min_decay_rate: f64,
    /// Minimum gain margin (dB).
    pub min_gain_margin_db: f64,
    /// Minimum phase margin (degrees).
    pub min_phase_margin_deg: f64,
    /// Trials must settle within the horizon.
    pub settle_within_horizon: bool,
    /// Maximum RMS u of any trial.
    pub max_rms_u: Option<f64>,
    /// Maximum peak error per state.
    pub max_peak: std::collections::BTreeMap<String, f64>,
}

impl Resolved {
    /// Resolves `c` against the baseline point.
    pub fn new(c: &Constraints, baseline: &EvalPoint) -> Resolved {
        let m = &baseline.margins;
        let bound = |b: Bound, base: Option<f64>| match b {
            Bound::Absolute(v) => v,
            Bound::FractionOfBaseline(f) => (f * base.unwrap_or(0.0)).max(0.0),
            Bound::ClassicOrBaseline(v) => match base {
                Some(bv) if bv.is_finite() => v.min(bv.max(0.0)),
                _ => v,
            },
        };
        Resolved {
            min_decay_rate: bound(c.decay, Some(m.decay_rate).filter(|d| d.is_finite())),
            min_gain_margin_db: bound(c.gain_margin_db, m.gain_margin_db.value()),
            min_phase_margin_deg: bound(c.phase_margin_deg, m.phase_margin_deg.value()),
            settle_within_horizon: c.settle_within_horizon,
            max_rms_u: c.max_rms_u,
            max_peak: c.max_peak.iter().map(|(_, n, v)| (n.clone(), *v)).collect(),
        }
    }
}

/// Admissible means: every trial of every disturbance succeeded, the linearised closed loop is
/// stable with the required decay rate and margins, the other constraints hold, and each
/// disturbance's trial-averaged portrait has the baseline's class (step 5).
#[derive(Debug, Clone, PartialEq)]
pub struct Admissibility {
    /// The baseline's class per disturbance.
    pub classes: Vec<Option<Family>>,
    /// The constraints.
    pub constraints: Resolved,
    /// State indices of `max_peak`, in its order.
    peak_states: Vec<(usize, String, f64)>,
}

impl Admissibility {
    /// The rule of a study from its baseline.
    pub fn new(c: &Constraints, baseline: &EvalPoint) -> Self {
        Admissibility {
            classes: baseline.per_disturbance.iter().map(|d| d.class).collect(),
            constraints: Resolved::new(c, baseline),
            peak_states: c.max_peak.clone(),
        }
    }

    /// Whether `p` is admissible.
    pub fn ok(&self, p: &EvalPoint) -> bool {
        self.violation(p).is_none()
    }

    /// Whether every disturbance's class equals the baseline's.
    pub fn class_kept(&self, p: &EvalPoint) -> bool {
        p.per_disturbance
            .iter()
            .zip(&self.classes)
            .all(|(d, c)| d.class == *c)
    }

    /// Whether the linear analysis alone admits a decay rate: the necessary condition checked
    /// before any simulation.
    pub fn decay_ok(&self, spectral_abscissa: f64) -> bool {
        spectral_abscissa < STABILITY_TOL && -spectral_abscissa >= self.constraints.min_decay_rate
    }

    /// The first reason `p` is not admissible (the constraint's key), or `None`.
    pub fn violation(&self, p: &EvalPoint) -> Option<String> {
        if let Some(r) = p.trials.iter().find_map(|t| t.failure.as_ref()) {
            return Some(format!("trial failed: {r}"));
        }
        if p.j_mean.is_none() {
            return Some("trial failed".into());
        }
        if !p.feasible {
            return Some("unstable".into());
        }
        if let Some(v) = self.constraint_violation(p) {
            return Some(v);
        }
        if !(self.class_kept(p) && p.per_disturbance.iter().all(|d| d.class.is_some())) {
            return Some("class changed".into());
        }
        None
    }

    fn constraint_violation(&self, p: &EvalPoint) -> Option<String> {
        let c = &self.constraints;
        let m = &p.margins;
        if !self.decay_ok(p.spectral_abscissa) {
            return Some("min_decay_rate".into());
        }
        if m.gain_margin_db
            .value()
            .is_none_or(|g| g < c.min_gain_margin_db)
        {
            return Some("min_gain_margin_db".into());
        }
        if m.phase_margin_deg
            .value()
            .is_none_or(|g| g < c.min_phase_margin_deg)
        {
            return Some("min_phase_margin_deg".into());
        }
        let costs = p.trials.iter().filter_map(|t| t.cost.as_ref());
        if c.settle_within_horizon && costs.clone().any(|c| !c.settled) {
            return Some("settle_within_horizon".into());
        }
        if let Some(lim) = c.max_rms_u
            && costs.clone().any(|c| c.rms_u > lim)
        {
            return Some("max_rms_u".into());
        }
        for (i, name, lim) in &self.peak_states {
            if p.trials
                .iter()
                .any(|t| t.peak_error.get(*i).is_some_and(|v| v > lim))
            {
                return Some(format!("max_peak.{name}"));
            }
        }
        None
    }
}

/// The sweep stage's state.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The baseline (each parameter at 0, clamped into its bounds).
    pub baseline: EvalPoint,
    /// The grid points, in grid order.
    pub points: Vec<EvalPoint>,
    /// The rule, from the baseline's classes.
    pub admissibility: Admissibility,
}

impl Sweep {
    /// Runs the sweep.
    pub fn run(r: &StudyRunner<'_>) -> Sweep {
        let mut cands = vec![baseline_value(r)];
        cands.extend(grid(r));
        let mut evals = r.evaluate_many(&cands, true);
        let points = evals.split_off(1);
        let baseline = evals.pop().expect("baseline evaluated");
        let mut admissibility = Admissibility::new(&r.study.constraints, &baseline);
        if let Some(rec) = &r.study.recorded {
            // steps 1-2 from the experiment: every disturbance keeps the recorded class
            let class = Some(rec.class());
            admissibility.classes.iter_mut().for_each(|c| *c = class);
        }
        Sweep {
            baseline,
            points,
            admissibility,
        }
    }

    /// The baseline's mean J.
    pub fn j0(&self) -> Option<f64> {
        self.baseline.j_mean
    }

    /// The baseline and the grid points.
    pub fn all(&self) -> impl Iterator<Item = &EvalPoint> {
        std::iter::once(&self.baseline).chain(self.points.iter())
    }

    /// The best admissible point of the sweep (baseline included), by mean J.
    pub fn best(&self) -> Option<&EvalPoint> {
        let mut best: Option<&EvalPoint> = None;
        for p in self.all() {
            if self.admissibility.ok(p) && best.is_none_or(|b| p.j_mean < b.j_mean) {
                best = Some(p);
            }
        }
        best
    }
}

/// The baseline: every parameter at 0, clamped into its bounds.
pub fn baseline_value(r: &StudyRunner<'_>) -> Vec<f64> {
    r.study
        .params
        .iter()
        .map(|p| 0.0f64.clamp(p.bounds.0, p.bounds.1))
        .collect()
}

/// The Cartesian product of the parameters' grids, the last parameter fastest.
pub fn grid(r: &StudyRunner<'_>) -> Vec<Vec<f64>> {
    let mut grid: Vec<Vec<f64>> = vec![vec![]];
    for p in &r.study.params {
        grid = grid
            .iter()
            .flat_map(|g| {
                p.grid.iter().map(move |v| {
                    let mut x = g.clone();
                    x.push(*v);
                    x
                })
            })
            .collect();
    }
    grid
}
