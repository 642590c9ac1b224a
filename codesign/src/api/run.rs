//! [`run`]: the whole method on a problem (`codesign run`, the Python `codesign.run`).

use std::path::PathBuf;

use super::{Error, ProblemInput, validate_jobs, with_jobs};
use crate::cache::SimCache;
use crate::options::{Field, OptionError};
use crate::problem::Problem;
use crate::progress::Observer;
use crate::study::{RunResult, Stage, StudyOutput};

/// Where a run writes its report folder.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum ReportDir {
    /// Nowhere.
    None,
    /// `out/` and the problem's name as a safe folder name ([`crate::slug::slug`]: ASCII
    /// letters, digits, `-`, `_` and `.` kept, others and leading dots replaced by `_`).
    #[default]
    Default,
    /// This folder.
    At(PathBuf),
}

/// Options of [`run`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunOptions {
    /// The problem (default: the embedded paper simulation study).
    pub problem: ProblemInput,
    /// Worker threads (default `None`: all cores). Results do not depend on it.
    pub jobs: Option<usize>,
    /// Where to write the report folder (default [`ReportDir::Default`]); it is written only
    /// when the run goes to [`Stage::Report`].
    pub report: ReportDir,
    /// Keep simulations in this folder across runs (content-hash keyed; default none): a rerun
    /// that changes only the cost or fit settings re-uses them. The folder is created if needed
    /// and checked before any work ([`SimCache::open`]).
    pub cache: Option<PathBuf>,
    /// Stop after this stage (default [`Stage::Report`]); before it no files are written.
    pub until: Stage,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            problem: ProblemInput::Embedded,
            jobs: None,
            report: ReportDir::Default,
            cache: None,
            until: Stage::Report,
        }
    }
}

impl RunOptions {
    /// Checks the options before any work (a positive thread count).
    pub fn validate(&self) -> Result<(), Error> {
        validate_jobs(self.jobs)?;
        Ok(())
    }
}

/// What [`run`] returns.
pub struct RunOutput {
    /// The problem as loaded.
    pub problem: Problem,
    /// The result document (`codesign run --json` prints its serialisation).
    pub result: RunResult,
    /// Every study's full evaluation (for the report's figures and `trials.csv`): the
    /// studies', then the designs' ([`crate::engine::run_problem`]).
    pub outputs: Vec<StudyOutput>,
    /// The report folder written, if any.
    pub report_dir: Option<PathBuf>,
    /// Simulation records that could not be written to the cache folder (each costs a
    /// re-simulation in a later run; also `timing.cache_write_failures`).
    pub cache_write_failures: usize,
}

/// Runs the whole method on a problem: loads it, runs every study (and the exploration),
/// then writes the report folder ([`crate::report::write_outputs`]) as `options.report`
/// says. The observer hears of each study and can stop the run between studies
/// ([`Error::Cancelled`]; no report is written then).
pub fn run(options: &RunOptions, observer: &dyn Observer) -> Result<RunOutput, Error> {
    options.validate()?;
    let cache = match &options.cache {
        Some(dir) => SimCache::open(dir.clone())
            .map_err(|e| OptionError::at(Field::Cache).text(format!(": {e}")))?,
        None => SimCache::new(None),
    };
    let problem = options.problem.load()?;
    // what `check` accepts but trials cannot follow yet (a task, a PID's integral, computed
    // torque) is refused (`Error::NotSimulated`), not silently run as something else
    problem.check_simulated()?;
    let run = with_jobs(options.jobs, || {
        crate::engine::run_problem(&problem, &cache, options.until, observer)
    })?;
    observer.finish();
    let (mut result, outputs) = run?;
    let dir = match (&options.report, options.until) {
        (_, until) if until != Stage::Report => None,
        (ReportDir::None, _) => None,
        (ReportDir::Default, _) => {
            Some(PathBuf::from("out").join(crate::slug::slug(&problem.name)))
        }
        (ReportDir::At(d), _) => Some(d.clone()),
    };
    if let Some(d) = &dir {
        if observer.cancelled() {
            return Err(Error::Cancelled);
        }
        crate::report::write_outputs(d, &problem, &mut result, &outputs)?;
    }
    Ok(RunOutput {
        problem,
        result,
        outputs,
        report_dir: dir,
        cache_write_failures: cache.write_failures(),
    })
}
