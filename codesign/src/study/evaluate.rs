//! Evaluating candidate parameter values: every (disturbance, trial) simulated in parallel with
//! common random numbers, the cost J per trial, the trial-averaged portrait of the studied DoF
//! classified per disturbance, and the linearised closed loop's stability.

use std::sync::Arc;

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::cache::SimCache;
use crate::component_law::{AppliedForce, ForceLaw};
use crate::components::Library;
use crate::control::{Controller, ControllerOrigin, design_lqr, spectral_abscissa};
use crate::cost::TrialCost;
use crate::fit::{Classification, Family, FitSettings, Portrait, Window, classify};
use crate::problem::{AdaptationDef, Problem, StudyDef};
use crate::sim::{LoopSpec, Prepared, SimSettings, Trial, TrialStatus, trial_seed};

/// Errors that stop a study before it runs (bad component parameters and the like).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A component name or parameter is wrong.
    #[error("study[{study}]: {message}")]
    Setup {
        /// Study index.
        study: usize,
        /// What is wrong.
        message: String,
    },
}

/// One trial's outcome.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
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
    pub failure: Option<String>,
    /// Failure time (s).
    pub failed_at: Option<f64>,
}

/// Statistics of one disturbance at one candidate.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DisturbanceStats {
    /// Disturbance name.
    pub name: String,
    /// Mean J over its trials (`None` if any failed).
    pub j_mean: Option<f64>,
    /// Standard deviation of J.
    pub j_std: Option<f64>,
    /// Mean RMS u.
    pub rms_u: Option<f64>,
    /// Failed trials.
    pub failures: usize,
    /// Trials.
    pub trials: usize,
    /// Class of the trial-averaged portrait (over completed trials).
    pub class: Option<Family>,
    /// Distinct failure reasons.
    pub reasons: Vec<String>,
}

/// A trial-averaged portrait of the studied DoF.
#[derive(Debug, Clone, PartialEq)]
pub struct AveragedPortrait {
    /// Time.
    pub t: Vec<f64>,
    /// Mean position.
    pub q: Vec<f64>,
    /// Mean velocity.
    pub qdot: Vec<f64>,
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
    /// Full classification of the first disturbance's averaged portrait.
    pub classification: Option<Classification>,
    /// Co-design: mean J with the LQR re-designed at this candidate.
    pub j_codesign: Option<f64>,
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
    component: Option<&'a crate::components::Component>,
    /// Fixed component parameters.
    fixed: Vec<(String, f64)>,
    cache: &'a SimCache,
    /// The last stage to run (classification is skipped before [`Stage::Fit`]).
    pub until: super::Stage,
}

