//! # solvers
//!
//! Numerics for `codesign`, with no knowledge of robots:
//!
//! - [`riccati`]: continuous- and discrete-time algebraic Riccati equations (LQR design).
//! - [`eigen`]: eigenvalues, spectral abscissa and radius of real square matrices.
//! - [`margins`]: gain, phase and delay margins of a loop (continuous or sampled).
//! - [`ode`]: adaptive Dormand-Prince 5(4) with dense output and stop events, fixed-step RK4,
//!   and exact discretisation (matrix exponential, zero-order hold) of linear systems.
//! - [`expr`]: scalar expressions parsed once, compiled to a postfix program with constants
//!   folded, evaluated with exact forward-mode derivatives.
//! - [`interp`]: monotone cubic (Fritsch-Carlson) interpolation of tables, 1-D and 2-D.
//! - [`lsq`]: nonlinear least squares (Levenberg-Marquardt, variable projection).
//! - [`optim`]: bounded scalar minimisation, boundary bracketing and constrained search.
//! - [`rbd`]: rigid-body dynamics of fixed-base kinematic trees (RNEA, CRBA, ABA and exact
//!   derivatives of forward dynamics by dual numbers).
//! - [`test_models`]: reference problems shared by tests and benchmarks (the paper's system).
//!
//! Matrices in the public API are `nalgebra::DMatrix<f64>`; faer is used inside where it earns
//! its place (dense eigen-decompositions and factorisations of medium and large matrices).
#![warn(missing_docs)]

pub mod eigen;
pub mod expr;
pub mod interp;
pub mod lsq;
pub mod margins;
pub mod ode;
pub mod optim;
pub mod rbd;
pub mod riccati;
pub mod test_models;
