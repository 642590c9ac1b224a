//! A robot read from URDF as a plant: rigid-body dynamics of a fixed-base kinematic tree
//! ([`solvers::rbd`]), held at an operating point by the gravity feed-forward `u0 = g(q0)`.
//!
//! States are the joint positions then velocities, `x = (q, qdot)`, named `<joint>` and
//! `<joint>_dot`, in Pinocchio's joint order; every movable joint is a DoF. The equations of
//! motion are
//!
//! ```text
//! M(q) qdd + C(q, qdot) qdot + g(q) = S u + tau - D qdot - F tanh(qdot / eps)
//! ```
//!
//! with `S` the selection of the actuated joints (one input per actuated joint, a torque or a
//! force), `tau` the generalised forces of components and disturbances (one per DoF), `D` the
//! URDF's `<dynamics damping>` and `F` its `<dynamics friction>` (a Coulomb level smoothed over
//! `eps = coulomb_smoothing`).
//!
//! **Linearisation** about `(x_eq, u_eq)` (exact, by dual-number derivatives; see
//! [`solvers::rbd::aba_derivatives`]): `A = [[0, 1], [dqdd/dq, dqdd/dv]]`, `B = [[0], [M^-1 S]]`,
//! `E = [[0], [M^-1]]`. Viscous damping appears as `-M^-1 D` in the velocity block. Coulomb
//! friction is left out by default, as for the cart-pole: at rest the smooth model's slope
//! `F / eps` is an artefact of the smoothing (a very stiff damper), not a property to design a
//! linear controller on; `coulomb_in_linearisation = true` keeps it. The nonlinear right-hand
//! side always includes it.
//!
//! **Operating point.** The controller acts around `x0 = (q0, 0)` and `u0 = S^T g(q0)`: a loop
//! `u = u0 - K (x - x0)` holds the robot still at `q0`. Unactuated joints must carry no gravity
//! torque at `q0` (or `q0` is no equilibrium). With components fitted (a study's spring or
//! gravity balancer), the feed-forward is the model's holding torque with them:
//! [`UrdfPlant::holding_input`] takes their static torque at `q0` off `u0` at actuated joints
//! (the designer's gravity compensation knows the balancer it fitted), and the linearisation is
//! taken with their torque acting ([`UrdfPlant::linearisation`]'s `tau_eq`).

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::DMatrix;
use serde::Deserialize;
use solvers::rbd::{
    Model, RbdError, Se3, Workspace, aba_derivatives, forward_dynamics, gravity_torque,
    kinetic_energy, potential_energy,
};

use super::{Dof, Linearisation};
use crate::urdf::{BuildOptions, UrdfDoc, UrdfError, UrdfJoint, UrdfRobot, build_robot};

/// Settings of a URDF plant: everything a problem file says about it besides the file.
/// Defaults per field; [`validate`](Self::validate) checks ranges, [`UrdfPlant::from_doc`]
/// checks the names against the robot.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct UrdfPlantSettings {
    /// Actuated joints, one control input each, in this order. Default (`None`): every movable
    /// joint, in DoF order.
    pub actuated: Option<Vec<String>>,
    /// Joint positions of the operating point (rad or m); joints not named are at 0.
    pub operating_point: BTreeMap<String, f64>,
    /// Gravity in the root link's frame (m/s^2). Default `[0, 0, -9.81]`.
    pub gravity: [f64; 3],
    /// Joints frozen at a position: they become fixed (no DoF, no states). Default none.
    pub locked: BTreeMap<String, f64>,
    /// Opt-in: the actuated joints' `<limit effort>` as input saturation
    /// ([`UrdfPlant::input_saturation`]). Default `false`.
    pub effort_limits: bool,
    /// Opt-in: `<limit lower upper>` as state limits ([`UrdfPlant::state_limits`]); the
    /// operating point must then lie inside them. Default `false`.
    pub position_limits: bool,
    /// Velocity scale `eps` of the smooth Coulomb friction `tanh(qdot / eps)` (rad/s or m/s).
    /// Default `0.01`.
    pub coulomb_smoothing: f64,
    /// Keep the Coulomb term's slope at the operating point in the linearisation. Default
    /// `false` (see the module docs).
    pub coulomb_in_linearisation: bool,
    /// The feed-forward is the model's holding torque with the study's components fitted: a
    /// component's static torque at the operating point comes off `u0` at its joint when that
    /// joint is actuated ([`UrdfPlant::holding_input`]). Default `true`.
    pub feedforward_includes_components: bool,
    /// A point mass carried by a link (`plant.payload`). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload: Option<crate::urdf::Payload>,
}

