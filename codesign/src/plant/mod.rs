//! Plants: the robot models a study runs on.
//!
//! Three kinds, one file each, behind one enum ([`Plant`]) so that the simulation loop is
//! monomorphic:
//! - [`StateSpace`]: `x' = A x + B u (+ E tau)`, with named states and DoFs;
//! - [`Mechanical`]: `M qdd + D qd + K q = B_u u + tau`, `n` DoFs -> `2n` states `(q, qd)`;
//! - [`CartPole`]: the nonlinear cart-pole of the paper's eqs (7)-(8);
//! - [`UrdfPlant`]: a robot read from URDF (rigid-body dynamics of a fixed-base kinematic tree),
//!   held at an operating point by a gravity feed-forward.
//!
//! Every plant takes, besides the control input `u`, a *generalised force* `tau_i` per DoF: the
//! force or torque a component (spring, damper, magnet) or a disturbance pulse applies at that
//! DoF. It enters the equations of motion as physics says (through the inverse mass matrix for
//! mechanical plants; through a user-given input vector for a bare state-space plant).

mod cart_pole;
mod linearise;
mod mechanical;
pub mod state_space;
pub mod urdf;

pub use cart_pole::{CartPole, CartPoleParams};
pub use linearise::{Linearisation, linearise_fd};
pub use mechanical::Mechanical;
pub use state_space::StateSpace;
pub use urdf::{UrdfPlant, UrdfPlantSettings, UrdfStateLimit};

use nalgebra::DMatrix;

/// Most states a plant may have: a 256-DoF mechanical chain or URDF robot, a 512-state
/// state-space model. Dense `n x n` work (the Riccati equation, the margins, the exact
/// discretisation) stays in seconds there; see `docs/limits.md` for measured times.
pub const MAX_STATES: usize = 512;
/// Most control inputs a plant may have.
pub const MAX_INPUTS: usize = 256;

/// A degree of freedom: a name and the indices of its position and velocity in the state.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Dof {
    /// Name used in problem files and reports (e.g. `pendulum`).
    pub name: String,
    /// Index of the DoF's position `q_i` in the state vector.
    pub position: usize,
    /// Index of the DoF's velocity `qdot_i` in the state vector.
    pub velocity: usize,
    /// Whether a generalised force can be applied at this DoF (always for mechanical plants;
    /// for a state-space plant only when the user gave the force's input vector).
    pub accepts_force: bool,
    /// Whether the position is an angle (radians): encoder quantisation by counts per
    /// revolution applies to it.
    pub angular: bool,
}

/// Errors building a plant from user-given numbers.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum PlantError {
    /// A matrix has the wrong shape.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// Which matrix.
        what: String,
        /// Expected shape, in words.
        expected: String,
        /// Actual shape, in words.
        got: String,
    },
    /// A number is NaN or infinite.
    #[error("{what}: contains a non-finite value")]
    NonFinite {
        /// Which quantity.
        what: String,
    },
    /// The mass matrix is singular or not positive definite.
    #[error("{what}: mass matrix must be symmetric positive definite")]
    MassNotPositiveDefinite {
        /// Which matrix.
        what: String,
    },
    /// A physical parameter is out of its range.
    #[error("{what}: {message}")]
    Parameter {
        /// Which parameter.
        what: String,
        /// What is wrong.
        message: String,
    },
    /// A name is unknown or duplicated.
    #[error("{what}: {message}")]
    Name {
        /// Which name list.
        what: String,
        /// What is wrong.
        message: String,
    },
    /// The plant is past [`MAX_STATES`] or [`MAX_INPUTS`].
    #[error(
        "has {states} states and {inputs} inputs: at most {MAX_STATES} states and {MAX_INPUTS} \
         inputs are supported"
    )]
    TooLarge {
        /// Its number of states.
        states: usize,
        /// Its number of inputs.
        inputs: usize,
    },
}

