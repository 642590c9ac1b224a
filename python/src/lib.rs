//! `codesign._codesign`: the native module of the Python package `codesign` (built by maturin
//! from `pyproject.toml`). Every function here turns its arguments into the options struct of a
//! `codesign::api` call (keywords are the struct's fields), makes the same call as the
//! command-line tool and returns the result's `--json` document as Python objects; errors name
//! the keywords (`convert::keyword`). The package's `__init__.py` adds thin conveniences
//! (result wrappers, DataFrames, plots) and the documented signatures.
//!
//! - `run`: a problem (file or dict) through the whole method, GIL released,
//!   interruptible with Ctrl-C (through the run's observer), on a local thread pool for `jobs`.
//! - `fit`: one recorded series in memory, as `codesign fit --json`.
//! - `lqr`: `(K, X, E)` as python-control's `control.lqr`.
//! - `components`, `check`, `linearise`.
//!
//! No Rust panic reaches Python: every entry point runs inside `guard`, which turns one into
//! a `RuntimeError` carrying the panic's message.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod convert;
mod fit;
mod lqr;
mod misc;
mod run;

create_exception!(
    codesign,
    ProblemError,
    PyValueError,
    "A problem file (or dict) or component library is invalid. The message is the command-line \
     tool's one line: file, line and column where known, the dotted key, and what was expected. \
     Attributes: file, line, column, key (None where unknown) and message."
);
create_exception!(
    codesign,
    DataError,
    PyValueError,
    "Arrays or data that cannot be fitted: NaN or infinite values, lengths that differ, time \
     going back, too few samples, a constant signal."
);

/// The message of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_string()
    }
}

/// Runs `f`, turning a Rust panic into a `RuntimeError` (a bug: it should never happen).
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => Err(internal(panic_message(payload.as_ref()))),
    }
}

/// A `RuntimeError` for an internal failure.
pub(crate) fn internal(msg: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(format!("codesign internal error: {msg}"))
}

/// Panics inside [`guard`]: lets the tests check that a panic arrives as a `RuntimeError`.
#[pyfunction]
fn _panic_for_tests(message: &str) -> PyResult<()> {
    guard(|| -> PyResult<()> { panic!("{message}") })
}

/// The native module.
#[pymodule]
fn _codesign(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ProblemError", py.get_type::<ProblemError>())?;
    m.add("DataError", py.get_type::<DataError>())?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_function(wrap_pyfunction!(lqr::lqr, m)?)?;
    m.add_function(wrap_pyfunction!(misc::components, m)?)?;
    m.add_function(wrap_pyfunction!(misc::check, m)?)?;
    m.add_function(wrap_pyfunction!(misc::linearise, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    Ok(())
}
