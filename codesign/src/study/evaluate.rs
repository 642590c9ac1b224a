//! Evaluating candidate parameter values: every (disturbance, trial) simulated in parallel with
//! common random numbers ([`super::simulate`]), then summarised ([`super::summarise`]): J per
//! trial, per-disturbance statistics, the trial-averaged portrait of the studied DoF and its
//! class, and the linearised closed loop's stability.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::Stage;
use super::adapted::Adapted;
use super::outcome::{SetupFailure, TrialFailure};
use super::simulate::{Simulator, TrialSet};
use super::summarise::TrialsOf;
use super::sweep::Admissibility;
use crate::cache::SimCache;
use crate::components::ComponentError;
use crate::control::Controller;
use crate::cost::TrialCost;
use crate::fit::{Classification, Family, FitSettings};
use crate::portrait::{AveragedPortrait, PortraitSummary};
use crate::problem::{Objective, Problem, StudyDef};
use crate::sim::SimError;
use std::borrow::Cow;

/// Why a candidate cannot be evaluated (its trials are then failures with this reason).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// The component's law refuses the parameter values.
    #[error("study[{study}]: {source}")]
    Law {
        /// Study index.
        study: usize,
        /// The library's reason.
        #[source]
        source: Box<ComponentError>,
    },
    /// The loop cannot be prepared for simulation.
    #[error("study[{study}]: {source}")]
    Simulation {
        /// Study index.
        study: usize,
        /// The simulator's reason.
        #[source]
        source: SimError,
    },
    /// The cache key cannot be formed.
    #[error("study[{study}]: {message}")]
    Cache {
        /// Study index.
        study: usize,
        /// What failed.
        message: String,
    },
}

/// One trial's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Disturbance index.
    pub disturbance: usize,
    /// Trial index.
    pub trial: usize,
    /// Cost figures (`None` when the trial failed: an N/A cell).
    pub cost: Option<TrialCost>,
    /// Peak |error| per state.
    pub peak_error: Vec<f64>,
    /// Failure reason, if it failed.
    pub failure: Option<TrialFailure>,
    /// Failure time (s).
    pub failed_at: Option<f64>,
    /// The environment it ran in (`[[environment]]` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<String>,
}

/// Statistics of one disturbance at one candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceStats {
    /// Disturbance name.
    pub name: String,
    /// Mean J over its trials (`None` if any failed).
    pub j_mean: Option<f64>,
    /// Standard deviation of J.
    pub j_std: Option<f64>,
    /// Mean RMS u.
    pub rms_u: Option<f64>,
    /// Mean settling time (s) over its trials, the band crossing located between samples
    /// (`None` if any failed).
    #[serde(default)]
    pub t_settle: Option<f64>,
    /// Failed trials.
    pub failures: usize,
    /// Trials.
    pub trials: usize,
    /// Class of the trial-averaged portrait (over completed trials).
    pub class: Option<Family>,
    /// Distinct failure reasons (in the order of their text).
    pub reasons: Vec<TrialFailure>,
    /// A multi-component study: the class of the averaged portrait at every adapted DoF, in the
    /// study's order (the first is `class`); empty for one DoF.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dof_classes: Vec<DofClass>,
}

/// The class of one adapted DoF's averaged portrait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DofClass {
    /// The DoF.
    pub dof: String,
    /// Its class (`None`: not classified, or undecided).
    pub class: Option<Family>,
}

