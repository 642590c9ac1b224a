//! The sweep stage: the baseline and every grid point (the Cartesian product of the parameters'
//! grids) evaluated at once, and the admissibility rule the later stages judge candidates by.

use serde::{Deserialize, Serialize};

use super::STABILITY_TOL;
use super::evaluate::{EvalPoint, Need, StudyRunner};
use super::outcome::Violation;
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
    /// A multi-component study: the baseline's class at every adapted DoF, per disturbance
    /// (empty lists for one DoF).
    pub dof_classes: Vec<Vec<Option<Family>>>,
    /// The constraints.
    pub constraints: Resolved,
    /// State indices of `max_peak`, in its order.
    peak_states: Vec<(usize, String, f64)>,
    /// With `[[environment]]`: the rule of each environment, from its baseline (a candidate
    /// is admissible when it is in every environment).
    pub environments: Vec<Admissibility>,
    /// Whether the first disturbance is the undisturbed task ([`Admissibility::along_task`]).
    task: bool,
}

impl Admissibility {
    /// The rule of a study from its baseline.
    pub fn new(c: &Constraints, baseline: &EvalPoint) -> Self {
        let classes = |b: &EvalPoint| b.per_disturbance.iter().map(|d| d.class).collect();
        let dof_classes = |b: &EvalPoint| {
            b.per_disturbance
                .iter()
                .map(|d| d.dof_classes.iter().map(|c| c.class).collect())
                .collect()
        };
        // relative constraints are resolved once, against the baseline's worst figures over
        // the environments ([`super::environments`]), and then hold in each environment
        let constraints = Resolved::new(c, baseline);
        Admissibility {
            classes: classes(baseline),
            dof_classes: dof_classes(baseline),
            environments: baseline
                .environments
                .iter()
                .map(|b| Admissibility {
                    classes: classes(b),
                    dof_classes: dof_classes(b),
                    constraints: constraints.clone(),
                    peak_states: c.max_peak.clone(),
                    environments: Vec::new(),
                    task: false,
                })
                .collect(),
            constraints,
            peak_states: c.max_peak.clone(),
            task: false,
        }
    }

    /// The environments' rules paired with `p`'s points in them (empty without environments).
    fn per_environment<'s, 'p>(
        &'s self,
        p: &'p EvalPoint,
    ) -> impl Iterator<Item = (&'s Admissibility, &'p EvalPoint)> {
        self.environments.iter().zip(&p.environments)
    }

    /// The rule along a task: the first disturbance is the undisturbed task's trial (in every
    /// environment too).
    pub fn along_task(mut self, task: bool) -> Self {
        self.task = task;
        for e in &mut self.environments {
            e.task = task;
        }
        self
    }

    /// Whether `p` is admissible.
    pub fn ok(&self, p: &EvalPoint) -> bool {
        self.violation(p).is_none()
    }

    /// Whether every disturbance's class equals the baseline's. Along a task the undisturbed
    /// task's trial (the first, [`crate::problem::TASK_TRIAL`]) is left out: its motion is the
    /// reference's, prescribed whatever the component (its class, `task_class`, is reported;
    /// a centre and a spiral of vanishing decay fit a tracked orbit alike), and the invariance
    /// is that of the error transients after each disturbance.
    pub fn class_kept(&self, p: &EvalPoint) -> bool {
        if !self.environments.is_empty() {
            return self.per_environment(p).all(|(a, q)| a.class_kept(q));
        }
        p.per_disturbance
            .iter()
            .zip(&self.classes)
            .enumerate()
            .all(|(i, (d, c))| (self.task && i == 0) || d.class == *c)
            && p.per_disturbance
                .iter()
                .zip(&self.dof_classes)
                .enumerate()
                .all(|(i, (d, cs))| {
                    (self.task && i == 0)
                        || (d.dof_classes.len() == cs.len()
                            && d.dof_classes.iter().zip(cs).all(|(a, b)| a.class == *b))
                })
    }

    /// Whether the class checks of a candidate may stop at the first class that refuses it
    /// ([`Admissibility::refuses_class`]): not along a task (the first disturbance's class is
    /// reported but not judged) nor with environments (each is judged by its own rule).
    pub fn refuses_early(&self) -> bool {
        !self.task && self.environments.is_empty()
    }

