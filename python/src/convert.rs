//! Conversions at the boundary: JSON documents to Python objects, Python dicts to TOML problem
//! text, problems (a path or a dict) to the library's [`ProblemInput`], and the library's
//! errors to Python exceptions (options named by their keywords, [`keyword`]).

use std::path::PathBuf;

use codesign::api::{Error, ProblemInput};
use codesign::options::Field;
use codesign::problem::{Problem, ProblemError as LibProblemError};
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

use crate::{DataError, ProblemError};

/// A JSON document as Python objects: objects become dicts, arrays lists, integers ints and
/// other numbers floats, as `json.loads` reads the command-line tool's output.
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A `codesign.ProblemError` from the library's error: the CLI's one-line message, with the
/// parts as attributes.
pub fn problem_error(py: Python<'_>, e: &LibProblemError) -> PyErr {
    let err = ProblemError::new_err(e.to_string());
    let v = err.value(py);
    let (line, column) = match e.location {
        Some((l, c)) => (Some(l), Some(c)),
        None => (None, None),
    };
    // Setting attributes on a fresh exception instance cannot fail in practice; if it did, the
    // message still says everything.
    let _ = v.setattr("file", &e.file);
    let _ = v.setattr("line", line);
    let _ = v.setattr("column", column);
    let _ = v.setattr("key", e.key.as_deref());
    let _ = v.setattr("message", &e.message);
    err
}

/// A `ProblemError` about a key of a dict problem (a value with no TOML form).
fn dict_error(py: Python<'_>, key: &str, message: String) -> PyErr {
    problem_error(
        py,
        &LibProblemError {
            file: DICT_SOURCE.into(),
            location: None,
            key: Some(key.to_string()),
            message,
        },
    )
}

/// The name a dict problem has in messages.
pub const DICT_SOURCE: &str = "<dict>";

/// `key` extended by a table key or an array index, as the library's messages write paths.
fn child(key: &str, k: &str) -> String {
    if key.is_empty() {
        k.to_string()
    } else {
        format!("{key}.{k}")
    }
}

/// A Python value as a TOML value: dict -> table (string keys), list or tuple -> array, bool,
/// int, float, str; objects with `tolist()` (numpy arrays and scalars) through it.
fn to_toml(py: Python<'_>, obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return match obj.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Err(dict_error(
                py,
                key,
                format!("{obj} does not fit in a TOML integer (64 bits)"),
            )),
        };
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let Ok(name) = k.extract::<String>() else {
                return Err(dict_error(
                    py,
                    key,
                    format!("keys must be strings, not {}", k.get_type().name()?),
                ));
            };
            let path = child(key, &name);
            t.insert(name, to_toml(py, &v, &path)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(to_toml(py, &v?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(a));
    }
    if obj.is_none() {
        return Err(dict_error(
            py,
            key,
            "None has no TOML form: leave the key out for its default".into(),
        ));
    }
    if obj.hasattr("tolist")? {
        return to_toml(py, &obj.call_method0("tolist")?, key);
    }
    Err(dict_error(
        py,
        key,
        format!(
            "a {} has no TOML form (expected a dict, list, str, bool, int or float)",
            obj.get_type().name()?
        ),
    ))
}

/// The TOML text of a dict problem.
pub fn dict_to_toml(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<String> {
    match to_toml(py, d.as_any(), "")? {
        v @ toml::Value::Table(_) => toml::to_string(&v)
            .map_err(|e| dict_error(py, "", format!("cannot be written as TOML: {e}"))),
        _ => Err(crate::internal("a dict did not convert to a table")),
    }
}

/// A problem: a path (str or os.PathLike) to a TOML file, or a dict with the file's structure
/// (its TOML text, relative paths in it resolved against the current directory).
pub fn problem_input(py: Python<'_>, problem: &Bound<'_, PyAny>) -> PyResult<ProblemInput> {
    if let Ok(d) = problem.cast::<PyDict>() {
        let text = dict_to_toml(py, d)?;
        let cwd = std::env::current_dir().map_err(crate::internal)?;
        return Ok(ProblemInput::Text {
            name: DICT_SOURCE.into(),
            text,
            stem: "problem".into(),
            dir: Some(cwd),
        });
    }
    let Ok(path) = problem.extract::<PathBuf>() else {
        return Err(PyTypeError::new_err(format!(
            "problem: expected a path (str or os.PathLike) or a dict, not {}",
            problem.get_type().name()?
        )));
    };
    Ok(ProblemInput::File(path))
}

/// A problem loaded ([`problem_input`], then [`ProblemInput::load`]). Errors are
/// `ProblemError`s with the command-line tool's message; for a dict, the key names the place
/// (no line: the TOML text is generated).
pub fn load_problem(py: Python<'_>, problem: &Bound<'_, PyAny>) -> PyResult<Problem> {
    let input = problem_input(py, problem)?;
    input
        .load()
        .map_err(|e| problem_call_error(py, &input, e.into()))
}

/// The error of a call on `input`: [`library_error`], except that a problem error of a dict
/// has no line and column (its TOML text is generated) where it names a key.
pub fn problem_call_error(py: Python<'_>, input: &ProblemInput, e: Error) -> PyErr {
    match e {
        Error::Problem(p) if matches!(input, ProblemInput::Text { .. }) => {
            problem_error(py, &without_location(p))
        }
        Error::NotSimulated(n) if matches!(input, ProblemInput::Text { .. }) => {
            problem_error(py, &without_location(n.error))
        }
        other => library_error(py, other),
    }
}

/// A problem error of a dict: the key names the place, a line of the generated TOML would not.
fn without_location(mut p: LibProblemError) -> LibProblemError {
    if p.key.is_some() {
        p.location = None;
    }
    p
}

/// A library error as the Python exception for it: `ProblemError` (with its attributes),
/// `DataError` for data, `ValueError` naming the keyword for an option, `OSError` for a
/// failed write, `RuntimeError` for an internal one.
pub fn library_error(py: Python<'_>, e: Error) -> PyErr {
    match e {
        Error::Problem(e) => problem_error(py, &e),
        Error::NotSimulated(e) => problem_error(py, &e.error),
        Error::Library(e) => ProblemError::new_err(e.to_string()),
        Error::Option(e) => PyValueError::new_err(e.render(&keyword)),
        Error::Recorded(_) | Error::Series(_) => DataError::new_err(e.render(&keyword)),
        Error::Io { .. } => PyOSError::new_err(e.to_string()),
        other if other.is_user_input() => PyValueError::new_err(other.render(&keyword)),
        other => crate::internal(other),
    }
}

/// The keyword of an option field: its name, except `class`, which Python calls `cls`.
pub fn keyword(f: Field) -> String {
    match f {
        Field::Class => "cls".into(),
        other => other.name().into(),
    }
}
