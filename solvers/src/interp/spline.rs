//! C2 cubic interpolating splines: natural ends, or periodic.
//!
//! On `[x_i, x_{i+1}]` with `h = x_{i+1} - x_i`, `A = (x_{i+1} - t) / h`, `B = 1 - A` and the
//! second derivatives `M_i` at the nodes:
//!
//! ```text
//! y(t) = A y_i + B y_{i+1} + ((A^3 - A) M_i + (B^3 - B) M_{i+1}) h^2 / 6
//! ```
//!
//! so that `y` interpolates the data and `y''` is continuous and piecewise linear. Continuity of
//! `y'` at the interior nodes gives the tridiagonal equations
//! `h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (s_i - s_{i-1})`, `s_i` the slope
//! of the chord `i` (de Boor, *A Practical Guide to Splines*, ch. IV). The ends close them:
//!
//! - [`SplineEnds::Natural`]: `M_0 = M_{n-1} = 0`. Outside the data the spline continues with
//!   its end value and slope: the ends have no curvature, so the continuation is C2 too.
//! - [`SplineEnds::Curvature`]: `M_0` and `M_{n-1}` given (natural is both zero); outside, the
//!   end's second-order Taylor polynomial (C2). With the true end curvatures of a cubic the
//!   spline is that cubic.
//! - [`SplineEnds::Periodic`]: the data close (`y_0 = y_{n-1}`), `M` and `y'` match across the
//!   seam, and the spline repeats with period `x_{n-1} - x_0` (a cyclic tridiagonal system,
//!   solved by the Sherman-Morrison formula).
//!
//! Both systems are strictly diagonally dominant, so the elimination needs no pivoting and is
//! O(n). Evaluation gives the value and both derivatives and does not allocate.
//!
//! ```
//! use solvers::interp::CubicSpline;
//! use solvers::interp::SplineEnds;
//! // a cubic is reproduced exactly when the ends carry its curvature (y'' = 6 t - 9)
//! let f = |t: f64| t * t * t - 4.5 * t * t + 2.0;
//! let x = vec![0.0, 0.5, 1.5, 2.0, 3.0];
//! let y: Vec<f64> = x.iter().map(|&t| f(t)).collect();
//! let ends = SplineEnds::Curvature { first: -9.0, last: 9.0 };
//! let s = CubicSpline::new(x, y, ends).unwrap();
//! let [v, d1, d2] = s.eval(1.2);
//! assert!((v - f(1.2)).abs() < 1e-12);
//! assert!((d1 - (3.0 * 1.44 - 9.0 * 1.2)).abs() < 1e-12);
//! assert!((d2 - (6.0 * 1.2 - 9.0)).abs() < 1e-12);
//! ```

use super::grid::Grid;
use super::{Extrapolation, InterpError};

/// How a [`CubicSpline`] ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SplineEnds {
    /// No curvature at the ends (`y'' = 0`); linear continuation outside the data.
    Natural,
    /// Given second derivatives at the first and last node; outside the data, each end's
    /// second-order Taylor polynomial.
    Curvature {
        /// `y''(x_0)`.
        first: f64,
        /// `y''(x_{n-1})`.
        last: f64,
    },
    /// The data close (`y_0 = y_{n-1}`) and the spline repeats with period `x_{n-1} - x_0`.
    Periodic,
}

/// A C2 cubic spline through `(x_i, y_i)` (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    grid: Grid,
    y: Vec<f64>,
    /// Second derivatives at the nodes.
    m: Vec<f64>,
    ends: SplineEnds,
}

impl CubicSpline {
    /// The natural spline of `y` over strictly increasing `x` (at least two finite points).
    pub fn natural(x: Vec<f64>, y: Vec<f64>) -> Result<CubicSpline, InterpError> {
        Self::new(x, y, SplineEnds::Natural)
    }

    /// The periodic spline of `y` over strictly increasing `x` (at least two finite points),
    /// with period `x_{n-1} - x_0`; `y_0` and `y_{n-1}` must be equal.
    pub fn periodic(x: Vec<f64>, y: Vec<f64>) -> Result<CubicSpline, InterpError> {
        Self::new(x, y, SplineEnds::Periodic)
    }

