//! Fritsch-Carlson monotone cubic interpolation, 1-D and tensor-product 2-D.

use super::grid::Grid;
use super::{Extrapolation, InterpError};
use crate::expr::{Dual, Scalar};

/// A monotone piecewise cubic Hermite interpolant of `(x_i, y_i)` (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Pchip {
    grid: Grid,
    y: Vec<f64>,
    d: Vec<f64>,
}

/// A tensor-product monotone cubic interpolant on a rectangular grid (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Pchip2 {
    gx: Grid,
    gy: Grid,
    /// Values, row-major: `z[i * ny + j]` at `(x_i, y_j)`.
    z: Vec<f64>,
    /// Slopes along `y` of each row, same layout.
    dzy: Vec<f64>,
}

/// The Fritsch-Butland slope at node `j` from the values `y(k)` near it (scipy's
/// `PchipInterpolator._find_derivatives`).
fn node_slope<S: Scalar>(x: &[f64], y: &impl Fn(usize) -> S, j: usize) -> S {
    let n = x.len();
    let h = |k: usize| x[k + 1] - x[k];
    let m = |k: usize| (y(k + 1) - y(k)) / S::cst(h(k));
    if n == 2 {
        return m(0);
    }
    if j == 0 {
        return edge(h(0), h(1), m(0), m(1));
    }
    if j == n - 1 {
        return edge(h(n - 2), h(n - 3), m(n - 2), m(n - 3));
    }
    let (m0, m1) = (m(j - 1), m(j));
    let (a, b) = (m0.re(), m1.re());
    if a == 0.0 || b == 0.0 || (a > 0.0) != (b > 0.0) {
        return S::cst(0.0);
    }
    let (h0, h1) = (h(j - 1), h(j));
    let (w1, w2) = (2.0 * h1 + h0, h1 + 2.0 * h0);
    // 1 / weighted harmonic mean
    S::cst(w1 + w2) / (S::cst(w1) / m0 + S::cst(w2) / m1)
}

/// The three-point end slope, limited to keep the end monotone.
fn edge<S: Scalar>(h0: f64, h1: f64, m0: S, m1: S) -> S {
    let d = (S::cst(2.0 * h0 + h1) * m0 - S::cst(h0) * m1) / S::cst(h0 + h1);
    let sign = |v: f64| {
        if v > 0.0 {
            1
        } else if v < 0.0 {
            -1
        } else {
            0
        }
    };
    if sign(d.re()) != sign(m0.re()) {
        S::cst(0.0)
    } else if sign(m0.re()) != sign(m1.re()) && d.re().abs() > (3.0 * m0.re()).abs() {
        S::cst(3.0) * m0
    } else {
        d
    }
}

/// Value and `d/dt` of the cubic Hermite piece on `[x0, x1]` with end values and slopes, or its
/// linear continuation outside.
#[inline]
fn hermite<S: Scalar>(t: f64, x0: f64, x1: f64, y: (S, S), d: (S, S)) -> (S, S) {
    if t < x0 {
        return (y.0 + d.0 * S::cst(t - x0), d.0);
    }
    if t > x1 {
        return (y.1 + d.1 * S::cst(t - x1), d.1);
    }
    let h = x1 - x0;
    let s = (t - x0) / h;
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    let v = y.0 * S::cst(h00) + d.0 * S::cst(h * h10) + y.1 * S::cst(h01) + d.1 * S::cst(h * h11);
    let g00 = (6.0 * s2 - 6.0 * s) / h;
    let g10 = 3.0 * s2 - 4.0 * s + 1.0;
    let g01 = -g00;
    let g11 = 3.0 * s2 - 2.0 * s;
    let dv = y.0 * S::cst(g00) + d.0 * S::cst(g10) + y.1 * S::cst(g01) + d.1 * S::cst(g11);
    (v, dv)
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), InterpError> {
    match v.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(InterpError::NonFinite { what, index, value }),
        None => Ok(()),
    }
}

fn slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    (0..x.len()).map(|j| node_slope(x, &|k| y[k], j)).collect()
}

