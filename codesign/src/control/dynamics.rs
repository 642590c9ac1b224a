//! [`NominalDynamics`]: the inverse dynamics of the plant a controller was designed for (the
//! nominal model, without a study's components: the paper keeps the controller unchanged), for
//! feed-forward and computed torque.
//!
//! - **URDF** robots: `tau = M(q) qdd + C(q, qd) qd + g(q) + D qd + F tanh(qd / eps)`: RNEA
//!   ([`solvers::rbd::rnea`]) plus the URDF's joint damping and smooth Coulomb friction, which
//!   RNEA leaves out (as Pinocchio does).
//! - The **cart-pole** in closed form (the equations in [`crate::plant::CartPole`]):
//!   `F_x = (M + m) xdd - m l cos(th) thdd + m l sin(th) thd^2 + B_x xd + F_c sgn(xd)` and
//!   `F_th = -m l cos(th) xdd + (I + m l^2) thdd - m g l sin(th) + B_th thd + T_c sgn(thd)`.
//! - **Mechanical** plants: `tau = M qdd + D qd + K q`.
//!
//! The inputs that give generalised forces `tau` ([`NominalDynamics::inputs_for`]) are those of
//! the actuated joints (a URDF robot's selection `S^T tau`; the cart force `F_x / force_per_input`
//! of the cart-pole, whose pendulum is not actuated) and the least-squares `B_u^+ tau` of a
//! mechanical plant: exact where every DoF is actuated, the actuated part otherwise.
//!
//! A **state-space** plant has no joints: its feed-forward is the least-squares input
//! `u = B^+ (xdot_ref - A x_ref)` that makes the reference a trajectory of `x' = A x + B u`
//! where `B` allows it (exactly when `xdot_ref - A x_ref` lies in the range of `B`), and the
//! input closest to it otherwise ([`NominalDynamics::state_feedforward`]).

use nalgebra::DMatrix;
use solvers::rbd::{Model, Workspace, crba, inverse_dynamics_jacobians, rnea};

use crate::plant::{CartPoleParams, Plant};

/// The nominal plant's inverse dynamics (see the module docs).
#[derive(Debug, Clone)]
pub enum NominalDynamics {
    /// A URDF robot.
    Urdf(Box<UrdfDynamics>),
    /// The cart-pole.
    CartPole(CartPoleParams),
    /// A linear mechanical plant.
    Mechanical(Box<MechanicalDynamics>),
    /// A linear state-space plant (feed-forward only).
    StateSpace(Box<StateSpaceDynamics>),
}

/// A URDF robot's model and actuated joints.
#[derive(Debug, Clone)]
pub struct UrdfDynamics {
    model: Model,
    /// The model the linear-equivalent gains are taken on (Coulomb friction left out, as the
    /// plant's linearisation does unless asked to keep it).
    lin_model: Model,
    actuated: Vec<usize>,
}

/// `M qdd + D qd + K q = B_u u`.
#[derive(Debug, Clone)]
pub struct MechanicalDynamics {
    mass: DMatrix<f64>,
    damping: DMatrix<f64>,
    stiffness: DMatrix<f64>,
    /// `B_u^+`.
    input_pinv: DMatrix<f64>,
}

/// `x' = A x + B u`.
#[derive(Debug, Clone)]
pub struct StateSpaceDynamics {
    a: DMatrix<f64>,
    /// `B^+`.
    b_pinv: DMatrix<f64>,
    /// Velocity states of the DoFs (zeroed in a holding reference).
    velocities: Vec<usize>,
}

/// Buffers for evaluating the dynamics and control laws without allocation (one per thread or
/// trial; [`NominalDynamics::scratch`]).
#[derive(Debug, Clone)]
pub struct LawScratch {
    pub(crate) ws: Workspace<f64>,
    pub(crate) q: Vec<f64>,
    pub(crate) qd: Vec<f64>,
    pub(crate) a: Vec<f64>,
    pub(crate) tau: Vec<f64>,
    pub(crate) r: Vec<f64>,
}