/// Everything known about one candidate.
#[derive(Debug, Clone)]
pub struct EvalPoint {
    /// Parameter values.
    pub values: Vec<f64>,
    /// Mean J over every trial of every disturbance (`None`: some trial failed).
    pub j_mean: Option<f64>,
    /// Standard deviation of J over all trials.
    pub j_std: Option<f64>,
    /// Mean RMS u.
    pub rms_u: Option<f64>,
    /// Per disturbance.
    pub per_disturbance: Vec<DisturbanceStats>,
    /// Spectral abscissa of the linearised closed loop (continuous equivalent).
    pub spectral_abscissa: f64,
    /// All trials succeeded and the linearised loop is stable.
    pub feasible: bool,
    /// Class of the first disturbance's averaged portrait.
    pub class: Option<Family>,
    /// Per-trial records.
    pub trials: Vec<TrialRecord>,
    /// Averaged portraits per disturbance (kept for figures).
    pub portraits: Vec<Option<AveragedPortrait>>,
    /// What each disturbance's averaged portrait is made of (from the portrait stage on).
    pub portrait_summaries: Vec<PortraitSummary>,
    /// Full classification of the first disturbance's averaged portrait.
    pub classification: Option<Classification>,
    /// Every disturbance's classification (warm starts for a neighbouring candidate's fits).
    pub classifications: Vec<Option<Classification>>,
    /// Co-design: mean J with the LQR re-designed at this candidate.
    pub j_codesign: Option<f64>,
    /// Stability and robustness margins of the linearised closed loop.
    pub margins: crate::control::Margins,
    /// Mean J over the simulated window alone.
    pub j_window: Option<f64>,
    /// Mean J over the infinite horizon (window plus tail), where every tail exists.
    pub j_infinite: Option<f64>,
    /// `d objective / dp` in the study's parameter order, without the settling term (`J` for
    /// `objective = "fixed"`, `j_codesign` for `"codesign"`); `None` where it cannot be formed
    /// (a failed trial, an unstable loop with an infinite horizon).
    pub gradient: Option<Vec<f64>>,
    /// What the gradient leaves out (the settling term) or why there is none.
    pub gradient_note: Option<super::gradient::GradientNote>,
    /// With `[[environment]]`: the candidate in each environment, in the file's order (this
    /// point then combines them: [`super::environments`]); empty otherwise.
    pub environments: Vec<EvalPoint>,
    /// The environment this point is in (a point of [`EvalPoint::environments`]).
    pub environment: Option<String>,
    /// A multi-component study: each part's averaged portraits per disturbance (kept for
    /// figures; empty otherwise).
    pub dof_portraits: Vec<Vec<Option<AveragedPortrait>>>,
    /// Along a task: each input's effort (RMS and positive work averaged over the trials,
    /// the peak over all of them); `None` without a task or where a trial failed.
    pub inputs: Option<Vec<crate::sim::InputStats>>,
    /// Along a task: the undisturbed task's trial's inputs over time (for the report's
    /// torque figure; not in the result document).
    pub task_series: Option<super::task_trials::TaskSeries>,
}

/// What an evaluation forms beyond its trials' costs, the linear analysis and (to the runner's
/// last stage) the portraits' classes: an evaluation request. The objective's gradient is
/// formed only where a search reads it (the gradient-based local search, the reported
/// optimum, a grid the user asked for), and a candidate the search only needs to judge may stop
/// classifying at the first class that refuses it.
#[derive(Debug, Clone, Copy)]
pub struct Need<'n> {
    /// Form the objective's gradient (else `gradient` is `None` and `gradient_note` is
    /// [`super::gradient::GradientNote::NotRequested`]).
    pub gradient: bool,
    /// Classify the portraits only until one breaks this rule's class invariance, in the order
    /// [`Admissibility::violation`] reads them: the first refusal decides, so the verdict and
    /// the violation are those of a full evaluation; the classes after it stay `None`.
    pub refuse_early: Option<&'n Admissibility>,
}

impl Need<'static> {
    /// Everything: the gradient and every class.
    pub const ALL: Need<'static> = Need {
        gradient: true,
        refuse_early: None,
    };
    /// Every class, no gradient.
    pub const NO_GRADIENT: Need<'static> = Need {
        gradient: false,
        refuse_early: None,
    };
}

