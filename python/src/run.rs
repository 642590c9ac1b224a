//! `run`: the whole method on a problem, as `codesign run --json`.
//!
//! The work runs on its own thread (inside a local rayon pool when `jobs` is given) while the
//! calling thread waits with the GIL released and checks for signals every 50 ms. On Ctrl-C
//! (or any exception a signal handler raises) the call returns at once with that exception,
//! writes no report folder, and tells the worker to stop: it stops after the study it is in
//! (the engine has no finer cancellation point) and its result is discarded.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use codesign::cache::SimCache;
use codesign::engine::run_problem;
use codesign::problem::Problem;
use codesign::report::csv::{sweep_csv, trials_csv};
use codesign::study::{RunResult, Stage, StudyOutput};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;

use crate::convert::{json_to_py, load_problem};
use crate::{guard, internal, panic_message};

/// The unwinding payload that stops a cancelled run between studies.
struct Cancelled;

/// What the worker sends back: the problem (for writing the report) and the run.
type Outcome = (Problem, Result<(RunResult, Vec<StudyOutput>), String>);

/// Runs the problem on a new thread; the receiver gets the outcome.
fn spawn(
    problem: Problem,
    pool: Option<rayon::ThreadPool>,
    cancel: Arc<AtomicBool>,
) -> PyResult<mpsc::Receiver<Outcome>> {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("codesign-run".into())
        .spawn(move || {
            let work = || {
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    let cache = SimCache::new(None);
                    run_problem(&problem, &cache, Stage::Report, |_, _| {
                        if cancel.load(Ordering::Relaxed) {
                            // Not a panic: `resume_unwind` skips the panic hook.
                            std::panic::resume_unwind(Box::new(Cancelled));
                        }
                    })
                }))
            };
            let r = match &pool {
                Some(p) => p.install(work),
                None => work(),
            };
            let r = r.map_err(|payload| {
                if payload.is::<Cancelled>() {
                    "cancelled".to_string()
                } else {
                    panic_message(payload.as_ref())
                }
            });
            // The receiver is gone when the call was interrupted: nothing to report then.
            let _ = tx.send((problem, r));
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
        let pool = match jobs {
            None => None,
            Some(n) if n >= 1 => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n as usize)
                    .build()
                    .map_err(|e| internal(format!("cannot set up {n} threads: {e}")))?,
            ),
            Some(n) => {
                return Err(PyValueError::new_err(format!(
                    "jobs: expected a positive number of threads, not {n}"
                )));
            }
        };
        let (prob, _) = load_problem(py, problem)?;
        prob.check_simulated()
            .map_err(|e| crate::convert::problem_error(py, &e))?;
        let cancel = Arc::new(AtomicBool::new(false));
        let rx = spawn(prob, pool, Arc::clone(&cancel))?;
        let (prob, outcome) = wait(py, rx, &cancel)?;
        let (result, outputs) = outcome.map_err(internal)?;
        if let Some(dir) = &out {
            py.detach(|| codesign::cli::run::write_outputs(dir, &prob, &result, &outputs))
                .map_err(|e| PyOSError::new_err(e.to_string()))?;
        }
        let doc = serde_json::to_value(&result).map_err(internal)?;
        let (sweep, trials) = (sweep_csv(&result), trials_csv(&result, &outputs));
        Ok((json_to_py(py, &doc)?, sweep, trials))
    })
}
