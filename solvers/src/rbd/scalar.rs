//! The scalar the algorithms are generic over: `f64` for simulation, [`Dual`](super::Dual) for
//! exact first derivatives by forward-mode automatic differentiation.

use std::fmt::Debug;
use std::ops::{Div, Neg};

use nalgebra::{ClosedAddAssign, ClosedMulAssign, ClosedSubAssign};
use num_traits::{One, Zero};

/// A real scalar: the field operations plus `sin`/`cos` and a conversion from `f64`.
///
/// Implemented for `f64` and [`Dual`](super::Dual). Everything the rigid-body algorithms do to a
/// scalar goes through this trait, so instantiating them with `Dual` differentiates them exactly
/// (to round-off), with no step size to choose.
pub trait Real:
    nalgebra::Scalar
    + Copy
    + Debug
    + Zero
    + One
    + ClosedAddAssign
    + ClosedSubAssign
    + ClosedMulAssign
    + Neg<Output = Self>
    + Div<Output = Self>
{
    /// A constant (zero derivative).
    fn from_f64(v: f64) -> Self;
    /// `(sin x, cos x)`.
    fn sin_cos(self) -> (Self, Self);
    /// The value (the real part of a dual number).
    fn re(self) -> f64;
}

impl Real for f64 {
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
}
