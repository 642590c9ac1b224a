//! Simulating candidates: every (disturbance, trial) pair of a [`TrialSet`] against the loop
//! prepared once per candidate, in parallel, through the content-addressed cache — or, for
//! verification, fresh (no cache), on other seeds or by another integration route.

use std::sync::Arc;

use rayon::prelude::*;
use serde::Serialize;

use super::StudyError;
use super::adapted::Adapted;
use crate::cache::{CacheKey, PROGRAM_VERSION, SimCache};
use crate::control::Controller;
use crate::sim::{Method, Prepared, SimSettings, Trial, trial_seed};
use crate::stage_times::StageClock;

/// Which trials a candidate is judged on: `(disturbance, trial index)` pairs in a fixed order.
/// Trial `t` of disturbance `d` draws its noise from `trial_seed(seed, d, t)` alone (common
/// random numbers: every candidate sees the same noise).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TrialSet {
    /// The pairs.
    pub jobs: Vec<(usize, usize)>,
}

impl TrialSet {
    /// The problem's own trials: indices `0..n_d` of each disturbance.
    pub fn in_sample(a: &Adapted<'_>) -> TrialSet {
        Self::range(a, 0, 1)
    }

    /// `factor * n_d` trials of each disturbance with indices from `n_d` on: seeds the search
    /// never saw (verification out of sample).
    pub fn out_of_sample(a: &Adapted<'_>, factor: usize) -> TrialSet {
        Self::range(a, 1, factor)
    }

    fn range(a: &Adapted<'_>, first: usize, factor: usize) -> TrialSet {
        let mut jobs = Vec::new();
        for (d, (_, n)) in a.problem.disturbances.iter().enumerate() {
            for t in first * n..(first + factor) * n {
                jobs.push((d, t));
            }
        }
        TrialSet { jobs }
    }
}

/// Every input a candidate's trials depend on, in canonical (serialisable) form: the cache key.
#[derive(Serialize)]
struct SimInputs<'a> {
    program: &'a str,
    plant: &'a crate::plant::Plant,
    k: &'a nalgebra::DMatrix<f64>,
    x_ref: &'a [f64],
    u_ref: &'a [f64],
    saturation: &'a Option<Vec<f64>>,
    sample_period: Option<f64>,
    adaptation: &'a super::adapted::Adaptation,
    limits: &'a [crate::sim::StateLimit],
    sim: &'a SimSettings,
    disturbances: Vec<&'a crate::sim::Disturbance>,
    trials: &'a TrialSet,
    noise: &'a crate::sim::NoiseModel,
    seed: u64,
    x_eq: &'a [f64],
    /// The running cost, for a loop that integrates it (nonlinear loops only).
    cost: Option<crate::sim::RunningCost>,
    /// The content hashes of the files the problem read (not their paths: a run from another
    /// folder re-uses the entries).
    inputs: Vec<&'a str>,
}

/// Simulates a study's candidates.
pub struct Simulator<'a> {
    /// The adapted system.
    pub adapted: Adapted<'a>,
    /// The cache.
    pub cache: &'a SimCache,
}

/// One candidate's trials, or why they could not be run.
pub type Simulated = Result<Arc<Vec<Trial>>, StudyError>;

impl<'a> Simulator<'a> {
    /// The content hash of a candidate's simulations: everything they depend on, nothing
    /// else (not the fit settings; the cost's weights and reference only for a nonlinear loop,
    /// which integrates its cost with its state).
    pub fn key(&self, p: &[f64], c: &Controller, set: &TrialSet) -> Result<CacheKey, StudyError> {
        let prob = self.adapted.problem;
        let adaptation = self.adapted.at(p)?;
        let inputs = SimInputs {
            program: PROGRAM_VERSION,
            plant: &prob.plant,
            k: &c.k,
            x_ref: &c.x_ref,
            u_ref: &c.u_ref,
            saturation: &c.saturation,
            sample_period: c.sample_period,
            adaptation: &adaptation,
            limits: &prob.limits,
            sim: &prob.sim,
            disturbances: prob.disturbances.iter().map(|d| &d.0).collect(),
            trials: set,
            noise: &prob.noise,
            seed: prob.seed,
            x_eq: &prob.x_eq,
            cost: self
                .adapted
                .integrates_cost(p, c, &prob.sim)
                .then(|| prob.cost.running()),
            inputs: prob.inputs.iter().map(|f| f.sha256.as_str()).collect(),
        };
        CacheKey::of(&inputs).map_err(|e| StudyError::Cache {
            study: self.adapted.index,
            message: e.to_string(),
        })
    }

