//! A candidate's trials along a task, as the summary judges them: each trial's input effort
//! ([`crate::sim::input_stats`], from the trial as simulated) and its *error view*, the trial
//! with `x(t)` replaced by `x* + (x(t) - x_ref(t))` (`x*` the operating point). Everything the
//! summary forms about a trial — the cost's settling time, the peak errors, the error
//! transients' averaged portraits and their classes — is then about the tracking error
//! `e = x - x_ref(t)`, as eq (6) along a task asks; the quadratic part of J comes from the
//! integrator, which integrates it about `x_ref(t)` ([`crate::sim`]'s tracking loops).
//! `[cost] work_weight` adds `eta_w x` the trial's total positive work to its J.
//!
//! The portraits are formed from the *transient view* instead: the undisturbed task's trial
//! as simulated (its portrait is the motion, `task_class`), and each disturbed trial as
//! `x* + (x(t) - x_task(t))`, its difference from the undisturbed task's trial. That is the
//! error transient the disturbance causes, and it decays as a regulation loop's does even
//! where a component outside the controller's nominal model leaves a steady periodic
//! tracking error (which is in J, but is no transient).

use super::evaluate::TrialRecord;
use super::summarise::TrialsOf;
use crate::problem::Problem;
use crate::sim::{InputStats, Trial, input_stats};
use crate::task::Task;

/// The inputs of the undisturbed task's trial on the output grid.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskSeries {
    /// The output step (s).
    pub dt: f64,
    /// The inputs' names.
    pub names: Vec<String>,
    /// Number of inputs.
    pub nu: usize,
    /// `rows x nu`, row-major.
    pub u: Vec<f64>,
}

/// The error views and input efforts of a candidate's trials along a task.
pub(crate) struct AlongTask {
    view: Vec<Trial>,
    transient: Vec<Trial>,
    stats: Vec<Vec<InputStats>>,
}

impl AlongTask {
    /// For a problem with a task and a candidate whose trials exist; `None` otherwise.
    pub(crate) fn of(prob: &Problem, of: &TrialsOf<'_>) -> Option<AlongTask> {
        let task = prob.task.as_ref()?;
        let trials = of.trials.as_ref().ok()?;
        let dt = prob.sim.dt;
        // the undisturbed task's trial (disturbance 0, one trial)
        let task_trial = of
            .jobs
            .iter()
            .position(|j| j.0 == 0)
            .map(|i| &trials[i])
            .filter(|t| t.status.is_ok());
        Some(AlongTask {
            transient: trials
                .iter()
                .zip(of.jobs)
                .map(|(t, &(d, _))| match task_trial {
                    Some(base) if d > 0 => difference_view(&prob.x_eq, t, base),
                    _ => t.clone(),
                })
                .collect(),
            stats: trials
                .iter()
                .map(|t| input_stats(&prob.plant, t, dt))
                .collect(),
            view: trials
                .iter()
                .map(|t| error_view(task, &prob.x_eq, t, dt))
                .collect(),
        })
    }

    /// The trials' error views, in the jobs of `of`.
    pub(crate) fn view<'a>(&'a self, of: &TrialsOf<'a>) -> TrialsOf<'a> {
        TrialsOf::new(of.controller, of.jobs, Ok(&self.view))
    }

    /// The undisturbed task's trial's inputs over time (the report's torque figure).
    pub(crate) fn task_series(prob: &Problem, of: &TrialsOf<'_>) -> Option<TaskSeries> {
        prob.task.as_ref()?;
        let trials = of.trials.as_ref().ok()?;
        let i = of.jobs.iter().position(|j| j.0 == 0)?;
        let tr = &trials[i];
        tr.status.is_ok().then(|| TaskSeries {
            dt: prob.sim.dt,
            names: prob.plant.input_names(),
            nu: tr.nu,
            u: tr.u[..tr.rows * tr.nu].to_vec(),
        })
    }

    /// The trials' transient views (see the module docs), in the jobs of `of`.
    pub(crate) fn transient<'a>(&'a self, of: &TrialsOf<'a>) -> TrialsOf<'a> {
        TrialsOf::new(of.controller, of.jobs, Ok(&self.transient))
    }

    /// Adds `eta_w x` each trial's total positive work to its J (window and total).
    pub(crate) fn add_work(&self, eta_w: f64, records: &mut [TrialRecord]) {
        if eta_w == 0.0 {
            return;
        }
        for (r, s) in records.iter_mut().zip(&self.stats) {
            if let Some(c) = &mut r.cost {
                let w: f64 = s.iter().filter_map(|i| i.positive_work).sum();
                c.j += eta_w * w;
                c.j_window += eta_w * w;
            }
        }
    }

    /// Each input's effort over the trials (RMS and positive work averaged, the peak the
    /// largest), when every trial completed.
    pub(crate) fn mean_inputs(&self, all_ok: bool) -> Option<Vec<InputStats>> {
        let first = self.stats.first()?;
        if !all_ok {
            return None;
        }
        let n = self.stats.len() as f64;
        Some(
            (0..first.len())
                .map(|j| {
                    let col = || self.stats.iter().map(move |s| &s[j]);
                    InputStats {
                        name: first[j].name.clone(),
                        rms: col().map(|s| s.rms).sum::<f64>() / n,
                        peak: col().map(|s| s.peak).fold(0.0, f64::max),
                        positive_work: first[j]
                            .positive_work
                            .map(|_| col().filter_map(|s| s.positive_work).sum::<f64>() / n),
                    }
                })
                .collect(),
        )
    }
}

/// `x* + (x(t_k) - x_ref(t_k))` on the trial's rows.
fn error_view(task: &Task, x_eq: &[f64], tr: &Trial, dt: f64) -> Trial {
    let n = tr.nx;
    let mut r = vec![0.0; n];
    let mut out = tr.clone();
    for (k, row) in out.x.chunks_exact_mut(n).enumerate() {
        task.state_reference(k as f64 * dt, &mut r);
        for i in 0..n {
            row[i] += x_eq[i] - r[i];
        }
    }
    out
}

/// `x* + (x(t_k) - x_base(t_k))` on the trial's rows (rows past the base's end keep the
/// base's last row).
fn difference_view(x_eq: &[f64], tr: &Trial, base: &Trial) -> Trial {
    let n = tr.nx;
    let mut out = tr.clone();
    let last = base.rows.saturating_sub(1);
    for (k, row) in out.x.chunks_exact_mut(n).take(tr.rows).enumerate() {
        let b = &base.x[k.min(last) * n..(k.min(last) + 1) * n];
        for i in 0..n {
            row[i] += x_eq[i] - b[i];
        }
    }
    out
}
