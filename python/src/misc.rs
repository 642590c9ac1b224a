//! `components`, `check` and `linearise`: the library's [`api::components`],
//! [`api::check_problem`] and [`api::linearise`], returned as their `--json` documents.

use std::path::PathBuf;

use codesign::api::{self, ComponentsOptions, LineariseOptions};
use codesign::fit::Family;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{
    json_to_py, keyword, library_error, load_problem, problem_call_error, problem_input,
};
use crate::{guard, internal};

/// A class name for `cls`, as the library parses it.
fn class(cls: Option<&str>) -> PyResult<Option<Family>> {
    cls.map(|c| api::parse_class(c).map_err(|e| PyValueError::new_err(e.render(&keyword))))
        .transpose()
}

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
        let options = ComponentsOptions {
            library,
            class: class(cls)?,
            angular,
        };
        options
            .validate()
            .map_err(|e| PyValueError::new_err(e.render(&keyword)))?;
        let report = api::components(&options).map_err(|e| library_error(py, e))?;
        Ok((json_to_py(py, &report.to_json())?, report.warnings()))
    })
}

/// The plant's linearisation at its operating point, as `codesign linearise --json`:
/// `states`, `inputs`, `a`, `b`, `u0`, `operating_point`.
#[pyfunction]
pub fn linearise<'py>(py: Python<'py>, problem: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let input = problem_input(py, problem)?;
        let options = LineariseOptions {
            problem: input.clone(),
        };
        let report = api::linearise(&options).map_err(|e| problem_call_error(py, &input, e))?;
        let v = serde_json::to_value(&report).map_err(internal)?;
        json_to_py(py, &v)
    })
}

/// Validates a problem (a path or a dict) without simulating, as `codesign check`; returns what
/// it reports (`name`, `plant`, `states`, `dofs`, `controller`, `disturbances`, `trials`,
/// `studies`) or raises `ProblemError`.
#[pyfunction]
pub fn check<'py>(py: Python<'py>, problem: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    guard(|| {
        let p = load_problem(py, problem)?;
        let v = serde_json::to_value(api::check_problem(&p).summary).map_err(internal)?;
        json_to_py(py, &v)
    })
}
