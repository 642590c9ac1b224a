//! `run`: the whole method on a problem through the library's [`api::run`], as `codesign run
//! --json`.
//!
//! The work runs on its own thread while the calling thread waits with the GIL released and
//! checks for signals every 50 ms. On Ctrl-C (or any exception a signal handler raises) the
//! call returns at once with that exception and tells the worker to stop through its
//! observer: the run stops after the study it is in (the engine has no finer cancellation
//! point), writes no report folder, and its result is discarded.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use codesign::api::{self, Observer, ReportDir, RunOptions, RunOutput};
use codesign::report::csv::{sweep_csv, trials_csv};
use pyo3::prelude::*;

use crate::convert::{json_to_py, problem_call_error, problem_input};
use crate::{guard, internal, panic_message};

/// Stops the run when the caller was interrupted.
struct Interrupt(Arc<AtomicBool>);

impl Observer for Interrupt {
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// What the worker sends back: the run, or the panic's message.
type Outcome = Result<Result<RunOutput, api::Error>, String>;

/// Runs the problem on a new thread; the receiver gets the outcome.
fn spawn(options: RunOptions, cancel: Arc<AtomicBool>) -> PyResult<mpsc::Receiver<Outcome>> {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("codesign-run".into())
        .spawn(move || {
            let observer = Interrupt(cancel);
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                api::run(&options, &observer)
            }))
            .map_err(|payload| panic_message(payload.as_ref()));
            // The receiver is gone when the call was interrupted: nothing to report then.
            let _ = tx.send(r);
        })
        .map_err(|e| internal(format!("cannot start the worker thread: {e}")))?;
    Ok(rx)
}

/// Waits for the worker with the GIL released, checking for signals between waits.
fn wait(py: Python<'_>, rx: mpsc::Receiver<Outcome>, cancel: &AtomicBool) -> PyResult<Outcome> {
    let mut rx = rx;
    loop {
        // The receiver is not `Sync`: it moves into the GIL-free closure and back.
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(Duration::from_millis(50));
            (rx, got)
        });
        rx = back;
        match got {
            Ok(outcome) => return Ok(outcome),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(internal("the worker thread ended without a result"));
            }
        }
    }
}

/// Runs a problem (a path or a dict with the TOML file's structure) through the whole method.
///
/// Returns `(document, sweep_csv, trials_csv)`: the document equal to `codesign run --json`
/// (`timing` aside), and the text of the report's `sweep.csv` and `trials.csv`. With `out`, also
/// writes the report folder there as `codesign run --out` does. `jobs` threads (a local pool;
/// default: all cores); results do not depend on it.
#[pyfunction]
#[pyo3(signature = (problem, *, jobs=None, out=None))]
pub fn run<'py>(
    py: Python<'py>,
    problem: &Bound<'py, PyAny>,
    jobs: Option<i64>,
    out: Option<PathBuf>,
) -> PyResult<(Bound<'py, PyAny>, String, String)> {
    guard(|| {
        let input = problem_input(py, problem)?;
        let options = RunOptions {
            problem: input.clone(),
            // A negative count is no count of threads: the options' check refuses it as 0.
            jobs: jobs.map(|n| usize::try_from(n).unwrap_or(0)),
            report: out.map_or(ReportDir::None, ReportDir::At),
            ..RunOptions::default()
        };
        options
            .validate()
            .map_err(|e| problem_call_error(py, &input, e))?;
        let cancel = Arc::new(AtomicBool::new(false));
        let rx = spawn(options, Arc::clone(&cancel))?;
        let out = wait(py, rx, &cancel)?
            .map_err(internal)?
            .map_err(|e| problem_call_error(py, &input, e))?;
        let doc = serde_json::to_value(&out.result).map_err(internal)?;
        let (sweep, trials) = (
            sweep_csv(&out.result),
            trials_csv(&out.result, &out.outputs),
        );
        Ok((json_to_py(py, &doc)?, sweep, trials))
    })
}