impl Default for UrdfPlantSettings {
    fn default() -> Self {
        UrdfPlantSettings {
            actuated: None,
            operating_point: BTreeMap::new(),
            gravity: [0.0, 0.0, -9.81],
            locked: BTreeMap::new(),
            effort_limits: false,
            position_limits: false,
            coulomb_smoothing: solvers::rbd::DEFAULT_COULOMB_SMOOTHING,
            coulomb_in_linearisation: false,
            feedforward_includes_components: true,
            payload: None,
        }
    }
}

impl UrdfPlantSettings {
    /// Checks values that need no robot: finite numbers, `coulomb_smoothing > 0`, no
    /// duplicated or empty `actuated` list. Errors name the key (`file` is for the message).
    pub fn validate(&self, file: &Path) -> Result<(), UrdfError> {
        let bad = |key: String, message: String| UrdfError::Setting {
            file: file.to_path_buf(),
            key,
            message,
        };
        if !self.gravity.iter().all(|g| g.is_finite()) {
            return Err(bad("gravity".into(), "must be three finite numbers".into()));
        }
        if !(self.coulomb_smoothing.is_finite() && self.coulomb_smoothing > 0.0) {
            return Err(bad(
                "coulomb_smoothing".into(),
                format!("{} must be finite and > 0", self.coulomb_smoothing),
            ));
        }
        for (key, map) in [
            ("operating_point", &self.operating_point),
            ("locked", &self.locked),
        ] {
            for (j, v) in map {
                if !v.is_finite() {
                    return Err(bad(format!("{key}.{j}"), format!("{v} is not finite")));
                }
            }
        }
        if let Some(p) = &self.payload {
            p.validate(file)?;
        }
        if let Some(list) = &self.actuated {
            if list.is_empty() {
                return Err(bad("actuated".into(), "names no joint".into()));
            }
            for (i, a) in list.iter().enumerate() {
                if list[..i].contains(a) {
                    return Err(bad("actuated".into(), format!("\"{a}\" is listed twice")));
                }
            }
        }
        Ok(())
    }
}

/// A state limit from a joint's `<limit lower upper>`.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfStateLimit {
    /// State index (the joint's position).
    pub state: usize,
    /// State name.
    pub name: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// A URDF robot as a plant.
#[derive(Debug, Clone)]
pub struct UrdfPlant {
    // Boxed: keeps `Plant` small (the hot path reads `robot.model` through one pointer).
    robot: Box<UrdfRobot>,
    /// The model the linearisation differentiates (Coulomb friction removed unless kept).
    lin_model: Option<Box<Model>>,
    settings: Box<UrdfPlantSettings>,
    actuated: Vec<usize>,
    inputs: Vec<String>,
    q0: Vec<f64>,
    g0: Vec<f64>,
    u0: Vec<f64>,
    /// State names `<joint>` then `<joint>_dot`.
    pub states: Vec<String>,
    /// One DoF per movable joint.
    pub dofs: Vec<Dof>,
}

/// The canonical content of a URDF plant (what the simulation cache hashes): every number of
/// the dynamics model the file gave — so a changed file changes the key — and the settings.
impl serde::Serialize for UrdfPlant {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let m = &self.robot.model;
        let joints: Vec<_> = m
            .joints()
            .iter()
            .zip(m.inertias())
            .map(|(j, i)| {
                (
                    &j.name,
                    matches!(j.kind, solvers::rbd::JointKind::Revolute),
                    j.axis.as_slice(),
                    j.placement.rot.as_slice(),
                    j.placement.trans.as_slice(),
                    j.parent,
                    (j.friction.damping, j.friction.coulomb),
                    (i.mass, i.h.as_slice(), i.i_o.as_slice()),
                )
            })
            .collect();
        let mut st = ser.serialize_struct("UrdfPlant", 6)?;
        st.serialize_field("joints", &joints)?;
        st.serialize_field("gravity", m.gravity().as_slice())?;
        st.serialize_field("settings", &*self.settings)?;
        st.serialize_field("actuated", &self.actuated)?;
        st.serialize_field("q0", &self.q0)?;
        st.serialize_field("u0", &self.u0)?;
        st.end()
    }
}

