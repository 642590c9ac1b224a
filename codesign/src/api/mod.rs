//! The library's commands: one call per command of the `codesign` tool, with a typed options
//! struct in and a typed result out. The command-line tool and the Python package are two
//! skins over these calls: each turns its arguments into the same options struct and renders
//! the same result (the `--json` document is the result's serde serialisation).
//!
//! | call | options | result | tool |
//! |---|---|---|---|
//! | [`run()`] | [`RunOptions`] | [`RunOutput`] | `codesign run` |
//! | [`fit()`], [`fit_series`] | [`FitOptions`] | [`FitReport`] | `codesign fit` |
//! | [`lqr()`] | [`LqrOptions`] | [`LqrReport`] | `codesign lqr` |
//! | [`linearise()`] | [`LineariseOptions`] | [`LineariseReport`] | `codesign linearise` |
//! | [`components()`] | [`ComponentsOptions`] | [`ComponentsReport`] | `codesign components` |
//! | [`check()`], [`check_problem`] | [`CheckOptions`] | [`CheckReport`] | `codesign check` |
//! | [`init()`] | [`InitOptions`] | the path written | `codesign init` |
//! | [`batch()`] | [`BatchOptions`] | [`BatchReport`] | `codesign batch` |
//! | [`merge()`] | [`MergeOptions`] | [`MergeReport`] | `codesign merge` |
//! | [`missing()`] | [`MissingOptions`] | [`MissingReport`] | `codesign missing` |
//! | [`slurm_script`] | [`SlurmOptions`] | the script | `codesign slurm-script` |
//!
//! Every options struct has documented defaults ([`Default`]) and a `validate()` that each call
//! runs before any work. Errors are [`Error`]s: [`Error::is_user_input`] tells what the user
//! can fix (a file, line, key or option named in the message) from an internal failure, and
//! [`Error::render`] spells the options a message names the way a skin spells them
//! ([`crate::options`]). Long calls report progress to an [`Observer`] and stop when it asks.
//!
//! ```
//! use codesign::api::{self, LqrOptions, ProblemInput};
//!
//! let text = r#"
//! name = "double integrator"
//! [plant]
//! kind = "state_space"
//! a = [[0.0, 1.0], [0.0, 0.0]]
//! b = [[0.0], [1.0]]
//! [controller]
//! kind = "lqr"
//! q = [[1.0, 0.0], [0.0, 1.0]]
//! r = [[1.0]]
//! "#;
//! let options = LqrOptions {
//!     problem: ProblemInput::text("<example>", text),
//! };
//! let report = api::lqr(&options).unwrap();
//! // K = [1, sqrt(3)] for the double integrator with Q = I, R = 1.
//! assert!((report.design.k[(0, 1)] - 3f64.sqrt()).abs() < 1e-9);
//! ```

use std::path::{Path, PathBuf};

mod batch;
mod check;
mod components;
mod fit;
mod fit_render;
mod init;
mod linearise;
mod lqr;
mod run;

pub use crate::batch::slurm::{SlurmOptions, slurm_script};
pub use crate::options::{Field, OptionError};
pub use crate::progress::{Observer, Silent, Unit};
pub use batch::{
    BatchOptions, BatchReport, BatchWritten, MergeOptions, MergeReport, MissingOptions,
    MissingReport, Phase, batch, merge, missing,
};
pub use check::{
    CheckFailure, CheckOptions, CheckReport, CheckSummary, Checked, CheckedFile, check,
    check_problem,
};
pub use components::{
    ComponentsOptions, ComponentsReport, Ranking, components, load_library, parse_class,
};
pub use fit::{AverageFit, FitOptions, FitReport, fit, fit_series, parse_equilibrium, parse_rule};
pub use init::{InitOptions, init};
pub use linearise::{LineariseOptions, LineariseReport, linearise};
pub use lqr::{LqrOptions, LqrReport, lqr};
pub use run::{ReportDir, RunOptions, RunOutput, run};

use crate::batch::{BatchError, ShardError};
use crate::components::ComponentError;
use crate::options::Names;
use crate::problem::{self, DEFAULT_PROBLEM, Problem, ProblemError, Source};
use crate::recorded::RecordedError;