    /// The spline with the given ends.
    pub fn new(x: Vec<f64>, y: Vec<f64>, ends: SplineEnds) -> Result<CubicSpline, InterpError> {
        let grid = Grid::new("x", x)?;
        if y.len() != grid.len() {
            return Err(InterpError::Shape {
                expected: grid.len(),
                got: y.len(),
            });
        }
        if let Some((index, &value)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(InterpError::NonFinite {
                what: "y",
                index,
                value,
            });
        }
        let n = y.len();
        if let SplineEnds::Curvature { first, last } = ends
            && let Some((index, &value)) = [first, last]
                .iter()
                .enumerate()
                .find(|(_, v)| !v.is_finite())
        {
            return Err(InterpError::NonFinite {
                what: "end curvature",
                index,
                value,
            });
        }
        #[allow(clippy::float_cmp)]
        if ends == SplineEnds::Periodic && y[0] != y[n - 1] {
            return Err(InterpError::NotPeriodic {
                first: y[0],
                last: y[n - 1],
            });
        }
        let m = match ends {
            SplineEnds::Natural => end_moments(&grid.x, &y, 0.0, 0.0),
            SplineEnds::Curvature { first, last } => end_moments(&grid.x, &y, first, last),
            SplineEnds::Periodic => periodic_moments(&grid.x, &y),
        };
        Ok(CubicSpline { grid, y, m, ends })
    }

    /// The abscissae.
    pub fn x(&self) -> &[f64] {
        &self.grid.x
    }

    /// The values.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The second derivatives at the nodes.
    pub fn second_derivatives(&self) -> &[f64] {
        &self.m
    }

    /// How the spline ends.
    pub fn ends(&self) -> SplineEnds {
        self.ends
    }

    /// The tabulated range `(x_0, x_last)`.
    pub fn domain(&self) -> (f64, f64) {
        (self.grid.lo(), self.grid.hi())
    }

    /// The period `x_last - x_0` of a periodic spline.
    pub fn period(&self) -> Option<f64> {
        (self.ends == SplineEnds::Periodic).then(|| self.grid.hi() - self.grid.lo())
    }

    /// `[y, y', y'']` at `t`: outside the data a natural spline continues linearly (with
    /// given end curvatures, quadratically), a periodic one repeats. NaN for a NaN `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let (lo, hi) = self.domain();
        let x = &self.grid.x;
        let n = x.len();
        let t = match self.ends {
            SplineEnds::Periodic if !(lo..=hi).contains(&t) => {
                let p = hi - lo;
                lo + (t - lo).rem_euclid(p)
            }
            SplineEnds::Natural | SplineEnds::Curvature { .. } if t < lo => {
                return taylor(self.piece(0, lo), t - lo);
            }
            SplineEnds::Natural | SplineEnds::Curvature { .. } if t > hi => {
                return taylor(self.piece(n - 2, hi), t - hi);
            }
            _ => t,
        };
        match self.grid.interval(t, Extrapolation::Linear) {
            Some(i) => self.piece(i, t),
            None => [f64::NAN; 3],
        }
    }

    /// The cubic of interval `i` at `t`.
    #[inline]
    fn piece(&self, i: usize, t: f64) -> [f64; 3] {
        let x = &self.grid.x;
        let h = x[i + 1] - x[i];
        let a = (x[i + 1] - t) / h;
        let b = (t - x[i]) / h;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let (y0, y1) = (self.y[i], self.y[i + 1]);
        let v = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let d =
            (y1 - y0) / h - (3.0 * a * a - 1.0) * h * m0 / 6.0 + (3.0 * b * b - 1.0) * h * m1 / 6.0;
        [v, d, a * m0 + b * m1]
    }
}

/// The second-order Taylor polynomial of `[y, y', y'']` at a distance `dt`.
#[inline]
fn taylor([y, d, m]: [f64; 3], dt: f64) -> [f64; 3] {
    [y + d * dt + 0.5 * m * dt * dt, d + m * dt, m]
}

