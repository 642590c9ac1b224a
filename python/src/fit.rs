//! `fit`: one recorded series in memory through the library's [`codesign::api::fit_series`]
//! (the same [`FitOptions`] as `codesign fit`; the keywords are its fields), so the document
//! equals `codesign fit --json` on a file holding the same columns.

use codesign::api::{self, FitOptions, parse_equilibrium, parse_rule};
use codesign::data::{Equilibrium, Series, SeriesNames};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{json_to_py, keyword, library_error};
use crate::{DataError, guard, internal};

/// The source name of arrays in messages and in the document's `input.file`.
const SOURCE: &str = "<arrays>";

/// A float or `"auto"`.
fn equilibrium(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Equilibrium>> {
    let Some(v) = v else { return Ok(None) };
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Some(Equilibrium::Value(x)));
    }
    match v.extract::<String>() {
        Ok(s) => parse_equilibrium(&s)
            .map(Some)
            .map_err(|e| PyValueError::new_err(e.render(&keyword))),
        Err(_) => Err(PyValueError::new_err(
            "equilibrium: expected a number or 'auto'",
        )),
    }
}

/// The series, validated by the library's one constructor ([`Series::new`]).
fn series(
    t: &PyReadonlyArray1<'_, f64>,
    q: &PyReadonlyArray1<'_, f64>,
    qdot: Option<&PyReadonlyArray1<'_, f64>>,
    [time, q_name, qdot_name]: [&str; 3],
    q_unit: Option<String>,
) -> PyResult<Series> {
    let names = SeriesNames {
        time: time.into(),
        q: q_name.into(),
        qdot: Some(qdot_name.into()),
        q_unit,
        qdot_unit: None,
    };
    Series::new(
        t.as_array().to_vec(),
        q.as_array().to_vec(),
        qdot.map(|d| d.as_array().to_vec()),
        names,
    )
    .map_err(|e| DataError::new_err(e.to_string()))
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
        let options = FitOptions {
            degrees,
            radians,
            unwrap,
            equilibrium: self::equilibrium(equilibrium)?,
            from_peak_velocity,
            window_from,
            window_to,
            normalise,
            unstable,
            rule: parse_rule(rule).map_err(|e| PyValueError::new_err(e.render(&keyword)))?,
            sg_half_width,
            ..FitOptions::default()
        };
        options
            .validate()
            .map_err(|e| PyValueError::new_err(e.render(&keyword)))?;
        let s = series(
            &t,
            &q,
            qdot.as_ref(),
            [time_name, q_name, qdot_name],
            q_unit,
        )?;
        let report = py
            .detach(|| api::fit_series(s, SOURCE, &options))
            .map_err(|e| library_error(py, e))?;
        let doc = serde_json::to_value(&report).map_err(internal)?;
        let Some(f) = report.files.into_iter().next() else {
            return Err(internal("a series fit without a file"));
        };
        let c = &f.c.classification;
        let w = &c.window;
        let tp = &f.data.prepared.t;
        let tw = &tp[w.start_index..(w.start_index + w.samples).min(tp.len())];
        let templates = PyDict::new(py);
        for ff in &c.fits {
            let (qh, qdh) = ff.evaluate(tw);
            templates.set_item(
                ff.family.name(),
                (PyArray1::from_vec(py, qh), PyArray1::from_vec(py, qdh)),
            )?;
        }
        let prepared = f.data.prepared;
        PyTuple::new(
            py,
            [
                json_to_py(py, &doc)?,
                PyArray1::from_vec(py, prepared.t).into_any(),
                PyArray1::from_vec(py, prepared.q).into_any(),
                PyArray1::from_vec(py, f.qdot).into_any(),
                templates.into_any(),
            ],
        )
    })
}