/// Checks a plant's size against [`MAX_STATES`] and [`MAX_INPUTS`].
pub fn check_size(states: usize, inputs: usize) -> Result<(), PlantError> {
    if states <= MAX_STATES && inputs <= MAX_INPUTS {
        Ok(())
    } else {
        Err(PlantError::TooLarge { states, inputs })
    }
}

/// A plant model of any kind. `Serialize` gives the canonical form the simulation cache
/// hashes (every number the dynamics depend on).
#[derive(Debug, Clone, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Plant {
    /// Linear state space.
    StateSpace(StateSpace),
    /// Linear second-order mechanical.
    Mechanical(Mechanical),
    /// Nonlinear cart-pole.
    CartPole(CartPole),
    /// A robot from URDF.
    Urdf(UrdfPlant),
}

impl Plant {
    /// Number of states.
    pub fn nx(&self) -> usize {
        match self {
            Plant::StateSpace(p) => p.nx(),
            Plant::Mechanical(p) => p.nx(),
            Plant::CartPole(_) => 4,
            Plant::Urdf(p) => p.nx(),
        }
    }

    /// Checks the plant's size against [`MAX_STATES`] and [`MAX_INPUTS`].
    pub fn check_size(&self) -> Result<(), PlantError> {
        check_size(self.nx(), self.nu())
    }

    /// Number of control inputs.
    pub fn nu(&self) -> usize {
        match self {
            Plant::StateSpace(p) => p.nu(),
            Plant::Mechanical(p) => p.nu(),
            Plant::CartPole(_) => 1,
            Plant::Urdf(p) => p.nu(),
        }
    }

    /// State names, in state order.
    pub fn state_names(&self) -> &[String] {
        match self {
            Plant::StateSpace(p) => &p.states,
            Plant::Mechanical(p) => &p.states,
            Plant::CartPole(p) => &p.states,
            Plant::Urdf(p) => &p.states,
        }
    }

    /// The degrees of freedom.
    pub fn dofs(&self) -> &[Dof] {
        match self {
            Plant::StateSpace(p) => &p.dofs,
            Plant::Mechanical(p) => &p.dofs,
            Plant::CartPole(p) => &p.dofs,
            Plant::Urdf(p) => &p.dofs,
        }
    }