impl<'n> Need<'n> {
    /// Without the gradient, judged by `rule` (classes only until the first refusal).
    pub fn judge(rule: &'n Admissibility) -> Need<'n> {
        Need {
            gradient: false,
            refuse_early: Some(rule),
        }
    }
}

/// A study ready to evaluate candidates.
pub struct StudyRunner<'a> {
    /// The problem.
    pub problem: &'a Problem,
    /// The study.
    pub study: &'a StudyDef,
    /// Index of the study.
    pub index: usize,
    /// The fit settings.
    pub fit: FitSettings,
    /// The simulation cache.
    pub cache: &'a SimCache,
    /// The last stage to run.
    pub until: Stage,
    /// What the search minimises (the study's, unless overridden for the side-by-side run).
    pub objective: Objective,
    /// The problem the controller is designed on: `problem` itself, or for an environment's
    /// runner the nominal problem (the robot does not know its environment).
    pub nominal: &'a Problem,
}

impl<'a> StudyRunner<'a> {
    /// The runner of study `index` (validated with the problem: nothing can fail here).
    pub fn new(problem: &'a Problem, index: usize, cache: &'a SimCache) -> Self {
        StudyRunner {
            problem,
            study: &problem.studies[index],
            index,
            fit: problem.fit.clone(),
            cache,
            until: Stage::Report,
            objective: problem.studies[index].objective,
            nominal: problem,
        }
    }