    /// Whether `class`, disturbance `d`'s class at adapted DoF `j` (0: the studied DoF),
    /// refuses the candidate: undecided, or not the baseline's (what
    /// [`Admissibility::violation`] reports as the class changed). The rule reads every
    /// disturbance at the studied DoF first, then each disturbance's other DoFs in order.
    pub fn refuses_class(&self, d: usize, j: usize, class: Option<Family>) -> bool {
        let base = if j == 0 {
            match self.classes.get(d) {
                Some(c) => *c,
                None => return class.is_none(),
            }
        } else {
            self.dof_classes
                .get(d)
                .and_then(|b| b.get(j).copied())
                .flatten()
        };
        class.is_none() || class != base
    }

    /// Whether the linear analysis alone admits a decay rate: the necessary condition checked
    /// before any simulation.
    pub fn decay_ok(&self, spectral_abscissa: f64) -> bool {
        self.linear_violation(spectral_abscissa).is_none()
    }

    /// What the linear analysis alone refuses: an unstable loop (spectral abscissa from
    /// [`STABILITY_TOL`] on), or a decay rate below the minimum.
    pub fn linear_violation(&self, spectral_abscissa: f64) -> Option<Violation> {
        let limit = self.constraints.min_decay_rate;
        // NaN counts as unstable
        let stable = spectral_abscissa < STABILITY_TOL;
        let fast_enough = -spectral_abscissa >= limit;
        if !stable {
            Some(Violation::Unstable { spectral_abscissa })
        } else if !fast_enough {
            Some(Violation::MinDecayRate {
                value: -spectral_abscissa,
                limit,
            })
        } else {
            None
        }
    }

    /// The first rule `p` breaks, or `None` (admissible).
    pub fn violation(&self, p: &EvalPoint) -> Option<Violation> {
        if !self.environments.is_empty() {
            return self.per_environment(p).find_map(|(a, q)| a.violation(q));
        }
        self.violation_but_class(p)
            .or_else(|| self.class_violation(p))
    }

    /// The first rule `p` breaks apart from class invariance (what a candidate's trials and
    /// linear analysis decide before its portraits are fitted), or `None`.
    pub fn violation_but_class(&self, p: &EvalPoint) -> Option<Violation> {
        if !self.environments.is_empty() {
            return self
                .per_environment(p)
                .find_map(|(a, q)| a.violation_but_class(q));
        }
        if let Some(r) = p.trials.iter().find_map(|t| t.failure.as_ref()) {
            return Some(Violation::TrialFailed(Some(r.clone())));
        }
        if p.j_mean.is_none() {
            return Some(Violation::TrialFailed(None));
        }
        if !p.feasible {
            return Some(Violation::Unstable {
                spectral_abscissa: p.spectral_abscissa,
            });
        }
        self.constraint_violation(p)
    }

    /// What the linear analysis alone refuses, margins included: [`Self::linear_violation`],
    /// then a gain or phase margin below its minimum (or undefined).
    pub fn linear_margin_violation(&self, m: &crate::control::Margins) -> Option<Violation> {
        let c = &self.constraints;
        if let Some(v) = self.linear_violation(-m.decay_rate) {
            return Some(v);
        }
        let gain = m.gain_margin_db.value();
        if gain.is_none_or(|g| g < c.min_gain_margin_db) {
            return Some(Violation::MinGainMarginDb {
                value: gain,
                limit: c.min_gain_margin_db,
            });
        }
        let phase = m.phase_margin_deg.value();
        if phase.is_none_or(|g| g < c.min_phase_margin_deg) {
            return Some(Violation::MinPhaseMarginDeg {
                value: phase,
                limit: c.min_phase_margin_deg,
            });
        }
        None
    }