impl<'a> StudyRunner<'a> {
    /// Resolves the study's component against the library and checks its parameters.
    pub fn new(
        problem: &'a Problem,
        index: usize,
        library: &'a Library,
        fit: FitSettings,
        cache: &'a SimCache,
    ) -> Result<Self, StudyError> {
        let study = &problem.studies[index];
        let (component, fixed) = match &study.adaptation {
            AdaptationDef::Matrix(_) => (None, Vec::new()),
            AdaptationDef::Component { name, fixed } => {
                let c = library.get(name).ok_or_else(|| StudyError::Setup {
                    study: index,
                    message: format!(
                        "unknown component {name:?} (known: {})",
                        library
                            .components()
                            .iter()
                            .map(|c| c.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                })?;
                for p in &study.params {
                    if c.param(&p.name).is_none() {
                        return Err(StudyError::Setup {
                            study: index,
                            message: format!(
                                "component {name:?} has no tunable parameter {:?}",
                                p.name
                            ),
                        });
                    }
                }
                (Some(c), fixed.clone())
            }
        };
        let r = StudyRunner {
            problem,
            study,
            index,
            fit,
            component,
            fixed,
            cache,
            until: super::Stage::Report,
        };
        // check that a law builds at the first grid point
        r.law(&r.study.params.iter().map(|p| p.grid[0]).collect::<Vec<_>>())?;
        Ok(r)
    }

    /// The component's force law at parameter values `p`.
    fn law(&self, p: &[f64]) -> Result<Option<ForceLaw>, StudyError> {
        let Some(c) = self.component else {
            return Ok(None);
        };
        let mut values = self.fixed.clone();
        for (d, v) in self.study.params.iter().zip(p) {
            values.push((d.name.clone(), *v));
        }
        c.force_law(&values)
            .map(Some)
            .map_err(|e| StudyError::Setup {
                study: self.index,
                message: e.to_string(),
            })
    }

    /// The adaptation at `p`: matrix delta and applied forces.
    fn adaptation(&self, p: &[f64]) -> (Option<DMatrix<f64>>, Vec<AppliedForce>) {
        match &self.study.adaptation {
            AdaptationDef::Matrix(m) => (Some(m * p[0]), Vec::new()),
            AdaptationDef::Component { .. } => {
                let dof = &self.problem.plant.dofs()[self.study.dof];
                let law = self.law(p).ok().flatten();
                let forces = law
                    .map(|law| {
                        vec![AppliedForce {
                            dof: self.study.dof,
                            position: dof.position,
                            velocity: dof.velocity,
                            law,
                        }]
                    })
                    .unwrap_or_default();
                (None, forces)
            }
        }
    }

    /// Spectral abscissa of the linearised closed loop at `p` with controller `c` (for a
    /// sampled controller, `ln(max |eig(Ad - Bd K)|) / T`).
    pub fn spectral_abscissa(&self, p: &[f64], c: &Controller) -> f64 {
        let (delta, forces) = self.adaptation(p);
        let spec = LoopSpec {
            plant: &self.problem.plant,
            controller: c,
            delta_a: delta.as_ref(),
            forces: &forces,
            limits: &[],
            x_eq: &self.problem.x_eq,
        };
        let (a, b, _, _) = crate::sim::effective_linear(&spec);
        match c.sample_period {
            None => spectral_abscissa(&(&a - &b * &c.k)),
            Some(h) => match solvers::ode::zoh(&a, &b, h) {
                Ok((ad, bd)) => {
                    let m = ad - bd * &c.k;
                    let r = m
                        .complex_eigenvalues()
                        .iter()
                        .map(|e| e.norm())
                        .fold(0.0, f64::max);
                    r.ln() / h
                }
                Err(_) => f64::INFINITY,
            },
        }
    }

    /// The controller at `p`: the fixed one, or (co-design) an LQR re-designed on the adapted
    /// linearisation.
    fn redesigned(&self, p: &[f64]) -> Option<Controller> {
        let ControllerOrigin::Lqr(d) = &self.problem.controller.origin else {
            return None;
        };
        let (delta, forces) = self.adaptation(p);
        let c0 = &self.problem.controller;
        let spec = LoopSpec {
            plant: &self.problem.plant,
            controller: c0,
            delta_a: delta.as_ref(),
            forces: &forces,
            limits: &[],
            x_eq: &self.problem.x_eq,
        };
        let (a, b, _, _) = crate::sim::effective_linear(&spec);
        let design = design_lqr(&a, &b, &d.spec).ok()?;
        Controller::new(
            design.k.clone(),
            c0.x_ref.clone(),
            c0.u_ref.clone(),
            c0.saturation.clone(),
            c0.sample_period,
            ControllerOrigin::Lqr(Box::new(design)),
        )
        .ok()
    }

    fn prepare(&self, p: &[f64], c: &Controller) -> Result<Prepared, String> {
        let (delta, forces) = self.adaptation(p);
        let spec = LoopSpec {
            plant: &self.problem.plant,
            controller: c,
            delta_a: delta.as_ref(),
            forces: &forces,
            limits: &self.problem.limits,
            x_eq: &self.problem.x_eq,
        };
        Prepared::new(&spec, &self.problem.sim).map_err(|e| e.to_string())
    }

    /// All (disturbance, trial) pairs, in a fixed order.
    fn jobs(&self) -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for (d, (_, n)) in self.problem.disturbances.iter().enumerate() {
            for t in 0..*n {
                v.push((d, t));
            }
        }
        v
    }

    /// The content hash of a candidate's simulations: everything they depend on, nothing else
    /// (not the cost, not the fit settings).
    fn sim_key(&self, p: &[f64], c: &Controller) -> String {
        let (delta, forces) = self.adaptation(p);
        let prob = self.problem;
        let dist: Vec<&crate::sim::Disturbance> = prob.disturbances.iter().map(|d| &d.0).collect();
        let counts: Vec<usize> = prob.disturbances.iter().map(|d| d.1).collect();
        crate::cache::debug_hash::<dyn std::fmt::Debug>(&[
            &prob.plant,
            &c.k,
            &c.x_ref,
            &c.u_ref,
            &c.saturation,
            &c.sample_period,
            &delta,
            &forces,
            &prob.limits,
            &prob.sim,
            &dist,
            &counts,
            &prob.noise,
            &prob.seed,
            &prob.x_eq,
        ])
    }

    /// Simulates (or fetches from the cache) every trial of each candidate.
    fn simulate_many(
        &self,
        candidates: &[Vec<f64>],
        c: &Controller,
    ) -> Vec<Result<Arc<Vec<Trial>>, String>> {
        let jobs = self.jobs();
        let keys: Vec<String> = candidates.iter().map(|p| self.sim_key(p, c)).collect();
        let mut out: Vec<Option<Result<Arc<Vec<Trial>>, String>>> =
            keys.iter().map(|k| self.cache.get(k).map(Ok)).collect();
        // candidates to simulate (first occurrence of each key)
        let mut todo: Vec<usize> = Vec::new();
        for (i, k) in keys.iter().enumerate() {
            if out[i].is_none() && !todo.iter().any(|&j| keys[j] == *k) {
                todo.push(i);
            }
        }
        let prepared: Vec<Result<Prepared, String>> = todo
            .par_iter()
            .map(|&i| self.prepare(&candidates[i], c))
            .collect();
        let flat: Vec<(usize, usize, usize)> = (0..todo.len())
            .flat_map(|ti| jobs.iter().map(move |&(d, t)| (ti, d, t)))
            .collect();
        let sims: Vec<Option<Trial>> = flat
            .par_iter()
            .map(|&(ti, d, t)| {
                let prep = prepared[ti].as_ref().ok()?;
                let (dist, _) = &self.problem.disturbances[d];
                Some(prep.run(
                    dist,
                    &self.problem.noise,
                    trial_seed(self.problem.seed, d, t),
                ))
            })
            .collect();
        let per = jobs.len();
        let mut sims = sims.into_iter();
        for (ti, &i) in todo.iter().enumerate() {
            let chunk: Vec<Option<Trial>> = sims.by_ref().take(per).collect();
            let r = match &prepared[ti] {
                Err(e) => Err(e.clone()),
                Ok(_) => Ok(self.cache.put(
                    &keys[i],
                    chunk.into_iter().map(|t| t.expect("prepared")).collect(),
                )),
            };
            out[i] = Some(r);
        }
        for i in 0..out.len() {
            if out[i].is_none() {
                let j = todo
                    .iter()
                    .copied()
                    .find(|&j| keys[j] == keys[i])
                    .expect("simulated");
                out[i] = out[j].clone();
            }
        }
        out.into_iter().map(|o| o.expect("filled")).collect()
    }

    /// Evaluates several candidates, parallel over (candidate, disturbance, trial); the result
    /// does not depend on the thread count.
    pub fn evaluate_many(&self, candidates: &[Vec<f64>], keep_portraits: bool) -> Vec<EvalPoint> {
        let jobs = self.jobs();
        let sims = self.simulate_many(candidates, &self.problem.controller);
        let redesigned: Vec<Option<Controller>> = if self.study.codesign {
            candidates.iter().map(|p| self.redesigned(p)).collect()
        } else {
            vec![None; candidates.len()]
        };
        // a candidate given twice (the baseline is often also a grid value) is summarised once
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
                let (trials, err): (Vec<Option<&Trial>>, Option<&String>) = match &sims[ci] {
                    Ok(v) => (v.iter().map(Some).collect(), None),
                    Err(e) => (vec![None; jobs.len()], Some(e)),
                };
                let mut pt = self.summarise(p, &jobs, &trials, keep_portraits, err);
                if let Some(c) = &redesigned[ci] {
                    pt.j_codesign = self.codesign_j(p, c);
                }
                pt
            })
            .collect();
        first
            .iter()
            .map(|&f| points[unique.iter().position(|&u| u == f).expect("unique")].clone())
            .collect()
    }

    fn codesign_j(&self, p: &[f64], c: &Controller) -> Option<f64> {
        let sims = self.simulate_many(&[p.to_vec()], c).pop()?.ok()?;
        let mut js = Vec::with_capacity(sims.len());
        for tr in sims.iter() {
            if !tr.status.is_ok() {
                return None;
            }
            js.push(self.cost_of(tr).j);
        }
        Some(js.iter().sum::<f64>() / js.len().max(1) as f64)
    }

    fn cost_of(&self, tr: &Trial) -> TrialCost {
        let dof = &self.problem.plant.dofs()[self.study.dof];
        self.problem.cost.evaluate(
            &tr.x,
            &tr.u,
            tr.nx,
            tr.nu,
            self.problem.sim.dt,
            &[dof.position],
        )
    }

    fn summarise(
        &self,
        p: &[f64],
        jobs: &[(usize, usize)],
        trials: &[Option<&Trial>],
        keep_portraits: bool,
        setup_error: Option<&String>,
    ) -> EvalPoint {
        let prob = self.problem;
        let nd = prob.disturbances.len();
        let sim: &SimSettings = &prob.sim;
        let dof = &prob.plant.dofs()[self.study.dof];
        let mut records = Vec::with_capacity(jobs.len());
        for (&(d, t), tr) in jobs.iter().zip(trials) {
            let rec = match tr {
                None => TrialRecord {
                    disturbance: d,
                    trial: t,
                    cost: None,
                    peak_error: vec![],
                    failure: Some(
                        setup_error
                            .cloned()
                            .unwrap_or_else(|| "setup failed".into()),
                    ),
                    failed_at: Some(0.0),
                },
                Some(tr) => {
                    let n = tr.nx;
                    let peak_error = (0..n)
                        .map(|i| {
                            tr.state(i)
                                .map(|v| (v - prob.cost.reference[i]).abs())
                                .fold(0.0, f64::max)
                        })
                        .collect();
                    match &tr.status {
                        TrialStatus::Completed => TrialRecord {
                            disturbance: d,
                            trial: t,
                            cost: Some(self.cost_of(tr)),
                            peak_error,
                            failure: None,
                            failed_at: None,
                        },
                        TrialStatus::Failed { reason, t: tf } => TrialRecord {
                            disturbance: d,
                            trial: t,
                            cost: None,
                            peak_error,
                            failure: Some(reason.to_string()),
                            failed_at: Some(*tf),
                        },
                    }
                }
            };
            records.push(rec);
        }
        // per disturbance
        let mut per_disturbance = Vec::with_capacity(nd);
        let mut portraits = Vec::with_capacity(nd);
        let mut first_classification = None;
        let grid = sim.grid();
        for d in 0..nd {
            let idx: Vec<usize> = (0..jobs.len()).filter(|&i| jobs[i].0 == d).collect();
            let costs: Vec<&TrialCost> = idx
                .iter()
                .filter_map(|&i| records[i].cost.as_ref())
                .collect();
            let failures = idx.len() - costs.len();
            let (j_mean, j_std, rms_u) = if failures == 0 && !costs.is_empty() {
                let (m, s) = mean_std(costs.iter().map(|c| c.j));
                let (r, _) = mean_std(costs.iter().map(|c| c.rms_u));
                (Some(m), Some(s), Some(r))
            } else {
                (None, None, None)
            };
            let mut reasons: Vec<String> = idx
                .iter()
                .filter_map(|&i| records[i].failure.clone())
                .collect();
            reasons.sort();
            reasons.dedup();
            // averaged portrait over completed trials
            let ok: Vec<&Trial> = idx
                .iter()
                .filter_map(|&i| trials[i])
                .filter(|tr| tr.status.is_ok())
                .collect();
            let (class, portrait, classification) = if ok.is_empty() {
                (None, None, None)
            } else {
                let rows = ok[0].rows;
                let mut q = vec![0.0; rows];
                let mut qd = vec![0.0; rows];
                for tr in &ok {
                    for k in 0..rows {
                        q[k] += tr.x[k * tr.nx + dof.position];
                        qd[k] += tr.x[k * tr.nx + dof.velocity];
                    }
                }
                let inv = 1.0 / ok.len() as f64;
                q.iter_mut().for_each(|v| *v *= inv);
                qd.iter_mut().for_each(|v| *v *= inv);
                let t = grid[..rows].to_vec();
                let mut fs = self.fit.clone();
                let dist = &prob.disturbances[d].0;
                if fs.window == Window::Whole && !dist.pulses.is_empty() {
                    // the paper's rule for pulse experiments: from the peak velocity on
                    fs.window = Window::FromPeakVelocity;
                }
                let cl = (self.until >= super::Stage::Fit)
                    .then(|| {
                        classify(
                            &Portrait {
                                t: &t,
                                q: &q,
                                qdot: &qd,
                            },
                            &fs,
                        )
                        .ok()
                    })
                    .flatten();
                let class = cl.as_ref().map(|c| c.best);
                let portrait = AveragedPortrait { t, q, qdot: qd };
                (class, Some(portrait), cl)
            };
            if d == 0 {
                first_classification = classification;
            }
            portraits.push(if keep_portraits { portrait } else { None });
            per_disturbance.push(DisturbanceStats {
                name: prob.disturbances[d].0.name.clone(),
                j_mean,
                j_std,
                rms_u,
                failures,
                trials: idx.len(),
                class,
                reasons,
            });
        }
        let all_costs: Vec<&TrialCost> = records.iter().filter_map(|r| r.cost.as_ref()).collect();
        let all_ok = all_costs.len() == records.len() && !records.is_empty();
        let (j_mean, j_std, rms_u) = if all_ok {
            let (m, s) = mean_std(all_costs.iter().map(|c| c.j));
            let (r, _) = mean_std(all_costs.iter().map(|c| c.rms_u));
            (Some(m), Some(s), Some(r))
        } else {
            (None, None, None)
        };
        let sa = self.spectral_abscissa(p, &prob.controller);
        EvalPoint {
            values: p.to_vec(),
            j_mean,
            j_std,
            rms_u,
            class: per_disturbance.first().and_then(|d| d.class),
            per_disturbance,
            spectral_abscissa: sa,
            feasible: all_ok && sa < super::search::STABILITY_TOL,
            trials: records,
            portraits,
            classification: first_classification,
            j_codesign: None,
        }
    }
}

/// Mean and (population) standard deviation, summed in order.
pub fn mean_std(v: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = v.clone().count().max(1) as f64;
    let m = v.clone().sum::<f64>() / n;
    let s = (v.map(|x| (x - m) * (x - m)).sum::<f64>() / n).sqrt();
    (m, s)
}
