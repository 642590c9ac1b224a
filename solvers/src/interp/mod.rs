//! Interpolation of tabulated data: shape-preserving (PCHIP) and smooth (cubic splines).
//!
//! - [`Pchip`]: piecewise cubic Hermite interpolation with Fritsch-Carlson slopes (the weighted
//!   harmonic mean of Fritsch and Butland, with the non-centred three-point end formula): the
//!   interpolant is C1, monotone wherever the data are, and never overshoots them. The slopes
//!   are those of scipy's `PchipInterpolator`.
//! - [`Pchip2`]: a rectangular grid interpolated as a tensor product of the same 1-D scheme,
//!   first along the second axis for the rows near the query, then along the first (as scipy's
//!   `RegularGridInterpolator(method="pchip")`). Its derivatives are those of the interpolant,
//!   carried through the second pass by dual numbers.
//! - [`CubicSpline`]: the C2 cubic interpolating spline, with natural or periodic ends
//!   ([`SplineEnds`]), evaluated with its first and second derivatives (reference trajectories
//!   through waypoints or recorded samples).
//!
//! Outside the data, PCHIP's [`Extrapolation::Error`] gives `None` and [`Extrapolation::Linear`]
//! continues each end with its value and slope. Evaluation does not allocate.
//!
//! ```
//! use solvers::interp::{Extrapolation, Pchip};
//! let p = Pchip::new(vec![0.0, 1.0, 2.0, 3.0], vec![0.0, 1.0, 1.0, 4.0]).unwrap();
//! let (y, dy) = p.eval(1.5, Extrapolation::Error).unwrap();
//! assert_eq!((y, dy), (1.0, 0.0)); // flat between equal values: no overshoot
//! assert!(p.eval(3.5, Extrapolation::Error).is_none());
//! ```

mod grid;
mod pchip;
mod spline;
#[cfg(test)]
mod spline_tests;
#[cfg(test)]
mod tests;

pub use pchip::{Pchip, Pchip2};
pub use spline::{CubicSpline, SplineEnds};

/// What to do outside the tabulated range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Extrapolation {
    /// No value outside the table.
    #[default]
    Error,
    /// Continue each end linearly with its value and slope.
    Linear,
}

/// Invalid table data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InterpError {
    /// Fewer than two points along an axis.
    #[error("{axis}: at least 2 points are needed, got {got}")]
    TooFewPoints {
        /// Which axis (`x`, `y`).
        axis: &'static str,
        /// How many were given.
        got: usize,
    },
    /// An abscissa is not greater than the one before it.
    #[error(
        "{axis}[{index}] = {value} is not greater than the previous value {previous}: the abscissae must be strictly increasing"
    )]
    NotIncreasing {
        /// Which axis.
        axis: &'static str,
        /// The index of the offending value.
        index: usize,
        /// Its value.
        value: f64,
        /// The value before it.
        previous: f64,
    },
    /// A value is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        /// Which array (`x`, `y`, `values`).
        what: &'static str,
        /// The flat index of the value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A periodic spline's data do not close.
    #[error(
        "a periodic spline needs its last value to equal its first: first {first}, last {last}"
    )]
    NotPeriodic {
        /// The first value.
        first: f64,
        /// The last value.
        last: f64,
    },
    /// The value array does not match the grid.
    #[error("expected {expected} values for the grid, got {got}")]
    Shape {
        /// `nx * ny` (or `nx`).
        expected: usize,
        /// The length given.
        got: usize,
    },
}
