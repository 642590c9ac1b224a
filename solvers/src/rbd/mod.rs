//! Rigid-body dynamics of fixed-base kinematic trees, in `f64`.
//!
//! A [`Model`] is a tree of joints, each revolute or prismatic about an axis behind a fixed
//! placement in its parent body, and each moving one rigid body ([`ModelBuilder`] merges bodies
//! behind fixed joints into their parents). DoF `i` is joint `i`; parents come before children.
//! The algorithms are those of Featherstone, *Rigid Body Dynamics Algorithms* (2008), in the
//! local-frame form Pinocchio uses, and agree with Pinocchio to round-off (tests in `codesign`
//! against committed reference values):
//!
//! - [`rnea`]: inverse dynamics `tau = M(q) a + C(q, v) v + g(q)`; [`gravity_torque`]: `g(q)`;
//! - [`crba`]: the mass matrix `M(q)`;
//! - [`aba`]: forward dynamics in O(n); [`forward_dynamics`] adds passive joint friction
//!   (viscous `-d qdot`, smooth Coulomb `-f tanh(qdot / eps)`);
//! - [`aba_derivatives`]: exact `d qdd / d(q, v, tau)` by forward-mode automatic
//!   differentiation of `rnea` on [`Dual`] numbers (the algorithms are generic over [`Real`]);
//!   [`ForwardJacobian`]: the same `d qdd / d(q, v)` without allocation, for an implicit
//!   integrator's Jacobian;
//! - [`kinetic_energy`], [`potential_energy`].
//!
//! The in-place kernels take a [`Workspace`] and do not allocate once it has grown to the model.
//!
//! ```
//! use nalgebra::{Matrix3, Vector3};
//! use solvers::rbd::{
//!     Frame, JointFriction, JointKind, ModelBuilder, RigidInertia, Se3, Workspace, aba,
//!     gravity_torque,
//! };
//! // A point mass of 2 kg on a massless 0.5 m rod, swinging about the y axis.
//! let mut b = ModelBuilder::new();
//! let link = b
//!     .add_joint(&Frame::base(), "pivot", JointKind::Revolute, Se3::identity(), Vector3::y(),
//!                JointFriction::default())
//!     .unwrap();
//! let bob = RigidInertia::from_com(2.0, Vector3::new(0.5, 0.0, 0.0), Matrix3::zeros());
//! b.add_inertia(&link, &bob).unwrap();
//! let model = b.build().unwrap();
//! let mut ws = Workspace::new(model.nv());
//! let mut g = [0.0];
//! gravity_torque(&model, &mut ws, &[0.0], &mut g);
//! assert!((g[0] - (-2.0 * 9.81 * 0.5)).abs() < 1e-12); // holding torque about +y
//! let mut qdd = [0.0];
//! aba(&model, &mut ws, &[0.0], &[0.0], &[0.0], &mut qdd);
//! assert!((qdd[0] - 9.81 / 0.5).abs() < 1e-12); // falls with g / l
//! ```

mod aba;
mod crba;
mod derivatives;
mod dual;
mod energy;
mod forward_jacobian;
mod model;
mod rnea;
mod scalar;
pub mod spatial;
mod workspace;

#[cfg(test)]
mod tests;

pub use aba::{aba, forward_dynamics};
pub use crba::crba;
pub use derivatives::{AbaDerivatives, aba_derivatives, inverse_dynamics_jacobians};
pub use dual::Dual;
pub use energy::{kinetic_energy, potential_energy};
pub use forward_jacobian::ForwardJacobian;
pub use model::{
    DEFAULT_COULOMB_SMOOTHING, Frame, Joint, JointFriction, JointKind, Model, ModelBuilder,
};
pub use rnea::{gravity_torque, rnea};
pub use scalar::Real;
pub use spatial::{ArticulatedInertia, Force, Motion, RigidInertia, Se3};
pub use workspace::Workspace;

/// Invalid input to the rigid-body model or its algorithms.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RbdError {
    /// A number is NaN or infinite.
    #[error("{what}: contains a non-finite value")]
    NonFinite {
        /// Which quantity.
        what: String,
    },
    /// A joint axis has zero length.
    #[error("joint {joint}: axis has zero length")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// A joint or inertia refers to a body that does not exist (yet).
    #[error("joint {joint}: parent body does not exist")]
    InvalidParent {
        /// The joint.
        joint: String,
    },
    /// A parameter is out of range.
    #[error("{what}: {message}")]
    InvalidParameter {
        /// Which parameter.
        what: String,
        /// What is wrong.
        message: String,
    },
    /// The mass matrix is not positive definite (a body without mass or inertia about its
    /// joint's axis).
    #[error(
        "the mass matrix is not positive definite (a body without mass or inertia about its joint axis?)"
    )]
    MassMatrixNotPositiveDefinite,
    /// A slice has the wrong length.
    #[error("{what}: expected {expected} entries, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
}