/// Per-thread scratch for the right-hand side (`Plant::rhs` takes `&self` and runs on many
/// threads): grown once per thread, then reused without allocation.
struct Scratch {
    ws: Workspace<f64>,
    tau: Vec<f64>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch {
        ws: Workspace::new(0),
        tau: Vec::new(),
    });
}

impl UrdfPlant {
    /// Reads a URDF file and builds the plant.
    pub fn load(path: &Path, settings: UrdfPlantSettings) -> Result<Self, UrdfError> {
        Self::from_doc(&UrdfDoc::read(path)?, settings)
    }

    /// Builds the plant from a parsed URDF: validates the settings, locks joints, resolves
    /// names, and computes the gravity feed-forward at the operating point.
    pub fn from_doc(doc: &UrdfDoc, settings: UrdfPlantSettings) -> Result<Self, UrdfError> {
        let file = doc.file.clone();
        settings.validate(&file)?;
        let opts = BuildOptions {
            locked: settings.locked.clone(),
            gravity: settings.gravity,
            coulomb_smoothing: settings.coulomb_smoothing,
            payload: settings.payload.clone(),
        };
        let robot = build_robot(doc, &opts)?;
        let n = robot.joints.len();
        if n == 0 {
            return Err(UrdfError::Setting {
                file,
                key: "locked".into(),
                message: "the robot has no movable joint left".into(),
            });
        }
        let resolve = |key: &str, name: &str| {
            robot.joint_index(name).ok_or_else(|| {
                let e = crate::urdf::build::unknown_joint(doc, key, name);
                match (&e, settings.locked.contains_key(name)) {
                    (UrdfError::UnknownJoint { .. }, true) => UrdfError::Setting {
                        file: doc.file.clone(),
                        key: format!("{key}.{name}"),
                        message: "the joint is locked".into(),
                    },
                    _ => e,
                }
            })
        };
        let actuated: Vec<usize> = match &settings.actuated {
            None => (0..n).collect(),
            Some(list) => list
                .iter()
                .map(|a| resolve("actuated", a))
                .collect::<Result<_, _>>()?,
        };
        let mut q0 = vec![0.0; n];
        for (name, &v) in &settings.operating_point {
            q0[resolve("operating_point", name)?] = v;
        }
        if settings.position_limits {
            check_inside_limits(&robot, &q0)?;
        }
        let mut ws = Workspace::new(n);
        let mut g0 = vec![0.0; n];
        gravity_torque(&robot.model, &mut ws, &q0, &mut g0);
        check_equilibrium(&robot, &q0, &actuated, &g0)?;
        // The mass matrix must be positive definite at q0 (a body without mass or inertia about
        // its joint axis would make the dynamics singular).
        aba_derivatives(&robot.model, &q0, &vec![0.0; n], &g0).map_err(|source| {
            UrdfError::Model {
                file: file.clone(),
                source,
            }
        })?;
        let u0 = actuated.iter().map(|&i| g0[i]).collect();
        let inputs = actuated
            .iter()
            .map(|&i| robot.joints[i].name.clone())
            .collect();
        let (states, dofs) = names(&robot);
        let lin_model = (robot.model.has_coulomb() && !settings.coulomb_in_linearisation)
            .then(|| Box::new(robot.model.without_coulomb()));
        Ok(UrdfPlant {
            robot: Box::new(robot),
            lin_model,
            settings: Box::new(settings),
            actuated,
            inputs,
            q0,
            g0,
            u0,
            states,
            dofs,
        })
    }

    /// Number of states `2 nv`.
    pub fn nx(&self) -> usize {
        2 * self.robot.joints.len()
    }

    /// Number of inputs (actuated joints).
    pub fn nu(&self) -> usize {
        self.actuated.len()
    }

    /// The robot: model and joints (with their URDF limits) in DoF order.
    pub fn robot(&self) -> &UrdfRobot {
        &self.robot
    }

