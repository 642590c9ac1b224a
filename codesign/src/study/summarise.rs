//! From a candidate's trials to what is known about it ([`EvalPoint`]): the cost J of eq (6)
//! per trial, per-disturbance statistics (Table 5's cells), each disturbance's trial-averaged
//! portrait ([`crate::portrait`]) and its class (steps 1-2), and feasibility.

use rayon::prelude::*;

use super::Stage;
use super::analysis::Analysis;
use super::evaluate::{
    DisturbanceStats, DofClass, EvalPoint, Need, StudyRunner, TrialRecord, mean_std,
};
use super::gradient::GradientNote;
use super::outcome::{SetupFailure, TrialFailure};
use super::sweep::Admissibility;
use crate::cost::{ExactWindow, TailRefusal, TrialCost};
use crate::fit::{Classification, Family};
use crate::portrait::{AveragedPortrait, PortraitSummary, average_simulated, fit_settings_for};
use crate::sim::{Trial, TrialStatus};
use crate::stage_times::StageClock;

/// A candidate's trials as summarised: the trials of one (disturbance, trial) list, or why the
/// candidate's loop could not be set up, and the controller they ran under.
pub struct TrialsOf<'t> {
    /// The controller.
    pub controller: &'t crate::control::Controller,
    /// `(disturbance, trial index)` of each entry.
    pub jobs: &'t [(usize, usize)],
    /// The trials, one per job, or why there are none.
    pub trials: Result<&'t [Trial], SetupFailure>,
}

impl<'t> TrialsOf<'t> {
    /// The trials of `jobs` run under `controller`, or why there are none.
    pub fn new(
        controller: &'t crate::control::Controller,
        jobs: &'t [(usize, usize)],
        trials: Result<&'t [Trial], SetupFailure>,
    ) -> Self {
        TrialsOf {
            controller,
            jobs,
            trials,
        }
    }

    /// Job `i`'s trial, or why there is none.
    fn trial(&self, i: usize) -> Result<&'t Trial, &SetupFailure> {
        match &self.trials {
            Ok(v) => Ok(&v[i]),
            Err(e) => Err(e),
        }
    }
}

/// One disturbance's portrait stage and fit stage.
struct PortraitOutcome {
    portrait: Option<AveragedPortrait>,
    summary: Option<PortraitSummary>,
    classification: Option<Classification>,
    class: Option<Family>,
}