/// Why a call failed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem file (or text) that cannot be loaded: file, line, column, key.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// A valid problem asking for what a run cannot simulate yet (a `[task]`, a PID's
    /// integral, computed torque): `check` accepts it, `run` and `batch` refuse it.
    #[error(transparent)]
    NotSimulated(#[from] problem::NotSimulated),
    /// An option with a value that cannot be used.
    #[error(transparent)]
    Option(#[from] OptionError),
    /// A recording that cannot be read or classified.
    #[error(transparent)]
    Recorded(#[from] RecordedError),
    /// Arrays that do not make a series.
    #[error(transparent)]
    Series(#[from] crate::data::SeriesError),
    /// A component library file that cannot be loaded.
    #[error(transparent)]
    Library(#[from] ComponentError),
    /// A shard that cannot be named.
    #[error(transparent)]
    Shard(#[from] ShardError),
    /// A batch, merge or shard listing that failed ([`BatchError::Input`]: the user's input).
    #[error(transparent)]
    Batch(#[from] BatchError),
    /// Other input the user can fix (a path that is not what it should be).
    #[error("{0}")]
    Input(String),
    /// Writing an output failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What failed.
        #[source]
        source: std::io::Error,
    },
    /// The observer asked the call to stop.
    #[error("cancelled")]
    Cancelled,
    /// A failure that is not the user's (it should not happen).
    #[error("{0}")]
    Internal(String),
}

impl Error {
    /// Whether the user can fix it (bad files, arguments, data): the tool exits with code 2,
    /// otherwise 1.
    pub fn is_user_input(&self) -> bool {
        match self {
            Error::Problem(_)
            | Error::NotSimulated(_)
            | Error::Option(_)
            | Error::Recorded(_)
            | Error::Series(_)
            | Error::Library(_)
            | Error::Shard(_)
            | Error::Input(_)
            | Error::Batch(BatchError::Input(_)) => true,
            Error::Batch(_) | Error::Io { .. } | Error::Cancelled | Error::Internal(_) => false,
        }
    }

    /// The message with the options it names spelled by `names` (the [`std::fmt::Display`]
    /// form spells them as [`Field::name`]).
    pub fn render(&self, names: Names<'_>) -> String {
        match self {
            Error::Option(e) => e.render(names),
            Error::Recorded(e) => e.render(names),
            other => other.to_string(),
        }
    }

    /// An I/O error at `path`.
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

impl From<crate::progress::Cancelled> for Error {
    fn from(_: crate::progress::Cancelled) -> Self {
        Error::Cancelled
    }
}

impl From<crate::report::WriteError> for Error {
    fn from(e: crate::report::WriteError) -> Self {
        Error::Io {
            path: e.dir,
            source: e.source,
        }
    }
}

/// The name the embedded paper simulation study has in messages.
pub const EMBEDDED_NAME: &str = "<embedded paper-simulation.toml>";

/// Where a command's problem comes from.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum ProblemInput {
    /// The embedded paper simulation study (`problems/paper-simulation.toml`).
    #[default]
    Embedded,
    /// A TOML file; relative paths in it resolve against its folder.
    File(PathBuf),
    /// TOML text.
    Text {
        /// The name messages give it (a file name, `<dict>`).
        name: String,
        /// The text.
        text: String,
        /// The problem's name when the text has no `name` key.
        stem: String,
        /// The folder relative paths in it resolve against (`None`: the current folder).
        dir: Option<PathBuf>,
    },
}

impl ProblemInput {
    /// TOML text named `name` in messages, its relative paths resolved against the current
    /// folder, called `problem` where it has no `name`.
    pub fn text(name: impl Into<String>, text: impl Into<String>) -> Self {
        ProblemInput::Text {
            name: name.into(),
            text: text.into(),
            stem: "problem".into(),
            dir: None,
        }
    }

    /// The name messages give the problem's source.
    pub fn source_name(&self) -> String {
        match self {
            ProblemInput::Embedded => EMBEDDED_NAME.into(),
            ProblemInput::File(p) => p.display().to_string(),
            ProblemInput::Text { name, .. } => name.clone(),
        }
    }

    /// Reads and validates the problem ([`Problem::from_source`]).
    pub fn load(&self) -> Result<Problem, ProblemError> {
        match self {
            ProblemInput::Embedded => {
                let src = Source {
                    name: EMBEDDED_NAME,
                    text: DEFAULT_PROBLEM,
                };
                Problem::from_source(&src, "paper-simulation", None)
            }
            ProblemInput::File(p) => problem::load(p),
            ProblemInput::Text {
                name,
                text,
                stem,
                dir,
            } => {
                let src = Source { name, text };
                Problem::from_source(&src, stem, dir.as_deref())
            }
        }
    }
}

/// Checks a thread count: `None` (all cores) or a positive number.
pub(crate) fn validate_jobs(jobs: Option<usize>) -> Result<(), OptionError> {
    match jobs {
        Some(0) => {
            Err(OptionError::at(Field::Jobs).text(": expected a positive number of threads"))
        }
        _ => Ok(()),
    }
}

/// Runs `f` on `jobs` worker threads (a pool local to the call), or on the global pool (all
/// cores, or `RAYON_NUM_THREADS`) without a count. Results do not depend on it.
pub(crate) fn with_jobs<T: Send>(
    jobs: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, Error> {
    validate_jobs(jobs)?;
    match jobs {
        None => Ok(f()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| Error::Internal(format!("cannot set up {n} threads: {e}")))?;
            Ok(pool.install(f))
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;

    /// Counts the studies reported and cancels after the first.
    #[derive(Default)]
    struct CancelAfterOne {
        started: AtomicUsize,
        done: AtomicUsize,
        finished: AtomicUsize,
    }

    impl Observer for CancelAfterOne {
        fn start(&self, unit: Unit, total: usize, done: usize) {
            assert_eq!((unit, done), (Unit::Studies, 0));
            self.started.store(total, Ordering::Relaxed);
        }
        fn advance(&self, done: usize) {
            self.done.store(done, Ordering::Relaxed);
        }
        fn finish(&self) {
            self.finished.fetch_add(1, Ordering::Relaxed);
        }
        fn cancelled(&self) -> bool {
            self.done.load(Ordering::Relaxed) >= 1
        }
    }

    fn starter(dir: &Path) -> RunOptions {
        RunOptions {
            problem: ProblemInput::text("<starter>", crate::problem::STARTER),
            jobs: Some(1),
            report: ReportDir::At(dir.to_path_buf()),
            ..RunOptions::default()
        }
    }

    #[test]
    fn a_run_reports_progress_writes_its_report_and_stops_when_asked() {
        let dir = std::env::temp_dir().join(format!("codesign-api-run-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = run(&starter(&dir), &Silent).unwrap();
        assert_eq!(out.report_dir.as_deref(), Some(dir.as_path()));
        assert!(dir.join("result.json").is_file() && dir.join("report.md").is_file());
        assert_eq!(out.result.studies.len(), 1);
        let _ = std::fs::remove_dir_all(&dir);

        let o = CancelAfterOne::default();
        let e = run(&starter(&dir), &o).map(|_| ()).unwrap_err();
        assert!(matches!(e, Error::Cancelled) && !e.is_user_input(), "{e}");
        assert_eq!(o.started.load(Ordering::Relaxed), 1);
        assert_eq!(o.finished.load(Ordering::Relaxed), 1);
        assert!(!dir.exists(), "a cancelled run writes no report");
    }

    #[test]
    fn inputs_load_and_errors_say_whose_they_are() {
        assert_eq!(
            ProblemInput::Embedded.load().unwrap().name,
            "paper-simulation"
        );
        assert_eq!(ProblemInput::Embedded.source_name(), EMBEDDED_NAME);
        let e = ProblemInput::text("<t>", "name = 1\n").load().unwrap_err();
        assert_eq!(e.file, "<t>");
        let e = Error::from(e);
        assert!(e.is_user_input());
        let e = run(
            &RunOptions {
                jobs: Some(0),
                ..RunOptions::default()
            },
            &Silent,
        )
        .map(|_| ())
        .unwrap_err();
        assert!(e.is_user_input());
        assert_eq!(e.to_string(), "jobs: expected a positive number of threads");
        let dashed = |f: Field| format!("--{f}");
        assert_eq!(
            e.render(&dashed),
            "--jobs: expected a positive number of threads"
        );
        let e = Error::io(Path::new("out"), std::io::Error::other("disk full"));
        assert!(!e.is_user_input());
        assert_eq!(e.to_string(), "out: disk full");
    }

    #[test]
    fn a_gains_controller_has_no_lqr_to_show() {
        let text = crate::problem::STARTER.replace(
            "kind = \"lqr\"                  # or \"gains\" with k = [...]\nq = [10.0, 1.0]               # state weight (a flat list is the diagonal)\nr = [[0.5]]                   # input weight",
            "kind = \"gains\"\nk = [[10.0, 2.0]]",
        );
        assert!(text.contains("gains"), "the starter changed: {text}");
        let e = lqr(&LqrOptions {
            problem: ProblemInput::text("<gains>", text),
        })
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "<gains>: controller.kind: is \"gains\": there is no LQR to design (use kind = \"lqr\" with q and r)"
        );
    }
}