    /// The first disturbance whose class differs from the baseline's, or is undecided (then,
    /// for several adapted DoFs, the first other DoF's: named `"<disturbance> at <dof>"`).
    fn class_violation(&self, p: &EvalPoint) -> Option<Violation> {
        let first = p.per_disturbance.iter().enumerate().find_map(|(i, d)| {
            if self.task && i == 0 {
                return None;
            }
            let base = self.classes.get(i);
            (base.is_some_and(|c| d.class != *c) || d.class.is_none()).then(|| {
                Violation::ClassChanged {
                    disturbance: d.name.clone(),
                    from: base.copied().flatten(),
                    to: d.class,
                }
            })
        });
        first.or_else(|| {
            p.per_disturbance.iter().enumerate().find_map(|(i, d)| {
                if self.task && i == 0 {
                    return None;
                }
                let base = self.dof_classes.get(i);
                d.dof_classes
                    .iter()
                    .enumerate()
                    .skip(1)
                    .find_map(|(j, dc)| {
                        let from = base.and_then(|b| b.get(j).copied()).flatten();
                        (dc.class != from || dc.class.is_none()).then(|| Violation::ClassChanged {
                            disturbance: format!("{} at {}", d.name, dc.dof),
                            from,
                            to: dc.class,
                        })
                    })
            })
        })
    }

    fn constraint_violation(&self, p: &EvalPoint) -> Option<Violation> {
        let c = &self.constraints;
        if let Some(v) = self.linear_violation(p.spectral_abscissa) {
            return Some(v);
        }
        if let Some(v) = self.linear_margin_violation(&p.margins) {
            return Some(v);
        }
        let costs = p.trials.iter().filter_map(|t| t.cost.as_ref());
        if c.settle_within_horizon && costs.clone().any(|c| !c.settled) {
            return Some(Violation::SettleWithinHorizon);
        }
        if let Some(limit) = c.max_rms_u {
            let value = costs.map(|c| c.rms_u).fold(f64::NEG_INFINITY, f64::max);
            if value > limit {
                return Some(Violation::MaxRmsU { value, limit });
            }
        }
        self.peak_violation(p)
    }

    /// The first `max_peak` state some trial exceeds.
    fn peak_violation(&self, p: &EvalPoint) -> Option<Violation> {
        self.peak_states.iter().find_map(|(i, name, limit)| {
            let value = p
                .trials
                .iter()
                .filter_map(|t| t.peak_error.get(*i).copied())
                .fold(f64::NEG_INFINITY, f64::max);
            (value > *limit).then(|| Violation::MaxPeak {
                state: name.clone(),
                value,
                limit: *limit,
            })
        })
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
        // the rows of a grid the user asked for carry their gradient; the global sample's
        // (a multi-component study without grids) only where the search asks for it
        let need = if r.study.params.iter().any(|p| !p.grid.is_empty()) {
            Need::ALL
        } else {
            Need::NO_GRADIENT
        };
        let mut evals = r.evaluate_many_for(&cands, true, need);
        let points = evals.split_off(1);
        let baseline = evals.pop().expect("baseline evaluated");
        let mut admissibility = Admissibility::new(&r.study.constraints, &baseline)
            .along_task(r.problem.task.is_some());
        if let Some(rec) = &r.study.recorded {
            // steps 1-2 from the experiment: every disturbance keeps the recorded class
            let class = Some(rec.class());
            admissibility.classes.iter_mut().for_each(|c| *c = class);
            for a in &mut admissibility.environments {
                a.classes.iter_mut().for_each(|c| *c = class);
            }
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

/// The Cartesian product of the parameters' grids, the last parameter fastest. A
/// multi-component study without any grid sweeps the global sample instead (nothing beyond the
/// baseline with `global = false`); beside other grids, a parameter without one stays at its
/// baseline value.
pub fn grid(r: &StudyRunner<'_>) -> Vec<Vec<f64>> {
    let params = &r.study.params;
    if params.iter().all(|p| p.grid.is_empty()) {
        let s = &r.study.search;
        return if s.global {
            super::search::global_sample(params, s.samples, r.problem.seed)
        } else {
            Vec::new()
        };
    }
    let base = baseline_value(r);
    let mut grid: Vec<Vec<f64>> = vec![vec![]];
    for (i, p) in params.iter().enumerate() {
        let values = if p.grid.is_empty() {
            std::slice::from_ref(&base[i])
        } else {
            p.grid.as_slice()
        };
        grid = grid
            .iter()
            .flat_map(|g| {
                values.iter().map(move |v| {
                    let mut x = g.clone();
                    x.push(*v);
                    x
                })
            })
            .collect();
    }
    grid
}