impl StudyRunner<'_> {
    /// The cost of one trial (settling judged on the studied DoF's position by default), with
    /// the candidate's tail model; an error is the trial's failure reason (an infinite horizon
    /// without a usable tail).
    pub fn cost_of(&self, tr: &Trial, d: usize, an: &Analysis) -> Result<TrialCost, TailRefusal> {
        let dofs = self.problem.plant.dofs();
        // settling judged at every adapted DoF's position
        let positions: Vec<usize> = self
            .study
            .adapted_dofs()
            .iter()
            .map(|&i| dofs[i].position)
            .collect();
        let traj = crate::cost::Trajectory {
            x: &tr.x,
            u: &tr.u,
            n: tr.nx,
            m: tr.nu,
            dt: self.problem.sim.dt,
            integral: tr.integral,
        };
        let exact = an.window.as_ref().map(|model| ExactWindow {
            model,
            disturbance: &self.problem.disturbances[d].0,
        });
        self.problem
            .cost
            .evaluate(&traj, &positions, an.tail.as_ref(), exact)
    }

    fn record(
        &self,
        (d, t): (usize, usize),
        tr: Result<&Trial, &SetupFailure>,
        an: &Analysis,
    ) -> TrialRecord {
        let tr = match tr {
            Ok(tr) => tr,
            Err(setup) => {
                return TrialRecord {
                    disturbance: d,
                    trial: t,
                    cost: None,
                    peak_error: vec![],
                    failure: Some(TrialFailure::Setup(setup.clone())),
                    failed_at: Some(0.0),
                    environment: None,
                };
            }
        };
        let reference = &self.problem.cost.reference;
        let peak_error = (0..tr.nx)
            .map(|i| {
                tr.state(i)
                    .map(|v| (v - reference[i]).abs())
                    .fold(0.0, f64::max)
            })
            .collect();
        let (cost, failure, failed_at) = match &tr.status {
            TrialStatus::Completed => match self.cost_of(tr, d, an) {
                Ok(c) => (Some(c), None, None),
                Err(why) => (
                    None,
                    Some(TrialFailure::Tail(why)),
                    Some(self.problem.sim.horizon),
                ),
            },
            TrialStatus::Failed { reason, t: tf } => (
                None,
                Some(TrialFailure::Simulation(reason.clone())),
                Some(*tf),
            ),
        };
        TrialRecord {
            disturbance: d,
            trial: t,
            cost,
            peak_error,
            failure,
            failed_at,
            environment: None,
        }
    }

    /// Steps 1-2 for one disturbance at DoF `dof`: the averaged portrait of its completed
    /// trials, then (from the fit stage on) the template fits, and (from the classify stage on)
    /// the class.
    fn portrait_of(&self, d: usize, dof: usize, ok: &[&Trial], depth: Stage) -> PortraitOutcome {
        let none = PortraitOutcome {
            portrait: None,
            summary: None,
            classification: None,
            class: None,
        };
        if ok.is_empty() || depth < Stage::Portrait {
            return none;
        }
        let prob = self.problem;
        let dof = &prob.plant.dofs()[dof];
        let grid = prob.sim.grid();
        let Some(mut portrait) = average_simulated(ok, dof.position, dof.velocity, &grid) else {
            return none;
        };
        // the portrait is about the equilibrium, where the templates converge (a robot's
        // operating point is rarely at q = 0)
        let (q_eq, qd_eq) = (prob.x_eq[dof.position], prob.x_eq[dof.velocity]);
        portrait.q.iter_mut().for_each(|q| *q -= q_eq);
        portrait.qdot.iter_mut().for_each(|v| *v -= qd_eq);
        let dist = &prob.disturbances[d].0;
        let summary = Some(portrait.summary(&dist.name, ok.len()));
        let classification = (depth >= Stage::Fit)
            .then(|| {
                self.cache.times().time(StageClock::Fit, || {
                    let settings = fit_settings_for(&self.fit, dist);
                    self.cache.classes().classify(&portrait, &settings)
                })
            })
            .flatten();
        let class = classification
            .as_ref()
            .filter(|_| depth >= Stage::Classify)
            .map(|c| c.best);
        PortraitOutcome {
            portrait: Some(portrait),
            summary,
            classification,
            class,
        }
    }

    /// Summarises one candidate's trials, forming what `need` asks for.
    pub fn summarise_for(
        &self,
        p: &[f64],
        of: &TrialsOf<'_>,
        keep_portraits: bool,
        need: Need<'_>,
    ) -> EvalPoint {
        self.summarise_with(p, of, keep_portraits, self.until, need)
    }

    /// Summarises one candidate's trials through stage `depth` at most without the gradient
    /// (`gradient` `None`, `gradient_note` `not_requested`): for evaluations nobody reports a
    /// gradient of (the verification's re-runs).
    pub fn summarise_without_gradient(
        &self,
        p: &[f64],
        of: &TrialsOf<'_>,
        keep_portraits: bool,
        depth: Stage,
    ) -> EvalPoint {
        self.summarise_with(p, of, keep_portraits, depth, Need::NO_GRADIENT)
    }

    /// The linear analysis of the loop at `p` and every trial's record (its cost), the
    /// trials' costs formed in parallel.
    fn analysis_and_records(&self, p: &[f64], of: &TrialsOf<'_>) -> (Analysis, Vec<TrialRecord>) {
        let clock = self.cache.times();
        let an = clock.time(StageClock::Margins, || {
            self.adapted().analysis(p, of.controller)
        });
        let records = of
            .jobs
            .par_iter()
            .enumerate()
            .map(|(i, &job)| clock.time(StageClock::Cost, || self.record(job, of.trial(i), &an)))
            .collect();
        (an, records)
    }

    fn summarise_with(
        &self,
        p: &[f64],
        of: &TrialsOf<'_>,
        keep_portraits: bool,
        depth: Stage,
        need: Need<'_>,
    ) -> EvalPoint {
        let depth = depth.min(self.until);
        let prob = self.problem;
        // along a task: each trial's input effort, then everything about its error view
        let along = super::task_trials::AlongTask::of(prob, of);
        let view = along.as_ref().map(|a| a.view(of));
        let raw = of;
        let transient = along.as_ref().map(|a| a.transient(of));
        let of = view.as_ref().unwrap_or(of);
        let por = transient.as_ref().unwrap_or(of);
        let mut per_disturbance = Vec::with_capacity(prob.disturbances.len());
        let mut portraits = Vec::with_capacity(prob.disturbances.len());
        let mut summaries = Vec::new();
        let mut classifications = Vec::with_capacity(prob.disturbances.len());
        let parts = self.study.adaptation.parts();
        let mut dof_portraits: Vec<Vec<Option<AveragedPortrait>>> = vec![Vec::new(); parts.len()];
        let idx: Vec<Vec<usize>> = (0..prob.disturbances.len())
            .map(|d| (0..of.jobs.len()).filter(|&i| of.jobs[i].0 == d).collect())
            .collect();
        // along a task: the undisturbed task's portrait is the motion itself (`task_class`);
        // the disturbances' are their transients about it
        let oks: Vec<Vec<&Trial>> = idx
            .iter()
            .map(|idx| {
                idx.iter()
                    .filter_map(|&i| por.trial(i).ok())
                    .filter(|tr| tr.status.is_ok())
                    .collect()
            })
            .collect();
        // the linear analysis and the costs do not depend on the portraits: both at once
        let ((an, mut records), outs) = rayon::join(
            || self.analysis_and_records(p, of),
            || self.portraits(&oks, depth, need.refuse_early),
        );
        if let Some(a) = &along {
            a.add_work(prob.cost.work_weight, &mut records);
        }
        for (d, row) in outs.into_iter().enumerate() {
            let mut stats = disturbance_stats(
                &prob.disturbances[d].0.name,
                &idx[d],
                &records,
                row[0].class,
            );
            stats.dof_classes = dof_classes(parts, &row, &mut dof_portraits);
            per_disturbance.push(stats);
            let first = row.into_iter().next().expect("the studied DoF's outcome");
            classifications.push(first.classification);
            summaries.extend(first.summary);
            portraits.push(if keep_portraits { first.portrait } else { None });
        }
        let all: Vec<&TrialCost> = records.iter().filter_map(|r| r.cost.as_ref()).collect();
        let all_ok = all.len() == records.len() && !records.is_empty();
        let (j_mean, j_std, rms_u) = moments(all_ok, &all);
        let j_window = mean_if(all_ok, &all.iter().map(|c| c.j_window).collect::<Vec<_>>());
        let j_infinite = mean_if(
            all_ok && all.iter().all(|c| c.j_tail.is_some()),
            &all.iter()
                .map(|c| c.j_window + c.j_tail.unwrap_or(f64::NAN))
                .collect::<Vec<_>>(),
        );
        let sa = an.spectral_abscissa;
        let inputs = along.as_ref().and_then(|a| a.mean_inputs(all_ok));
        let task_series = super::task_trials::AlongTask::task_series(prob, raw);
        let (gradient, gradient_note) = if need.gradient {
            self.gradient_of(p, of, &an, all_ok)
        } else {
            (None, Some(GradientNote::NotRequested))
        };
        EvalPoint {
            values: p.to_vec(),
            j_mean,
            j_std,
            rms_u,
            class: per_disturbance.first().and_then(|d| d.class),
            per_disturbance,
            spectral_abscissa: sa,
            feasible: all_ok && sa < super::STABILITY_TOL,
            trials: records,
            portraits,
            portrait_summaries: summaries,
            classification: classifications.first().cloned().flatten(),
            classifications,
            j_codesign: None,
            margins: an.margins,
            j_window,
            j_infinite,
            gradient,
            gradient_note,
            environments: Vec::new(),
            environment: None,
            dof_portraits: if keep_portraits {
                dof_portraits
            } else {
                Vec::new()
            },
            inputs,
            task_series,
        }
    }

    /// Steps 1-2 for every disturbance (its completed trials `oks[d]`) at every adapted DoF
    /// (the studied DoF first, then a multi-component study's other parts), as
    /// `[disturbance][part]`, the portraits fitted in parallel. With `rule`, the portraits are
    /// judged in the order the rule reads their classes (every disturbance at the studied DoF,
    /// then each disturbance's other DoFs) until one refuses the candidate; the rest are averaged
    /// but not fitted. The fits run a chunk of as many portraits as there are worker threads at a
    /// time, and a portrait after the refusal loses the fit it may have got in its chunk: the
    /// outcome is that of fitting one portrait after another, for any thread count.
    fn portraits(
        &self,
        oks: &[Vec<&Trial>],
        depth: Stage,
        rule: Option<&Admissibility>,
    ) -> Vec<Vec<PortraitOutcome>> {
        let parts = self.study.adaptation.parts();
        let dofs: Vec<usize> = std::iter::once(self.study.dof)
            .chain(parts.iter().skip(1).map(|part| part.dof))
            .collect();
        let rule = rule.filter(|r| r.refuses_early() && depth >= Stage::Classify);
        // the order the rule reads the classes in
        let order: Vec<(usize, usize)> = (0..oks.len())
            .map(|d| (d, 0))
            .chain((0..oks.len()).flat_map(|d| (1..dofs.len()).map(move |j| (d, j))))
            .collect();
        let chunk = match rule {
            Some(_) => rayon::current_num_threads().max(1),
            None => order.len().max(1),
        };
        let mut refused = false;
        let mut done: Vec<PortraitOutcome> = Vec::with_capacity(order.len());
        for jobs in order.chunks(chunk) {
            let at = if refused { Stage::Portrait } else { depth };
            let outs: Vec<PortraitOutcome> = jobs
                .par_iter()
                .map(|&(d, j)| self.portrait_of(d, dofs[j], &oks[d], at))
                .collect();
            for (mut out, &(d, j)) in outs.into_iter().zip(jobs) {
                if refused {
                    out.classification = None;
                    out.class = None;
                } else if let Some(r) = rule {
                    refused = r.refuses_class(d, j, out.class);
                }
                done.push(out);
            }
        }
        let mut rows: Vec<Vec<Option<PortraitOutcome>>> = (0..oks.len())
            .map(|_| (0..dofs.len()).map(|_| None).collect())
            .collect();
        for (out, &(d, j)) in done.into_iter().zip(&order) {
            rows[d][j] = Some(out);
        }
        rows.into_iter()
            .map(|row| {
                row.into_iter()
                    .map(|o| o.expect("every portrait judged"))
                    .collect()
            })
            .collect()
    }

    /// The objective's gradient at `p` from the summarised trials (every trial completed),
    /// and its note: linear loops exactly from the trials ([`super::gradient`]).
    fn gradient_of(
        &self,
        p: &[f64],
        of: &TrialsOf<'_>,
        an: &Analysis,
        all_ok: bool,
    ) -> (Option<Vec<f64>>, Option<GradientNote>) {
        if crate::sim::tracks_law(of.controller) || self.problem.task.is_some() {
            // the exact gradients assume the regulation law u = u* - K (x - x*)
            return (None, Some(GradientNote::TrackingLaw));
        }
        let settle_note =
            (self.problem.cost.eta > 0.0).then_some(GradientNote::WithoutSettlingTerm);
        let Ok(trials) = &of.trials else {
            return (None, settle_note);
        };
        if !all_ok {
            return (None, settle_note);
        }
        let pairs: Vec<(&Trial, (usize, usize))> =
            trials.iter().zip(of.jobs.iter().copied()).collect();
        if trials.iter().all(|t| t.integral.is_none()) && an.window.is_some() {
            let g = self.cache.times().time(StageClock::Gradient, || {
                self.linear_gradient(p, of.controller, &pairs, an).ok()
            });
            return (g, settle_note);
        }
        // a nonlinear loop: formed on request ([`StudyRunner::complete_gradient`])
        (None, Some(GradientNote::NotRequested))
    }
}