    /// Index of the DoF with this name.
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dofs().iter().position(|d| d.name == name)
    }

    /// Index of the state with this name.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.state_names().iter().position(|s| s == name)
    }

    /// Whether the equations of motion are linear in `(x, u, tau)`.
    pub fn is_linear(&self) -> bool {
        match self {
            Plant::StateSpace(_) | Plant::Mechanical(_) => true,
            Plant::CartPole(_) | Plant::Urdf(_) => false,
        }
    }

    /// The kind's name as in problem files.
    pub fn kind(&self) -> &'static str {
        match self {
            Plant::StateSpace(_) => "state_space",
            Plant::Mechanical(_) => "mechanical",
            Plant::CartPole(_) => "cart_pole",
            Plant::Urdf(_) => "urdf",
        }
    }

    /// Right-hand side `dx = f(x, u, tau)`; `tau` has one entry per DoF.
    #[inline]
    pub fn rhs(&self, x: &[f64], u: &[f64], tau: &[f64], dx: &mut [f64]) {
        match self {
            Plant::StateSpace(p) => p.rhs(x, u, tau, dx),
            Plant::Mechanical(p) => p.rhs(x, u, tau, dx),
            Plant::CartPole(p) => p.rhs(x, u, tau, dx),
            Plant::Urdf(p) => p.rhs(x, u, tau, dx),
        }
    }

    /// Names of the inputs: a URDF robot's actuated joints, `u1`, `u2`, ... otherwise.
    pub fn input_names(&self) -> Vec<String> {
        match self {
            Plant::Urdf(p) => p.inputs().to_vec(),
            _ => (1..=self.nu()).map(|i| format!("u{i}")).collect(),
        }
    }

    /// Linearisation about `(x_eq, u_eq)` with zero generalised forces: analytic for every kind
    /// (for the cart-pole at its equilibria; elsewhere it falls back to central differences;
    /// exact for URDF robots, falling back to central differences only where the mass matrix
    /// is singular). For a URDF robot pass `u_eq = default_feedforward()`: the linearisation
    /// depends on the input through the accelerations it causes.
    pub fn linearise(&self, x_eq: &[f64], u_eq: &[f64]) -> Linearisation {
        match self {
            Plant::StateSpace(p) => p.linearisation(),
            Plant::Mechanical(p) => p.linearisation(),
            Plant::CartPole(p) => p
                .linearise_analytic(x_eq, u_eq)
                .unwrap_or_else(|| linearise_fd(self, x_eq, u_eq)),
            Plant::Urdf(p) => p
                .linearisation(x_eq, u_eq, &[])
                .unwrap_or_else(|_| linearise_fd(self, x_eq, u_eq)),
        }
    }

    /// [`linearise`](Self::linearise) with the generalised forces `tau_eq` (one per DoF: the
    /// components' static forces at the equilibrium) acting. Only a URDF robot's linearisation
    /// depends on them (through the accelerations they cause); the linear kinds do not, and the
    /// cart-pole's analytic form at its equilibria does not either.
    pub fn linearise_with(&self, x_eq: &[f64], u_eq: &[f64], tau_eq: &[f64]) -> Linearisation {
        match self {
            Plant::Urdf(p) if tau_eq.iter().any(|&t| t != 0.0) => p
                .linearisation(x_eq, u_eq, tau_eq)
                .unwrap_or_else(|_| linearise_fd(self, x_eq, u_eq)),
            _ => self.linearise(x_eq, u_eq),
        }
    }

    /// The default equilibrium state (all zeros: the upright pendulum for the cart-pole; the
    /// operating point `(q0, 0)` for a URDF robot).
    pub fn default_equilibrium(&self) -> Vec<f64> {
        match self {
            Plant::Urdf(p) => p.equilibrium(),
            _ => vec![0.0; self.nx()],
        }
    }

    /// The input that holds the plant at [`default_equilibrium`](Self::default_equilibrium):
    /// zeros, except the gravity feed-forward `u0 = g(q0)` of a URDF robot. A controller built
    /// for this plant takes it as its `u_ref`, and the linearisation is taken at it.
    pub fn default_feedforward(&self) -> Vec<f64> {
        match self {
            Plant::Urdf(p) => p.u0().to_vec(),
            _ => vec![0.0; self.nu()],
        }
    }

    /// Whether the plant has a feed-forward of its own (a URDF robot's gravity torque): then it
    /// is reported with the controller.
    pub fn has_feedforward(&self) -> bool {
        matches!(self, Plant::Urdf(_))
    }

    /// The feed-forward of a loop whose components apply the static generalised forces `tau_eq`
    /// (one per DoF) at the equilibrium, from the controller's `u_ref`: a URDF robot's holding
    /// torque comes from its model, components included ([`UrdfPlant::holding_input`]); the
    /// other kinds keep `u_ref` (a preloaded component moves their equilibrium).
    pub fn holding_input(&self, u_ref: &[f64], tau_eq: &[f64]) -> Vec<f64> {
        match self {
            Plant::Urdf(p) => p.holding_input(u_ref, tau_eq),
            _ => u_ref.to_vec(),
        }
    }
}

/// Checks that every entry of a matrix is finite.
pub(crate) fn check_finite(what: &str, m: &DMatrix<f64>) -> Result<(), PlantError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(PlantError::NonFinite { what: what.into() })
    }
}

/// Checks the shape of a matrix.
pub(crate) fn check_shape(
    what: &str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), PlantError> {
    if m.nrows() == rows && m.ncols() == cols {
        Ok(())
    } else {
        Err(PlantError::Shape {
            what: what.into(),
            expected: format!("{rows}x{cols}"),
            got: format!("{}x{}", m.nrows(), m.ncols()),
        })
    }
}
