//! [`check`]: validate problem files without simulating (`codesign check`), including what
//! would make a run fail before it starts (R not positive definite, an unstabilisable pair, a
//! DoF out of range, an unknown component or parameter, a bad `[fit]` table), and with a
//! `[batch]` table every variant it expands to (as `codesign batch` does before any work).

use std::path::PathBuf;

use super::Error;
use crate::batch::BatchError;
use crate::problem::{self, Problem, ProblemError};

/// Options of [`check`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CheckOptions {
    /// The problem files (default none).
    pub files: Vec<PathBuf>,
}

impl CheckOptions {
    /// Checks the options (nothing to check: an empty list checks nothing).
    pub fn validate(&self) -> Result<(), Error> {
        Ok(())
    }
}

/// What `codesign check` reports of a valid problem (also the Python `codesign.check`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CheckSummary {
    /// The problem's name.
    pub name: String,
    /// The plant's kind (`state_space`, `mechanical`, `cart_pole`, ...).
    pub plant: &'static str,
    /// Number of states.
    pub states: usize,
    /// Number of degrees of freedom.
    pub dofs: usize,
    /// `lqr` or `given-gains`.
    pub controller: &'static str,
    /// Number of disturbances.
    pub disturbances: usize,
    /// Trials over all disturbances.
    pub trials: usize,
    /// Number of studies.
    pub studies: usize,
    /// With `[explore]`: the number of DoFs it explores.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub explore_dofs: Option<usize>,
    /// With `[batch]` (checked from a file): the number of variants, each one validated.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub batch_variants: Option<usize>,
}

impl CheckSummary {
    /// The summary of a loaded (hence valid) problem.
    pub fn of(p: &Problem) -> Self {
        CheckSummary {
            name: p.name.clone(),
            plant: p.plant.kind(),
            states: p.plant.nx(),
            dofs: p.plant.dofs().len(),
            controller: match p.controller.origin {
                crate::control::ControllerOrigin::Lqr(_) => "lqr",
                crate::control::ControllerOrigin::Given => "given-gains",
            },
            disturbances: p.disturbances.len(),
            trials: p.disturbances.iter().map(|d| d.1).sum(),
            studies: p.studies.len(),
            explore_dofs: p.explore.as_ref().map(|e| e.dofs.len()),
            batch_variants: None,
        }
    }

    /// The line `codesign check` prints for file `name`.
    pub fn line(&self, name: &str) -> String {
        let explore = self
            .explore_dofs
            .map(|n| format!("; explore at {n} DoF{}", if n == 1 { "" } else { "s" }))
            .unwrap_or_default();
        let batch = self
            .batch_variants
            .map(|n| format!("; batch of {n} variant{}", if n == 1 { "" } else { "s" }))
            .unwrap_or_default();
        format!(
            "{name}: ok ({} plant, {} states, {} DoFs; {} controller; {} disturbances, {} trials; {} studies{explore}{batch})",
            self.plant,
            self.states,
            self.dofs,
            self.controller,
            self.disturbances,
            self.trials,
            self.studies
        )
    }
}

/// A valid problem: its summary and the component library's warnings (declared classes that
/// contradict the law), which do not make it invalid.
#[derive(Debug, Clone, PartialEq)]
pub struct Checked {
    /// The summary.
    pub summary: CheckSummary,
    /// The library's warnings.
    pub warnings: Vec<String>,
}

/// One file checked.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedFile {
    /// The file.
    pub file: PathBuf,
    /// Valid, or why not.
    pub outcome: Result<Checked, CheckFailure>,
}

/// Why a file is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckFailure {
    /// The problem itself.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// One of the `[batch]` variants (a `vary` key the file does not have, a value of the
    /// wrong kind, a variant that does not load): [`BatchError`]'s message.
    #[error("{0}")]
    Batch(String),
}

impl From<BatchError> for CheckFailure {
    fn from(e: BatchError) -> Self {
        CheckFailure::Batch(e.to_string())
    }
}

/// What [`check`] returns: every file, in the order given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CheckReport {
    /// The files.
    pub files: Vec<CheckedFile>,
}

impl CheckReport {
    /// Whether every file is valid.
    pub fn all_valid(&self) -> bool {
        self.files.iter().all(|f| f.outcome.is_ok())
    }
}

/// What checking a loaded problem finds.
pub fn check_problem(p: &Problem) -> Checked {
    Checked {
        summary: CheckSummary::of(p),
        warnings: p.library.warnings().iter().map(|w| w.to_string()).collect(),
    }
}

/// Loads every file (an invalid one does not stop the others).
pub fn check(options: &CheckOptions) -> Result<CheckReport, Error> {
    options.validate()?;
    let files = options
        .files
        .iter()
        .map(|f| CheckedFile {
            file: f.clone(),
            outcome: check_file(f),
        })
        .collect();
    Ok(CheckReport { files })
}

/// Loads one file and, with a `[batch]` table, expands and validates every variant.
fn check_file(file: &std::path::Path) -> Result<Checked, CheckFailure> {
    let p = problem::load(file)?;
    let mut checked = check_problem(&p);
    if p.batch.is_some() && p.explore.is_none() {
        let jobs = crate::batch::expand_files(&[file.to_path_buf()])?;
        checked.summary.batch_variants = Some(jobs.len());
    }
    Ok(checked)
}
