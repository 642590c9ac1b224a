//! Strictly increasing abscissae with a fast interval lookup, shared by the interpolants.

use super::{Extrapolation, InterpError};

/// Strictly increasing abscissae and a fast interval lookup.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Grid {
    pub(crate) x: Vec<f64>,
    /// `Some(h)` when the spacing is uniform to round-off (index by division).
    step: Option<f64>,
}

impl Grid {
    pub(crate) fn new(axis: &'static str, x: Vec<f64>) -> Result<Grid, InterpError> {
        if x.len() < 2 {
            return Err(InterpError::TooFewPoints { axis, got: x.len() });
        }
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(InterpError::NonFinite {
                what: axis,
                index,
                value,
            });
        }
        if let Some(i) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
            return Err(InterpError::NotIncreasing {
                axis,
                index: i,
                value: x[i],
                previous: x[i - 1],
            });
        }
        let n = x.len();
        let h = (x[n - 1] - x[0]) / (n - 1) as f64;
        let uniform = (1..n).all(|i| ((x[i] - x[i - 1]) - h).abs() <= 1e-9 * h);
        Ok(Grid {
            step: uniform.then_some(h),
            x,
        })
    }

    pub(crate) fn len(&self) -> usize {
        self.x.len()
    }

    pub(crate) fn lo(&self) -> f64 {
        self.x[0]
    }

    pub(crate) fn hi(&self) -> f64 {
        self.x[self.x.len() - 1]
    }

    /// The interval `[x_i, x_{i+1}]` to evaluate `t` on (the first or last one outside), or
    /// `None` outside when extrapolation is an error (and for NaN).
    #[inline]
    pub(crate) fn interval(&self, t: f64, ext: Extrapolation) -> Option<usize> {
        let n = self.x.len();
        if !(t >= self.lo() && t <= self.hi()) {
            return match ext {
                Extrapolation::Linear if t < self.lo() => Some(0),
                Extrapolation::Linear if t > self.hi() => Some(n - 2),
                _ => None,
            };
        }
        let i = match self.step {
            // a round-off misplacement by one interval is harmless: the pieces meet C1
            Some(h) => ((t - self.x[0]) / h) as usize,
            None => self.x.partition_point(|v| *v <= t).saturating_sub(1),
        };
        Some(i.min(n - 2))
    }
}