/// A multi-component study: the class at every adapted DoF of one disturbance's `row` (one
/// outcome per part), each part's portrait pushed onto `portraits` (one list per part); empty
/// for one DoF.
fn dof_classes(
    parts: &[crate::problem::PartDef],
    row: &[PortraitOutcome],
    portraits: &mut [Vec<Option<AveragedPortrait>>],
) -> Vec<DofClass> {
    parts
        .iter()
        .zip(row)
        .zip(portraits.iter_mut())
        .map(|((part, out), list)| {
            list.push(out.portrait.clone());
            DofClass {
                dof: part.dof_name.clone(),
                class: out.class,
            }
        })
        .collect()
}

/// `(mean J, std J, mean RMS u)` when every trial completed.
fn moments(all_ok: bool, costs: &[&TrialCost]) -> (Option<f64>, Option<f64>, Option<f64>) {
    if !all_ok || costs.is_empty() {
        return (None, None, None);
    }
    let (m, s) = mean_std(costs.iter().map(|c| c.j));
    let (r, _) = mean_std(costs.iter().map(|c| c.rms_u));
    (Some(m), Some(s), Some(r))
}

/// The mean of `v` when `ok` (and `v` is not empty).
fn mean_if(ok: bool, v: &[f64]) -> Option<f64> {
    (ok && !v.is_empty()).then(|| mean_std(v.iter().copied()).0)
}

