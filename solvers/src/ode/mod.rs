//! ODE integration and exact discretisation of linear systems.
//!
//! - [`system`]: the problem traits [`OdeSystem`] (right-hand side on plain slices) and
//!   [`StopEvents`] (functions whose sign change stops a trial), plus closure adapters.
//! - [`dopri5`]: adaptive Dormand-Prince 5(4) (the role of MATLAB's `ode45`) with Hairer's PI
//!   step-size control, FSAL, 4th-order dense output sampled onto a caller-given grid, stop events
//!   located on the dense output, breakpoints where the right-hand side jumps, and a step guard.
//! - [`rosenbrock`]: adaptive Rosenbrock methods for stiff loops: ROS34PW2 (a W-method, order 3,
//!   lagged finite-difference Jacobian) and Rodas5P (order 5, fresh Jacobian), L-stable, with
//!   dense output, events and breakpoints as Dormand-Prince.
//! - [`rk4`]: fixed-step classic Runge-Kutta 4 with a reusable workspace, for sampled-data loops.
//! - [`mod@expm`]: the matrix exponential by scaling and squaring with Pade approximants
//!   (Higham 2005).
//! - [`discretise`]: exact zero-order-hold discretisation `(Ad, Bd)` of `x' = A x + B u`, a fast
//!   row-major stepper [`DiscreteLti`] for small dense systems, and Van Loan's exact per-step
//!   quadratic cost.
//! - [`mod@expm_frechet`]: its Frechet derivative along several directions (Al-Mohy & Higham),
//!   also for block upper-triangular matrices ([`UpperBlock`], half the work of the dense form)
//! - [`mod@interval_cost`]: Van Loan's exact quadratic cost of an autonomous linear system over
//!   one interval, and its exact derivative along a parameter direction.
//!
//! All integrators allocate their buffers when they are built; the step loops do not allocate.
//! Bad input returns an [`OdeError`]; failure to integrate (too many steps, step size underflow,
//! non-finite values) is an [`OdeStatus`] in the returned [`OdeOutcome`].
//!
//! ```
//! use solvers::ode::{Dopri5, Dopri5Settings, FnSystem, NoEvents, OdeStatus};
//! // x' = -x, x(0) = 1, sampled at t = 0, 0.5, 1.
//! let sys = FnSystem::new(1, |_t: f64, x: &[f64], dx: &mut [f64]| dx[0] = -x[0]);
//! let mut solver = Dopri5::new(1, Dopri5Settings::default()).unwrap();
//! let t_out = [0.0, 0.5, 1.0];
//! let mut out = [0.0; 3];
//! let res = solver.integrate(&sys, 0.0, &[1.0], &t_out, &mut out, &NoEvents, &[]).unwrap();
//! assert_eq!(res.status, OdeStatus::Completed);
//! assert!((out[2] - (-1.0f64).exp()).abs() < 1e-6);
//! ```

pub mod discretise;
pub mod dopri5;
mod error;
pub mod expm;
pub mod expm_frechet;
pub mod interval_cost;
mod outcome;
pub mod rk4;
pub mod rosenbrock;
pub mod system;
mod upper;

pub use discretise::{DiscreteLti, van_loan_cost, zoh};
pub use dopri5::{Dopri5, Dopri5Settings};
pub use error::OdeError;
pub use expm::expm;
pub use expm_frechet::{expm_frechet, expm_frechet_upper, expm_upper};
pub use interval_cost::{
    IntervalCost, IntervalCostDerivative, expm_derivative, interval_cost,
    interval_cost_derivatives, interval_costs,
};
pub use outcome::{OdeOutcome, OdeStats, OdeStatus};
pub use rk4::Rk4;
pub use rosenbrock::{Rosenbrock, RosenbrockMethod, RosenbrockSettings};
pub use system::{FnEvents, FnSystem, NoEvents, OdeSystem, StopEvents};
pub use upper::UpperBlock;
