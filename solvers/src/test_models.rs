//! Reference problems with known answers, shared by the tests and benchmarks of both crates
//! (one definition each, as diffsol's `test_models`).

use nalgebra::{DMatrix, Matrix4, Vector4};

/// The paper's linearised cart-pole (section IV; DESIGN.md), state `x = (x, xdot, theta,
/// thetadot)`, one input (the cart force).
pub mod paper {
    use super::*;

    /// State matrix A, rows.
    pub const A: [[f64; 4]; 4] = [
        [0.0, 1.0, 0.0, 0.0],
        [0.0, -0.1739, 2.1326, -0.2899],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, -0.3106, 21.3261, -0.5176],
    ];
    /// Input vector B.
    pub const B: [f64; 4] = [0.0, 0.5797, 0.0, 1.0352];
    /// The LQR gain for Q = I, R = 0.1 (what the paper prints as K = (-3.1623 -6.5988 66.4903
    /// 14.8010)), to 6 significant digits.
    pub const K: [f64; 4] = [-3.16228, -6.59902, 66.48990, 14.80103];
    /// The release state of the paper's study: theta = 0.2 rad.
    pub const X0: [f64; 4] = [0.0, 0.0, 0.2, 0.0];
    /// The paper's output step (s).
    pub const DT: f64 = 0.002;

    /// A as a `DMatrix`.
    pub fn a() -> DMatrix<f64> {
        DMatrix::from_fn(4, 4, |i, j| A[i][j])
    }

    /// B as a 4x1 `DMatrix`.
    pub fn b() -> DMatrix<f64> {
        DMatrix::from_column_slice(4, 1, &B)
    }

    /// K as a 1x4 `DMatrix`.
    pub fn k() -> DMatrix<f64> {
        DMatrix::from_row_slice(1, 4, &K)
    }

    /// A as a fixed-size matrix.
    pub fn a4() -> Matrix4<f64> {
        Matrix4::from_fn(|i, j| A[i][j])
    }

    /// B as a fixed-size vector.
    pub fn b4() -> Vector4<f64> {
        Vector4::from_column_slice(&B)
    }

    /// K as a fixed-size vector.
    pub fn k4() -> Vector4<f64> {
        Vector4::from_column_slice(&K)
    }

    /// A row-major copy of A.
    pub fn a_row_major() -> [f64; 16] {
        let mut out = [0.0; 16];
        for i in 0..4 {
            out[4 * i..4 * i + 4].copy_from_slice(&A[i]);
        }
        out
    }
}