/// `6 (s_i - s_{i-1})` at node `i` (`s` the chord slopes), with chords `i - 1` and `i` given.
fn jump(h0: f64, h1: f64, y0: f64, y1: f64, y2: f64) -> f64 {
    6.0 * ((y2 - y1) / h1 - (y1 - y0) / h0)
}

/// Second derivatives of the spline with end curvatures `m0`, `mn` (Thomas algorithm on the
/// interior nodes).
fn end_moments(x: &[f64], y: &[f64], m0: f64, mn: f64) -> Vec<f64> {
    let n = x.len();
    let mut m = vec![0.0; n];
    m[0] = m0;
    m[n - 1] = mn;
    if n < 3 {
        return m;
    }
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let k = n - 2;
    let mut diag: Vec<f64> = (0..k).map(|j| 2.0 * (h[j] + h[j + 1])).collect();
    let mut rhs: Vec<f64> = (0..k)
        .map(|j| jump(h[j], h[j + 1], y[j], y[j + 1], y[j + 2]))
        .collect();
    rhs[0] -= h[0] * m0;
    rhs[k - 1] -= h[k] * mn;
    // unknown j is node j + 1; its sub- and super-diagonal entries are h[j] and h[j + 1]
    for j in 1..k {
        let w = h[j] / diag[j - 1];
        diag[j] -= w * h[j];
        rhs[j] -= w * rhs[j - 1];
    }
    m[k] = rhs[k - 1] / diag[k - 1];
    for j in (0..k - 1).rev() {
        m[j + 1] = (rhs[j] - h[j + 1] * m[j + 2]) / diag[j];
    }
    m
}

/// Second derivatives of the periodic spline: unknowns `M_0 .. M_{n-2}` (`M_{n-1} = M_0`), a
/// cyclic tridiagonal system solved by Sherman-Morrison over the Thomas algorithm.
fn periodic_moments(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let k = n - 1;
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    // node j's neighbours, cyclically: chord before is h[j - 1] (h[k - 1] for j = 0)
    let before = |j: usize| if j == 0 { h[k - 1] } else { h[j - 1] };
    let prev_y = |j: usize| if j == 0 { y[k - 1] } else { y[j - 1] };
    let rhs: Vec<f64> = (0..k)
        .map(|j| jump(before(j), h[j], prev_y(j), y[j], y[j + 1]))
        .collect();
    let diag: Vec<f64> = (0..k).map(|j| 2.0 * (before(j) + h[j])).collect();
    let mut m = vec![0.0; n];
    match k {
        1 => {} // two points with equal values: a constant
        2 => {
            // both neighbours of each node are the other node
            let off = h[0] + h[1];
            let det = diag[0] * diag[1] - off * off;
            m[0] = (rhs[0] * diag[1] - off * rhs[1]) / det;
            m[1] = (diag[0] * rhs[1] - off * rhs[0]) / det;
        }
        _ => {
            // A = T + u v^T with T tridiagonal: u = (g, 0.., c_last), v = (1, 0.., a_0 / g)
            // where a_0 = h[k - 1] couples M_0 to M_{k-1} (and back)
            let corner = h[k - 1];
            let g = -diag[0];
            let mut d = diag.clone();
            d[0] -= g;
            d[k - 1] -= corner * corner / g;
            let sup: Vec<f64> = (0..k - 1).map(|j| h[j]).collect();
            let solve = |mut b: Vec<f64>| -> Vec<f64> {
                let mut dd = d.clone();
                for j in 1..k {
                    let w = sup[j - 1] / dd[j - 1];
                    dd[j] -= w * sup[j - 1];
                    b[j] -= w * b[j - 1];
                }
                b[k - 1] /= dd[k - 1];
                for j in (0..k - 1).rev() {
                    b[j] = (b[j] - sup[j] * b[j + 1]) / dd[j];
                }
                b
            };
            let yv = solve(rhs);
            let mut u = vec![0.0; k];
            u[0] = g;
            u[k - 1] = corner;
            let z = solve(u);
            let vy = yv[0] + corner / g * yv[k - 1];
            let vz = z[0] + corner / g * z[k - 1];
            let f = vy / (1.0 + vz);
            for j in 0..k {
                m[j] = yv[j] - f * z[j];
            }
        }
    }
    m[k] = m[0];
    m
}