impl Pchip {
    /// The interpolant of `y` over strictly increasing `x` (at least two finite points).
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Pchip, InterpError> {
        let grid = Grid::new("x", x)?;
        if y.len() != grid.len() {
            return Err(InterpError::Shape {
                expected: grid.len(),
                got: y.len(),
            });
        }
        check_finite("y", &y)?;
        let d = slopes(&grid.x, &y);
        Ok(Pchip { grid, y, d })
    }

    /// The abscissae.
    pub fn x(&self) -> &[f64] {
        &self.grid.x
    }

    /// The values.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The slopes at the nodes.
    pub fn slopes(&self) -> &[f64] {
        &self.d
    }

    /// The tabulated range `(x_0, x_last)`.
    pub fn domain(&self) -> (f64, f64) {
        (self.grid.lo(), self.grid.hi())
    }

    /// Value and derivative at `t`; `None` outside the range with [`Extrapolation::Error`] (and
    /// for NaN).
    #[inline]
    pub fn eval(&self, t: f64, ext: Extrapolation) -> Option<(f64, f64)> {
        let i = self.grid.interval(t, ext)?;
        let x = &self.grid.x;
        Some(hermite(
            t,
            x[i],
            x[i + 1],
            (self.y[i], self.y[i + 1]),
            (self.d[i], self.d[i + 1]),
        ))
    }
}

impl Pchip2 {
    /// The interpolant of `z` (row-major, `z[i * ny + j]` at `(x_i, y_j)`) over strictly
    /// increasing `x` and `y` (at least two points each).
    pub fn new(x: Vec<f64>, y: Vec<f64>, z: Vec<f64>) -> Result<Pchip2, InterpError> {
        let gx = Grid::new("x", x)?;
        let gy = Grid::new("y", y)?;
        let (nx, ny) = (gx.len(), gy.len());
        if z.len() != nx * ny {
            return Err(InterpError::Shape {
                expected: nx * ny,
                got: z.len(),
            });
        }
        check_finite("values", &z)?;
        let dzy = z
            .chunks_exact(ny)
            .flat_map(|row| slopes(&gy.x, row))
            .collect();
        Ok(Pchip2 { gx, gy, z, dzy })
    }

    /// The first axis.
    pub fn x(&self) -> &[f64] {
        &self.gx.x
    }

    /// The second axis.
    pub fn y(&self) -> &[f64] {
        &self.gy.x
    }

    /// The values, row-major.
    pub fn values(&self) -> &[f64] {
        &self.z
    }

    /// The tabulated ranges `((x_0, x_last), (y_0, y_last))`.
    pub fn domain(&self) -> ((f64, f64), (f64, f64)) {
        ((self.gx.lo(), self.gx.hi()), (self.gy.lo(), self.gy.hi()))
    }

    /// Value, `d/dx` and `d/dy` at `(s, t)`; `None` outside with [`Extrapolation::Error`].
    pub fn eval(&self, s: f64, t: f64, ext: Extrapolation) -> Option<(f64, f64, f64)> {
        let i = self.gx.interval(s, ext)?;
        let j = self.gy.interval(t, ext)?;
        let (nx, ny) = (self.gx.len(), self.gy.len());
        let (y0, y1) = (self.gy.x[j], self.gy.x[j + 1]);
        // the rows whose values the slopes at x_i and x_{i+1} depend on
        let lo = i.saturating_sub(1);
        let hi = (i + 2).min(nx - 1);
        let mut g = [Dual::<1>::constant(0.0); 4];
        for (k, slot) in (lo..=hi).zip(g.iter_mut()) {
            let r = k * ny;
            let (v, dv) = hermite(
                t,
                y0,
                y1,
                (self.z[r + j], self.z[r + j + 1]),
                (self.dzy[r + j], self.dzy[r + j + 1]),
            );
            *slot = Dual { v, d: [dv] };
        }
        let row = |k: usize| g[k - lo];
        let x = &self.gx.x;
        let (d0, d1) = (node_slope(x, &row, i), node_slope(x, &row, i + 1));
        let (v, dx) = hermite(s, x[i], x[i + 1], (row(i), row(i + 1)), (d0, d1));
        Some((v.v, dx.v, v.d[0]))
    }
}
