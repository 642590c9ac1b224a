//! Running a problem: the stages (simulate -> portrait -> fit -> classify -> suggest -> optimise
//! -> verify -> report) for every study, with the result document.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::cache::SimCache;
use crate::components::{ComponentError, Library};
use crate::control::ControllerOrigin;
use crate::fit::FitSettings;
use crate::problem::Problem;
use crate::study::result::ControllerSummary;
use crate::study::{RunResult, StudyOutput, StudyRunner, run_study};

/// Errors setting a run up (bad component library, bad `[fit]` table, bad study component).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The component library file is invalid.
    #[error("{0}")]
    Library(String),
    /// The `[fit]` table is invalid.
    #[error("{file}: fit: {message}")]
    Fit {
        /// File.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A study cannot be set up.
    #[error("{file}: {message}")]
    Study {
        /// File.
        file: String,
        /// What is wrong.
        message: String,
    },
}

/// The library for a problem: the embedded one, extended by the problem's file if any.
pub fn library_for(problem: &Problem) -> Result<Library, RunError> {
    let mut lib = Library::embedded();
    if let Some(path) = &problem.components {
        let text = std::fs::read_to_string(path).map_err(|e| {
            RunError::Library(format!(
                "{}: cannot read the component library: {e}",
                path.display()
            ))
        })?;
        let extra = Library::from_toml(&path.display().to_string(), &text)
            .map_err(|e: ComponentError| RunError::Library(e.to_string()))?;
        lib.extend(extra);
    }
    Ok(lib)
}

/// The problem's fit settings (`[fit]`), validated.
pub fn fit_settings(problem: &Problem, file: &str) -> Result<FitSettings, RunError> {
    let s: FitSettings = match &problem.fit {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| RunError::Fit {
                file: file.into(),
                message: e.message().to_string(),
            })?,
        None => FitSettings::default(),
    };
    s.validate().map_err(|e| RunError::Fit {
        file: file.into(),
        message: e.to_string(),
    })?;
    Ok(s)
}

/// Checks everything a run needs before it starts (library, fit settings, each study's
/// component and parameters).
pub fn preflight(problem: &Problem, file: &str) -> Result<(Library, FitSettings), RunError> {
    let lib = library_for(problem)?;
    let fit = fit_settings(problem, file)?;
    let cache = SimCache::new(None);
    for i in 0..problem.studies.len() {
        StudyRunner::new(problem, i, &lib, fit.clone(), &cache).map_err(|e| RunError::Study {
            file: file.into(),
            message: e.to_string(),
        })?;
    }
    Ok((lib, fit))
}

/// The controller as reported.
pub fn controller_summary(problem: &Problem) -> ControllerSummary {
    let c = &problem.controller;
    let lin = problem
        .plant
        .linearise(&problem.x_eq, &vec![0.0; problem.plant.nu()]);
    let ev = c.closed_loop_eigenvalues(&lin.a, &lin.b);
    ControllerSummary {
        kind: match &c.origin {
            ControllerOrigin::Lqr(_) => "lqr".into(),
            ControllerOrigin::Given => "given".into(),
        },
        gain: (0..c.k.nrows())
            .map(|i| (0..c.k.ncols()).map(|j| c.k[(i, j)]).collect())
            .collect(),
        closed_loop_eigenvalues: ev.iter().map(|e| [e.re, e.im]).collect(),
        residual_rel: match &c.origin {
            ControllerOrigin::Lqr(d) => Some(d.residual_rel),
            ControllerOrigin::Given => None,
        },
    }
}

/// Runs every study of a problem; `progress` is called after each study with (done, total).
pub fn run_problem(
    problem: &Problem,
    file: &str,
    cache: &SimCache,
    until: crate::study::Stage,
    mut progress: impl FnMut(usize, usize),
) -> Result<(RunResult, Vec<StudyOutput>), RunError> {
    let t0 = Instant::now();
    let (lib, fit) = preflight(problem, file)?;
    let mut outputs = Vec::with_capacity(problem.studies.len());
    let mut timing = BTreeMap::new();
    for i in 0..problem.studies.len() {
        let ts = Instant::now();
        let mut runner = StudyRunner::new(problem, i, &lib, fit.clone(), cache).map_err(|e| {
            RunError::Study {
                file: file.into(),
                message: e.to_string(),
            }
        })?;
        runner.until = until;
        outputs.push(run_study(&runner, &lib));
        timing.insert(format!("study_{i}_s"), ts.elapsed().as_secs_f64());
        progress(i + 1, problem.studies.len());
    }
    timing.insert("total_s".into(), t0.elapsed().as_secs_f64());
    timing.insert("trials_simulated".into(), cache.simulated() as f64);
    timing.insert("trials_reused".into(), cache.reused() as f64);
    let result = RunResult {
        problem: problem.name.clone(),
        controller: controller_summary(problem),
        studies: outputs.iter().map(|o| o.result.clone()).collect(),
        timing: Some(timing),
    };
    Ok((result, outputs))
}
