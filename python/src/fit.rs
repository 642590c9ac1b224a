//! `fit`: one recorded series in memory through `codesign fit`'s code path
//! ([`codesign::cli::fit::fit_series`]), so the document equals `codesign fit --json` on a file
//! holding the same columns.

use std::path::PathBuf;

use codesign::cli::CliError;
use codesign::cli::fit::{FitArgs, check_args, fit_series};
use codesign::data::Series;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::json_to_py;
use crate::{DataError, guard, internal};

/// The command-line flags in messages, as the Python keywords (longest first).
const FLAGS: [(&str, &str); 6] = [
    ("--from-peak-velocity", "from_peak_velocity"),
    ("--sg-half-width", "sg_half_width"),
    ("--equilibrium", "equilibrium"),
    ("--rule", "rule"),
    ("--from", "window_from"),
    ("--to", "window_to"),
];

/// A library message with the flags named as this function's keywords.
fn keywords(msg: &str) -> String {
    let mut s = msg.to_string();
    for (flag, kw) in FLAGS {
        s = s.replace(flag, kw);
    }
    s
}

/// The source name of arrays in messages and in the document's `input.file`.
const SOURCE: &str = "<arrays>";

/// Copies a 1-D array, refusing NaN and infinite values.
fn values(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    let v = a.as_array();
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(DataError::new_err(format!(
            "{name}[{i}] is {x}: every value must be finite"
        )));
    }
    Ok(v.to_vec())
}

/// The series checked as a file's columns are when they are selected.
fn series(
    t: &PyReadonlyArray1<'_, f64>,
    q: &PyReadonlyArray1<'_, f64>,
    qdot: Option<&PyReadonlyArray1<'_, f64>>,
    names: [&str; 3],
    q_unit: Option<String>,
) -> PyResult<Series> {
    let [tn, qn, dn] = names;
    let t = values(tn, t)?;
    let q = values(qn, q)?;
    let qdot = qdot.map(|d| values(dn, d)).transpose()?;
    for (name, n) in [(qn, Some(q.len())), (dn, qdot.as_ref().map(Vec::len))] {
        if let Some(n) = n
            && n != t.len()
        {
            return Err(DataError::new_err(format!(
                "{tn} and {name} differ in length ({} and {n})",
                t.len()
            )));
        }
    }
    if let Some(i) = t.windows(2).position(|w| w[1] < w[0]) {
        return Err(DataError::new_err(format!(
            "{tn}[{}] = {} comes before {tn}[{i}] = {}: time must not go back",
            i + 1,
            t[i + 1],
            t[i]
        )));
    }
    Ok(Series {
        t,
        q,
        qdot_name: qdot.as_ref().map(|_| dn.to_string()),
        qdot,
        time_name: tn.to_string(),
        q_name: qn.to_string(),
        q_unit,
        qdot_unit: None,
    })
}

/// A float or `"auto"`, as `--equilibrium` takes it.
fn equilibrium(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<String>> {
    let Some(v) = v else { return Ok(None) };
    if let Ok(x) = v.extract::<f64>() {
        // Rust's shortest round-trip form: the library parses back the same number.
        return Ok(Some(format!("{x:?}")));
    }
    match v.extract::<String>() {
        Ok(s) => Ok(Some(s)),
        Err(_) => Err(PyValueError::new_err(
            "equilibrium: expected a number or 'auto'",
        )),
    }
}

/// Fits one series `(t, q[, qdot])` as `codesign fit --json` fits a file with these columns.
///
/// Returns `(document, t, q, qdot, templates)`: the document, the prepared series that was
/// fitted (velocity measured or estimated), and `{family: (qhat, qhatdot)}` over the fit
/// window. The names play the part of a file's header (`q_name = "angle_deg"` or `q_unit =
/// "deg"` converts degrees, as a header would).
#[pyfunction]
#[pyo3(signature = (
    t, q, qdot=None, *, from_peak_velocity=false, window_from=None, window_to=None,
    rule="bic", normalise=false, unstable=false, sg_half_width=None, degrees=false,
    radians=false, unwrap=false, equilibrium=None, time_name="t", q_name="q",
    qdot_name="qdot", q_unit=None
))]
#[allow(clippy::too_many_arguments)]
pub fn fit<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray1<'py, f64>,
    qdot: Option<PyReadonlyArray1<'py, f64>>,
    from_peak_velocity: bool,
    window_from: Option<f64>,
    window_to: Option<f64>,
    rule: &str,
    normalise: bool,
    unstable: bool,
    sg_half_width: Option<usize>,
    degrees: bool,
    radians: bool,
    unwrap: bool,
    equilibrium: Option<&Bound<'py, PyAny>>,
    time_name: &str,
    q_name: &str,
    qdot_name: &str,
    q_unit: Option<String>,
) -> PyResult<Bound<'py, PyTuple>> {
    guard(|| {
        if degrees && radians {
            return Err(PyValueError::new_err(
                "degrees and radians cannot both be set",
            ));
        }
        if from_peak_velocity && window_from.is_some() {
            return Err(PyValueError::new_err(
                "from_peak_velocity and window_from cannot both be set",
            ));
        }
        let args = FitArgs {
            data: vec![PathBuf::from(SOURCE)],
            average: false,
            time: None,
            q: None,
            qdot: None,
            topic: None,
            joint: None,
            degrees,
            radians,
            unwrap,
            equilibrium: self::equilibrium(equilibrium)?,
            from_peak_velocity,
            from: window_from,
            to: window_to,
            normalise,
            unstable,
            rule: rule.to_string(),
            sg_half_width,
            json: true,
        };
        check_args(&args).map_err(|e| PyValueError::new_err(keywords(&e.to_string())))?;
        let s = series(
            &t,
            &q,
            qdot.as_ref(),
            [time_name, q_name, qdot_name],
            q_unit,
        )?;
        let f = py
            .detach(|| fit_series(&args, SOURCE, s))
            .map_err(|e| match e {
                CliError::Input(m) => DataError::new_err(keywords(&m)),
                CliError::Internal(e) => internal(format!("{e:#}")),
            })?;
        let c = &f.classification.classification;
        let w = &c.window;
        let tw = &f.t[w.start_index..(w.start_index + w.samples).min(f.t.len())];
        let templates = PyDict::new(py);
        for ff in &c.fits {
            let (qh, qdh) = ff.evaluate(tw);
            templates.set_item(
                ff.family.name(),
                (PyArray1::from_vec(py, qh), PyArray1::from_vec(py, qdh)),
            )?;
        }
        PyTuple::new(
            py,
            [
                json_to_py(py, &f.json)?,
                PyArray1::from_vec(py, f.t).into_any(),
                PyArray1::from_vec(py, f.q).into_any(),
                PyArray1::from_vec(py, f.qdot).into_any(),
                templates.into_any(),
            ],
        )
    })
}
