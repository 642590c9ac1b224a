//! `lqr`: the continuous LQR design of the library ([`codesign::control::design_lqr`], the
//! Riccati solver of `solvers::riccati`), returned in python-control's order and conventions.

use codesign::control::{ControllerError, LqrSpec, design_lqr};
use nalgebra::DMatrix;
use num_complex::Complex64;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use solvers::riccati::RiccatiError;

use crate::{DataError, guard};

fn matrix(a: &PyReadonlyArray2<'_, f64>) -> DMatrix<f64> {
    let v = a.as_array();
    DMatrix::from_fn(v.nrows(), v.ncols(), |i, j| v[[i, j]])
}

fn array<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// The linear-quadratic regulator of `xdot = A x + B u` minimising
/// `integral x' Q x + u' R u dt`: `(K, X, E)` with `u = -K x`, `X` the stabilising solution of
/// the continuous algebraic Riccati equation, `E` the closed-loop eigenvalues of `A - B K`
/// (sorted by real, then imaginary part), as `control.lqr(A, B, Q, R)` returns `(K, S, E)`.
#[pyfunction]
#[pyo3(signature = (a, b, q, r))]
#[allow(clippy::type_complexity)]
pub fn lqr<'py>(
    py: Python<'py>,
    a: PyReadonlyArray2<'py, f64>,
    b: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<Complex64>>,
)> {
    guard(|| {
        let (a, b) = (matrix(&a), matrix(&b));
        let spec = LqrSpec {
            q: matrix(&q),
            r: matrix(&r),
            discrete_period: None,
        };
        let d = py
            .detach(|| design_lqr(&a, &b, &spec))
            .map_err(|e| match e {
                ControllerError::Riccati {
                    source: s @ RiccatiError::NonFinite { .. },
                    ..
                } => DataError::new_err(s.to_string()),
                ControllerError::Riccati { source, .. } => {
                    PyValueError::new_err(source.to_string())
                }
                other => PyValueError::new_err(other.to_string()),
            })?;
        Ok((
            array(py, &d.k),
            array(py, &d.x),
            PyArray1::from_vec(py, d.closed_loop_eigenvalues),
        ))
    })
}