    /// Runs the trials of `set` against prepared loops (parallel over candidate and trial).
    fn run(&self, prepared: &[&Prepared], set: &TrialSet) -> Vec<Vec<Trial>> {
        let prob = self.adapted.problem;
        let flat: Vec<(usize, usize, usize)> = (0..prepared.len())
            .flat_map(|ci| set.jobs.iter().map(move |&(d, t)| (ci, d, t)))
            .collect();
        let sims: Vec<Trial> = flat
            .par_iter()
            .map(|&(ci, d, t)| {
                let (dist, _) = &prob.disturbances[d];
                prepared[ci].run(dist, &prob.noise, trial_seed(prob.seed, d, t))
            })
            .collect();
        let per = set.jobs.len();
        let mut it = sims.into_iter();
        (0..prepared.len())
            .map(|_| it.by_ref().take(per).collect())
            .collect()
    }

    /// Simulates (or fetches from the cache) the in-sample trials of each candidate; a
    /// candidate given twice is simulated once.
    pub fn simulate_many(&self, candidates: &[Vec<f64>], c: &Controller) -> Vec<Simulated> {
        let set = TrialSet::in_sample(&self.adapted);
        let keys: Vec<Result<CacheKey, StudyError>> =
            candidates.iter().map(|p| self.key(p, c, &set)).collect();
        // the first candidate with each key (a candidate given twice is looked up once)
        let first: Vec<usize> = (0..keys.len())
            .map(|i| match &keys[i] {
                Ok(k) => (0..i)
                    .find(|&j| keys[j].as_ref().ok() == Some(k))
                    .unwrap_or(i),
                Err(_) => i,
            })
            .collect();
        let mut out: Vec<Option<Simulated>> = keys
            .iter()
            .enumerate()
            .map(|(i, k)| match k {
                _ if first[i] != i => None,
                Ok(k) => self.cache.get(k).map(Ok),
                Err(e) => Some(Err(e.clone())),
            })
            .collect();
        // candidates to simulate: the first occurrence of each key not found
        let todo: Vec<usize> = (0..keys.len())
            .filter(|&i| first[i] == i && out[i].is_none())
            .collect();
        let settings = &self.adapted.problem.sim;
        let clock = self.cache.times();
        let (prepared, runs) = clock.time(StageClock::Simulate, || {
            let prepared: Vec<Result<Prepared, StudyError>> = todo
                .par_iter()
                .map(|&i| self.adapted.prepare(&candidates[i], c, settings))
                .collect();
            let ready: Vec<&Prepared> = prepared.iter().filter_map(|p| p.as_ref().ok()).collect();
            let runs = self.run(&ready, &set);
            (prepared, runs)
        });
        let mut runs = runs.into_iter();
        for (ti, &i) in todo.iter().enumerate() {
            out[i] = Some(match (&prepared[ti], &keys[i]) {
                (Err(e), _) | (_, Err(e)) => Err(e.clone()),
                (Ok(_), Ok(k)) => Ok(self.cache.put(k, runs.next().unwrap_or_default())),
            });
        }
        for i in 0..out.len() {
            if out[i].is_none() {
                out[i] = out[first[i]].clone();
            }
        }
        out.into_iter()
            .map(|o| o.expect("every candidate is filled"))
            .collect()
    }

    /// Simulates the trials of `set` for one candidate afresh, bypassing the cache; with
    /// `method`, by that integration route with tolerances tightened by the given factor.
    pub fn simulate_fresh(
        &self,
        p: &[f64],
        c: &Controller,
        set: &TrialSet,
        method: Option<(Method, f64)>,
    ) -> Result<Vec<Trial>, StudyError> {
        let settings = self.adapted.sim_settings(method);
        let prep = self.adapted.prepare(p, c, &settings)?;
        let trials = self.run(&[&prep], set).pop().unwrap_or_default();
        self.cache.count_resimulated(trials.len());
        Ok(trials)
    }
}