/// The Moore-Penrose pseudo-inverse (singular values below `1e-12` of the largest dropped).
pub fn pseudo_inverse(m: &DMatrix<f64>) -> DMatrix<f64> {
    let svd = m.clone().svd(true, true);
    let smax = svd.singular_values.iter().copied().fold(0.0, f64::max);
    svd.pseudo_inverse(1e-12 * smax.max(f64::MIN_POSITIVE))
        .unwrap_or_else(|_| DMatrix::zeros(m.ncols(), m.nrows()))
}

/// `out = M v` (no allocation).
#[inline]
fn gemv(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, &vj) in v.iter().enumerate() {
            s += m[(i, j)] * vj;
        }
        *o = s;
    }
}

impl NominalDynamics {
    /// The nominal dynamics of a plant as built from the problem file.
    pub fn from_plant(plant: &Plant) -> Self {
        match plant {
            Plant::Urdf(p) => {
                let model = p.model().clone();
                let lin_model = if p.settings().coulomb_in_linearisation {
                    model.clone()
                } else {
                    model.without_coulomb()
                };
                NominalDynamics::Urdf(Box::new(UrdfDynamics {
                    model,
                    lin_model,
                    actuated: p.actuated().to_vec(),
                }))
            }
            Plant::CartPole(p) => NominalDynamics::CartPole(p.params),
            Plant::Mechanical(p) => NominalDynamics::Mechanical(Box::new(MechanicalDynamics {
                mass: p.mass.clone(),
                damping: p.damping.clone(),
                stiffness: p.stiffness.clone(),
                input_pinv: pseudo_inverse(&p.input),
            })),
            Plant::StateSpace(p) => NominalDynamics::StateSpace(Box::new(StateSpaceDynamics {
                a: p.a.clone(),
                b_pinv: pseudo_inverse(&p.b),
                velocities: p.dofs.iter().map(|d| d.velocity).collect(),
            })),
        }
    }

    /// Whether the plant has joints (inverse dynamics in generalised forces); a state-space
    /// plant has not.
    pub fn has_joints(&self) -> bool {
        !matches!(self, NominalDynamics::StateSpace(_))
    }

    /// Number of DoFs of a plant with joints (0 for a state-space plant).
    pub fn nv(&self) -> usize {
        match self {
            NominalDynamics::Urdf(d) => d.model.nv(),
            NominalDynamics::CartPole(_) => 2,
            NominalDynamics::Mechanical(d) => d.mass.nrows(),
            NominalDynamics::StateSpace(_) => 0,
        }
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        match self {
            NominalDynamics::Urdf(d) => d.actuated.len(),
            NominalDynamics::CartPole(_) => 1,
            NominalDynamics::Mechanical(d) => d.input_pinv.nrows(),
            NominalDynamics::StateSpace(d) => d.b_pinv.nrows(),
        }
    }

    /// The position and velocity state of DoF `i` (a plant with joints: the cart-pole's
    /// `(x, x_dot, theta, theta_dot)`, the others' `(q, qd)`).
    #[inline]
    pub fn dof_states(&self, i: usize) -> (usize, usize) {
        match self {
            NominalDynamics::CartPole(_) => (2 * i, 2 * i + 1),
            _ => (i, self.nv() + i),
        }
    }

    /// Reads the joint positions and velocities of state `x` into the scratch's `q`, `qd`.
    #[inline]
    pub(crate) fn load_joints(&self, x: &[f64], s: &mut LawScratch) {
        for i in 0..self.nv() {
            let (p, v) = self.dof_states(i);
            s.q[i] = x[p];
            s.qd[i] = x[v];
        }
    }