    /// A copy that stops after the simulation stage (trials, costs and the linear analysis; no
    /// portraits or fits).
    pub fn costs_only(&self) -> StudyRunner<'a> {
        StudyRunner {
            problem: self.problem,
            study: self.study,
            index: self.index,
            fit: self.fit.clone(),
            cache: self.cache,
            until: self.until.min(Stage::Simulate),
            objective: self.objective,
            nominal: self.nominal,
        }
    }

    /// The controller the loop runs at candidate `p`: the problem's, or (co-design objective)
    /// the LQR re-designed on the adapted plant (`None` where that design fails).
    pub fn controller_for(&self, p: &[f64]) -> Option<Cow<'a, Controller>> {
        match self.objective {
            Objective::Fixed => Some(Cow::Borrowed(&self.problem.controller)),
            Objective::Codesign => self.redesign(p).map(Cow::Owned),
        }
    }

    /// The LQR re-designed at `p` on the nominal problem's adapted plant (`None` for given
    /// gains, or where the design fails).
    pub fn redesign(&self, p: &[f64]) -> Option<Controller> {
        Adapted::new(self.nominal, self.index).redesigned(p)
    }

    /// Spectral abscissa of the loop at `p` under [`StudyRunner::controller_for`].
    pub fn abscissa_at(&self, p: &[f64]) -> f64 {
        if self.has_environments() {
            return self
                .environment_runners()
                .iter()
                .map(|r| r.abscissa_at(p))
                .fold(f64::NEG_INFINITY, f64::max);
        }
        match self.controller_for(p) {
            Some(c) => self.spectral_abscissa(p, &c),
            None => f64::INFINITY,
        }
    }

    /// The adapted system.
    pub fn adapted(&self) -> Adapted<'a> {
        Adapted::new(self.problem, self.index)
    }

    /// The simulator.
    pub fn simulator(&self) -> Simulator<'a> {
        Simulator {
            adapted: self.adapted(),
            cache: self.cache,
        }
    }

    /// Spectral abscissa of the linearised closed loop at `p` with controller `c`.
    pub fn spectral_abscissa(&self, p: &[f64], c: &Controller) -> f64 {
        self.adapted().spectral_abscissa(p, c)
    }

    /// Evaluates several candidates, parallel over (candidate, disturbance, trial); the result
    /// does not depend on the thread count. A candidate given twice is summarised once.
    /// Everything is formed ([`Need::ALL`]).
    pub fn evaluate_many(&self, candidates: &[Vec<f64>], keep_portraits: bool) -> Vec<EvalPoint> {
        self.evaluate_many_for(candidates, keep_portraits, Need::ALL)
    }

    /// [`StudyRunner::evaluate_many`] forming what `need` asks for.
    pub fn evaluate_many_for(
        &self,
        candidates: &[Vec<f64>],
        keep_portraits: bool,
        need: Need<'_>,
    ) -> Vec<EvalPoint> {
        if self.has_environments() {
            return self.evaluate_environments(candidates, keep_portraits, need);
        }
        if self.objective == Objective::Codesign {
            return candidates
                .par_iter()
                .map(|p| self.evaluate_redesigned(p, keep_portraits, need))
                .collect();
        }
        let set = TrialSet::in_sample(&self.adapted());
        let sims = self
            .simulator()
            .simulate_many(candidates, &self.problem.controller);
        let first: Vec<usize> = (0..candidates.len())
            .map(|i| {
                candidates[..i]
                    .iter()
                    .position(|c| c == &candidates[i])
                    .unwrap_or(i)
            })
            .collect();
        let unique: Vec<usize> = (0..candidates.len()).filter(|&i| first[i] == i).collect();
        let points: Vec<EvalPoint> = unique
            .par_iter()
            .map(|&ci| {
                let p = &candidates[ci];
                let trials = match &sims[ci] {
                    Ok(v) => Ok(v.as_slice()),
                    Err(e) => Err(SetupFailure::Study(e.clone())),
                };
                let of = TrialsOf::new(&self.problem.controller, &set.jobs, trials);
                let mut pt = self.summarise_for(p, &of, keep_portraits, need);
                if self.study.codesign
                    && let Some(c) = self.redesign(p)
                {
                    pt.j_codesign = self.codesign_j(p, &c);
                }
                pt
            })
            .collect();
        first
            .iter()
            .map(|&f| points[unique.iter().position(|&u| u == f).expect("unique")].clone())
            .collect()
    }

    /// Evaluates one candidate with the LQR re-designed on its adapted plant (co-design
    /// objective); a failed design makes every trial a failure with that reason.
    fn evaluate_redesigned(&self, p: &[f64], keep_portraits: bool, need: Need<'_>) -> EvalPoint {
        let set = TrialSet::in_sample(&self.adapted());
        let fixed = &self.problem.controller;
        let c = self.controller_for(p);
        let sims = match &c {
            Some(c) => self.simulator().simulate_many(&[p.to_vec()], c).pop(),
            None => None,
        };
        let trials = match &sims {
            Some(Ok(v)) => Ok(v.as_slice()),
            Some(Err(e)) => Err(SetupFailure::Study(e.clone())),
            None => Err(SetupFailure::Redesign),
        };
        let of = TrialsOf::new(c.as_deref().unwrap_or(fixed), &set.jobs, trials);
        let mut pt = self.summarise_for(p, &of, keep_portraits, need);
        pt.j_codesign = pt.j_mean;
        pt
    }

    /// Evaluates one candidate.
    pub fn evaluate(&self, p: &[f64], keep_portraits: bool) -> EvalPoint {
        self.evaluate_for(p, keep_portraits, Need::ALL)
    }

    /// Evaluates one candidate, forming what `need` asks for.
    pub fn evaluate_for(&self, p: &[f64], keep_portraits: bool, need: Need<'_>) -> EvalPoint {
        self.evaluate_many_for(&[p.to_vec()], keep_portraits, need)
            .pop()
            .expect("one candidate, one point")
    }

    /// Mean J of the in-sample trials with controller `c` (`None` if any trial fails).
    pub fn codesign_j(&self, p: &[f64], c: &Controller) -> Option<f64> {
        let sims = self
            .simulator()
            .simulate_many(&[p.to_vec()], c)
            .pop()?
            .ok()?;
        let an = self.adapted().analysis(p, c);
        let set = TrialSet::in_sample(&self.adapted());
        let mut js = Vec::with_capacity(sims.len());
        for (tr, &(d, _)) in sims.iter().zip(&set.jobs) {
            if !tr.status.is_ok() {
                return None;
            }
            js.push(self.cost_of(tr, d, &an).ok()?.j);
        }
        Some(js.iter().sum::<f64>() / js.len().max(1) as f64)
    }
}

/// Mean and (population) standard deviation, summed in order.
pub fn mean_std(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = v.clone().count().max(1) as f64;
    let m = v.clone().sum::<f64>() / n;
    let s = (v.map(|x| (x - m) * (x - m)).sum::<f64>() / n).sqrt();
    (m, s)
}