/// Table 5's cell of one disturbance: J over its trials (N/A if any failed), the reasons.
fn disturbance_stats(
    name: &str,
    idx: &[usize],
    records: &[TrialRecord],
    class: Option<Family>,
) -> DisturbanceStats {
    let costs: Vec<&TrialCost> = idx
        .iter()
        .filter_map(|&i| records[i].cost.as_ref())
        .collect();
    let failures = idx.len() - costs.len();
    let (j_mean, j_std, rms_u) = moments(failures == 0, &costs);
    // distinct reasons, in the order of their text
    let mut reasons: Vec<(String, TrialFailure)> = idx
        .iter()
        .filter_map(|&i| records[i].failure.clone())
        .map(|f| (f.to_string(), f))
        .collect();
    reasons.sort_by(|a, b| a.0.cmp(&b.0));
    reasons.dedup_by(|a, b| a.0 == b.0);
    let reasons = reasons.into_iter().map(|(_, f)| f).collect();
    let settle: Vec<f64> = costs.iter().map(|c| c.t_settle).collect();
    DisturbanceStats {
        dof_classes: Vec::new(),
        name: name.to_string(),
        j_mean,
        j_std,
        rms_u,
        t_settle: mean_if(failures == 0, &settle),
        failures,
        trials: idx.len(),
        class,
        reasons,
    }
}