    /// The dynamics model.
    pub fn model(&self) -> &Model {
        &self.robot.model
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &UrdfPlantSettings {
        &self.settings
    }

    /// Names of the inputs (the actuated joints), in input order.
    pub fn inputs(&self) -> &[String] {
        &self.inputs
    }

    /// DoF index of each input.
    pub fn actuated(&self) -> &[usize] {
        &self.actuated
    }

    /// Joint positions `q0` of the operating point.
    pub fn operating_point(&self) -> &[f64] {
        &self.q0
    }

    /// The operating state `x0 = (q0, 0)`.
    pub fn equilibrium(&self) -> Vec<f64> {
        let mut x = self.q0.clone();
        x.resize(self.nx(), 0.0);
        x
    }

    /// The gravity feed-forward `u0 = S^T g(q0)`, one entry per input: the inputs that hold
    /// the robot still at `q0`.
    pub fn u0(&self) -> &[f64] {
        &self.u0
    }

    /// The full generalised gravity `g(q0)`, one entry per DoF.
    pub fn gravity_at_operating_point(&self) -> &[f64] {
        &self.g0
    }

    /// Input saturation from the actuated joints' `<limit effort>`, when `effort_limits` is
    /// on: `Ok(None)` when off, an error naming the joint when one has no usable effort limit.
    pub fn input_saturation(&self) -> Result<Option<Vec<f64>>, UrdfError> {
        if !self.settings.effort_limits {
            return Ok(None);
        }
        self.actuated
            .iter()
            .map(|&i| {
                let j = &self.robot.joints[i];
                j.effort_limit()
                    .ok_or_else(|| self.limit_error(j, "effort_limits", "effort > 0"))
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    /// State limits from `<limit lower upper>`, when `position_limits` is on (empty when off).
    /// Continuous joints and joints whose file gives no range (`lower >= upper`) have none.
    pub fn state_limits(&self) -> Vec<UrdfStateLimit> {
        if !self.settings.position_limits {
            return Vec::new();
        }
        self.robot
            .joints
            .iter()
            .enumerate()
            .filter_map(|(i, j)| {
                j.position_limits().map(|(lo, hi)| UrdfStateLimit {
                    state: i,
                    name: self.states[i].clone(),
                    lo,
                    hi,
                })
            })
            .collect()
    }

    fn limit_error(&self, j: &UrdfJoint, key: &str, what: &str) -> UrdfError {
        UrdfError::Setting {
            file: self.robot.file.clone(),
            key: key.into(),
            message: format!(
                "<joint name=\"{}\"> (line {}) has no <limit {what}>",
                j.name, j.line
            ),
        }
    }

    /// `dx = f(x, u, tau)`; `tau` has one entry per DoF (missing entries are 0). Does not
    /// allocate once the calling thread has run it on a robot this large.
    #[inline]
    pub fn rhs(&self, x: &[f64], u: &[f64], tau: &[f64], dx: &mut [f64]) {
        let n = self.robot.joints.len();
        let (q, v) = x.split_at(n);
        let (dq, dv) = dx.split_at_mut(n);
        dq.copy_from_slice(v);
        SCRATCH.with(|s| {
            let s = &mut *s.borrow_mut();
            if s.tau.len() < n {
                s.tau.resize(n, 0.0);
            }
            let total = &mut s.tau[..n];
            total.fill(0.0);
            for (t, &ti) in total.iter_mut().zip(tau) {
                *t = ti;
            }
            for (&i, &ui) in self.actuated.iter().zip(u) {
                total[i] += ui;
            }
            forward_dynamics(&self.robot.model, &mut s.ws, q, v, total, dv);
        });
    }

    /// The feed-forward that holds the robot at its operating point when the generalised forces
    /// `tau_eq` (one per DoF: the components' static torques there) act besides gravity:
    /// `u_ref - S^T tau_eq` with `feedforward_includes_components` (the default), `u_ref`
    /// otherwise. A component at an unactuated joint cannot be compensated: it moves the
    /// equilibrium.
    pub fn holding_input(&self, u_ref: &[f64], tau_eq: &[f64]) -> Vec<f64> {
        let mut u = u_ref.to_vec();
        if self.settings.feedforward_includes_components {
            for (uk, &j) in u.iter_mut().zip(&self.actuated) {
                *uk -= tau_eq.get(j).copied().unwrap_or(0.0);
            }
        }
        u
    }

    /// Exact linearisation about `(x_eq, u_eq)` with the generalised forces `tau_eq` (one per
    /// DoF, missing entries 0) acting: the accelerations they cause enter `dqdd/dq` through
    /// `dM^-1/dq` unless the total torque balances gravity.
    pub fn linearisation(
        &self,
        x_eq: &[f64],
        u_eq: &[f64],
        tau_eq: &[f64],
    ) -> Result<Linearisation, RbdError> {
        let n = self.robot.joints.len();
        let m = self.nu();
        let (q, v) = x_eq.split_at(n);
        let mut tau = vec![0.0; n];
        for (t, &ti) in tau.iter_mut().zip(tau_eq) {
            *t = ti;
        }
        for (&i, &ui) in self.actuated.iter().zip(u_eq) {
            tau[i] += ui;
        }
        let model = self.lin_model.as_deref().unwrap_or(&self.robot.model);
        let d = aba_derivatives(model, q, v, &tau)?;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        let mut b = DMatrix::zeros(2 * n, m);
        let mut e = DMatrix::zeros(2 * n, n);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = d.ddq_dq[(i, j)];
                a[(n + i, n + j)] = d.ddq_dv[(i, j)];
                e[(n + i, j)] = d.minv[(i, j)];
            }
            for (k, &j) in self.actuated.iter().enumerate() {
                b[(n + i, k)] = d.minv[(i, j)];
            }
        }
        Ok(Linearisation { a, b, e })
    }

    /// Total mechanical energy (kinetic + gravitational; zero potential at the root origin).
    pub fn energy(&self, x: &[f64]) -> f64 {
        let n = self.robot.joints.len();
        let mut ws = Workspace::new(n);
        let (q, v) = x.split_at(n);
        kinetic_energy(&self.robot.model, &mut ws, q, v)
            + potential_energy(&self.robot.model, &mut ws, q)
    }
}

/// State names and DoFs of a robot.
fn names(robot: &UrdfRobot) -> (Vec<String>, Vec<Dof>) {
    let n = robot.joints.len();
    let mut states: Vec<String> = robot.joints.iter().map(|j| j.name.clone()).collect();
    states.extend(robot.joints.iter().map(|j| format!("{}_dot", j.name)));
    let dofs = robot
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| Dof {
            name: j.name.clone(),
            position: i,
            velocity: n + i,
            accepts_force: true,
            angular: j.angular(),
        })
        .collect();
    (states, dofs)
}

/// With `position_limits` on, `q0` must lie within every joint's range.
fn check_inside_limits(robot: &UrdfRobot, q0: &[f64]) -> Result<(), UrdfError> {
    for (j, &q) in robot.joints.iter().zip(q0) {
        if let Some((lo, hi)) = j.position_limits()
            && !(lo < q && q < hi)
        {
            return Err(UrdfError::Setting {
                file: robot.file.clone(),
                key: format!("operating_point.{}", j.name),
                message: format!("{q} is outside the joint's limits ({lo}, {hi}) or on one"),
            });
        }
    }
    Ok(())
}

/// Relative tolerance of `check_equilibrium`: a fraction of the robot's gravity moment scale
/// `|g| sum_i m_i |c_i|` (masses times centre-of-mass distances from the root at `q0`). CAD
/// exports put centres of mass microns off their axes; that should not make an upright
/// pendulum "no equilibrium".
pub const EQUILIBRIUM_TOLERANCE: f64 = 1e-4;

/// Unactuated joints must carry no gravity torque at the operating point (up to
/// [`EQUILIBRIUM_TOLERANCE`] of the gravity moment scale).
fn check_equilibrium(
    robot: &UrdfRobot,
    q0: &[f64],
    actuated: &[usize],
    g0: &[f64],
) -> Result<(), UrdfError> {
    let scale = gravity_moment_scale(&robot.model, q0);
    for (i, j) in robot.joints.iter().enumerate() {
        if !actuated.contains(&i) && g0[i].abs() > EQUILIBRIUM_TOLERANCE * scale {
            return Err(UrdfError::Setting {
                file: robot.file.clone(),
                key: "operating_point".into(),
                message: format!(
                    "not an equilibrium: joint \"{}\" is not actuated and carries a gravity \
                     torque of {:.6} there (actuate it, lock it, or move the operating point)",
                    j.name, g0[i]
                ),
            });
        }
    }
    Ok(())
}

/// `|g| sum_i m_i |c_i|` at `q`, centres of mass in the root frame.
fn gravity_moment_scale(model: &Model, q: &[f64]) -> f64 {
    let mut world: Vec<Se3<f64>> = Vec::with_capacity(model.nv());
    let mut sum = 0.0;
    for (i, joint) in model.joints().iter().enumerate() {
        let local = joint.local_placement(q[i]);
        let w = joint.parent.map_or(local, |p| world[p] * local);
        // The first moment about the root origin: m |c| = |h_world|.
        sum += w.act_inertia(&model.inertias()[i]).h.norm();
        world.push(w);
    }
    model.gravity().norm() * sum
}
