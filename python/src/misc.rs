//! `components` and `check`: the documents of `codesign components --json` and what
//! `codesign check` reports.

use std::path::PathBuf;

use codesign::cli::CliError;
use codesign::cli::check::CheckSummary;
use codesign::cli::components::{library_json, load_library, parse_class, ranking_json};
use codesign::components::Library;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{json_to_py, load_problem};
use crate::{ProblemError, guard, internal};

/// The component library (embedded, extended by `library`), as `codesign components --json`;
/// with `cls`, the components ranked for that portrait class as `--class CLS [--angular]
/// --json`. Returns `(document, warnings)`.
#[pyfunction]
#[pyo3(signature = (cls=None, *, angular=false, library=None))]
pub fn components<'py>(
    py: Python<'py>,
    cls: Option<&str>,
    angular: bool,
    library: Option<PathBuf>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>)> {
    guard(|| {
        if angular && cls.is_none() {
            return Err(PyValueError::new_err("angular: needs cls"));
        }
        let (lib, _) = load_library(library.as_deref()).map_err(|e| match e {
            CliError::Input(m) => ProblemError::new_err(m),
            CliError::Internal(e) => internal(format!("{e:#}")),
        })?;
        let doc = match cls {
            Some(c) => {
                let class =
                    parse_class(c).map_err(|m| PyValueError::new_err(format!("cls: {m}")))?;
                ranking_json(&lib, class, angular)
            }
            None => library_json(&lib),
        };
        Ok((json_to_py(py, &doc)?, warnings(&lib)))
    })
}

fn warnings(lib: &Library) -> Vec<String> {
    lib.warnings().iter().map(|w| w.to_string()).collect()
}

/// The plant's linearisation at its operating point, as `codesign linearise --json`:
/// `states`, `inputs`, `a`, `b`, `u0`, `operating_point`.
#[pyfunction]
pub fn linearise<'py>(py: Python<'py>, problem: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let (p, _) = load_problem(py, problem)?;
        let v = serde_json::to_value(codesign::engine::linearisation(&p)).map_err(internal)?;
        json_to_py(py, &v)
    })
}

/// Validates a problem (a path or a dict) without simulating, as `codesign check`; returns what
/// it reports (`name`, `plant`, `states`, `dofs`, `controller`, `disturbances`, `trials`,
/// `studies`) or raises `ProblemError`.
#[pyfunction]
pub fn check<'py>(py: Python<'py>, problem: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let (p, _) = load_problem(py, problem)?;
        let v = serde_json::to_value(CheckSummary::of(&p)).map_err(internal)?;
        json_to_py(py, &v)
    })
}