    /// Empty buffers (a law without dynamics).
    pub fn empty_scratch() -> LawScratch {
        LawScratch {
            ws: Workspace::new(0),
            q: Vec::new(),
            qd: Vec::new(),
            a: Vec::new(),
            tau: Vec::new(),
            r: Vec::new(),
        }
    }

    /// Buffers sized for this plant.
    pub fn scratch(&self) -> LawScratch {
        let n = self.nv();
        let r = match self {
            NominalDynamics::StateSpace(d) => d.a.nrows(),
            _ => 0,
        };
        LawScratch {
            ws: Workspace::new(match self {
                NominalDynamics::Urdf(d) => d.model.nv(),
                _ => 0,
            }),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            a: vec![0.0; n],
            tau: vec![0.0; n],
            r: vec![0.0; r],
        }
    }

    /// The generalised forces `tau` (one per DoF) that give accelerations `qdd` at `(q, qd)`.
    ///
    /// # Panics
    /// On a state-space plant (it has no joints: a programmer error, validation refuses it).
    #[inline]
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        ws: &mut Workspace<f64>,
        tau: &mut [f64],
    ) {
        match self {
            NominalDynamics::Urdf(d) => {
                rnea(&d.model, ws, q, qd, qdd, tau);
                let s = d.model.coulomb_smoothing();
                for ((t, j), &v) in tau.iter_mut().zip(d.model.joints()).zip(qd) {
                    *t += j.friction.damping * v;
                    if j.friction.coulomb > 0.0 {
                        *t += j.friction.coulomb * (v / s).tanh();
                    }
                }
            }
            NominalDynamics::CartPole(p) => cart_pole_inverse(p, q, qd, qdd, tau),
            NominalDynamics::Mechanical(d) => {
                for (i, t) in tau.iter_mut().enumerate() {
                    let mut s = 0.0;
                    for j in 0..q.len() {
                        s += d.mass[(i, j)] * qdd[j]
                            + d.damping[(i, j)] * qd[j]
                            + d.stiffness[(i, j)] * q[j];
                    }
                    *t = s;
                }
            }
            NominalDynamics::StateSpace(_) => {
                panic!("inverse dynamics of a state-space plant: it has no joints")
            }
        }
    }

    /// The inputs that give the generalised forces `tau`: the actuated joints' (a URDF robot's
    /// selection, the cart force over `force_per_input`), or `B_u^+ tau`.
    #[inline]
    pub fn inputs_for(&self, tau: &[f64], u: &mut [f64]) {
        match self {
            NominalDynamics::Urdf(d) => {
                for (uk, &j) in u.iter_mut().zip(&d.actuated) {
                    *uk = tau[j];
                }
            }
            NominalDynamics::CartPole(p) => u[0] = tau[0] / p.force_per_input,
            NominalDynamics::Mechanical(d) => gemv(&d.input_pinv, tau, u),
            NominalDynamics::StateSpace(_) => u.fill(0.0),
        }
    }

    /// The map `tau -> u` of [`inputs_for`](Self::inputs_for) as a matrix (`nu x nv`).
    pub fn input_map(&self) -> DMatrix<f64> {
        let (m, n) = (self.nu(), self.nv());
        match self {
            NominalDynamics::Mechanical(d) => d.input_pinv.clone(),
            _ => {
                let mut p = DMatrix::zeros(m, n);
                let mut tau = vec![0.0; n];
                let mut u = vec![0.0; m];
                for j in 0..n {
                    tau.fill(0.0);
                    tau[j] = 1.0;
                    self.inputs_for(&tau, &mut u);
                    for (i, &ui) in u.iter().enumerate() {
                        p[(i, j)] = ui;
                    }
                }
                p
            }
        }
    }

    /// A state-space plant's feed-forward `B^+ (xdot - A x)` (`hold`: with the DoFs' velocity
    /// states of `x` taken as zero and `xdot = 0`, the input that holds the reference's
    /// positions). Zeros for the other kinds (they use [`inverse_dynamics`](Self::inverse_dynamics)).
    #[inline]
    pub fn state_feedforward(
        &self,
        x: &[f64],
        xdot: &[f64],
        hold: bool,
        r: &mut [f64],
        u: &mut [f64],
    ) {
        let NominalDynamics::StateSpace(d) = self else {
            u.fill(0.0);
            return;
        };
        for (i, ri) in r.iter_mut().enumerate() {
            let mut s = 0.0;
            for (j, &xj) in x.iter().enumerate() {
                if !(hold && d.velocities.contains(&j)) {
                    s += d.a[(i, j)] * xj;
                }
            }
            *ri = if hold { -s } else { xdot[i] - s };
        }
        gemv(&d.b_pinv, r, u);
    }

    /// At rest at `q0`: the mass matrix and the Jacobians `dtau/dq`, `dtau/dqd` of the inverse
    /// dynamics at zero acceleration (Coulomb friction left out unless a URDF plant keeps it in
    /// its linearisation; the cart-pole's too, as its linearisation does). For a plant with
    /// joints; a state-space plant gives empty matrices.
    pub fn at_rest(&self, q0: &[f64]) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let n = self.nv();
        match self {
            NominalDynamics::Urdf(d) => {
                let mut ws = Workspace::new(n);
                let mut m = DMatrix::zeros(n, n);
                crba(&d.lin_model, &mut ws, q0, &mut m);
                let zero = vec![0.0; n];
                let (dq, mut dv) = inverse_dynamics_jacobians(&d.lin_model, q0, &zero, &zero);
                let mut slope = vec![0.0; n];
                d.lin_model.passive_torque_slope(&zero, &mut slope);
                for (i, s) in slope.iter().enumerate() {
                    dv[(i, i)] -= s;
                }
                (m, dq, dv)
            }
            NominalDynamics::CartPole(p) => {
                let ml = p.pole_mass * p.length;
                let c = q0[1].cos();
                let m = DMatrix::from_row_slice(
                    2,
                    2,
                    &[
                        p.cart_mass + p.pole_mass,
                        -ml * c,
                        -ml * c,
                        p.inertia + ml * p.length,
                    ],
                );
                let dq = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -ml * p.gravity * c]);
                let dv =
                    DMatrix::from_row_slice(2, 2, &[p.cart_friction, 0.0, 0.0, p.pivot_friction]);
                (m, dq, dv)
            }
            NominalDynamics::Mechanical(d) => {
                (d.mass.clone(), d.stiffness.clone(), d.damping.clone())
            }
            NominalDynamics::StateSpace(_) => (
                DMatrix::zeros(0, 0),
                DMatrix::zeros(0, 0),
                DMatrix::zeros(0, 0),
            ),
        }
    }
}

/// The cart-pole's generalised forces `(F_x, F_th)` for `qdd` at `(q, qd)` (module docs).
#[inline]
fn cart_pole_inverse(p: &CartPoleParams, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
    let (th, xd, thd) = (q[1], qd[0], qd[1]);
    let (xdd, thdd) = (qdd[0], qdd[1]);
    let (s, c) = th.sin_cos();
    let mt = p.cart_mass + p.pole_mass;
    let ml = p.pole_mass * p.length;
    let j = p.inertia + p.pole_mass * p.length * p.length;
    let sgn = |v: f64| v / (v.abs() + p.coulomb_smoothing);
    let mut fx = mt * xdd - ml * c * thdd + ml * s * thd * thd + p.cart_friction * xd;
    if p.cart_coulomb > 0.0 {
        fx += p.cart_coulomb * sgn(xd);
    }
    let mut fth = -ml * c * xdd + j * thdd - ml * p.gravity * s + p.pivot_friction * thd;
    if p.pivot_coulomb > 0.0 {
        fth += p.pivot_coulomb * sgn(thd);
    }
    tau[0] = fx;
    tau[1] = fth;
}
