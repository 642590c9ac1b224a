//! The kinematic tree: joints (revolute or prismatic about an axis, behind a fixed placement in
//! the parent body) and the rigid inertia of the body each joint moves. Fixed joints do not
//! exist in the model: [`ModelBuilder`] merges a body behind a fixed joint into its parent.

use nalgebra::{Matrix3, Vector3};

use super::{Motion, RbdError, Real, RigidInertia, Se3};

/// What a joint lets its child body do relative to the parent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation by `q` (rad) about the axis (a revolute joint with or without limits).
    Revolute,
    /// Translation by `q` (m) along the axis.
    Prismatic,
}

/// Passive joint torque `tau = -damping * qdot - coulomb * tanh(qdot / smoothing)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointFriction {
    /// Viscous coefficient `d >= 0` (N m s/rad or N s/m).
    pub damping: f64,
    /// Coulomb level `f >= 0` (N m or N).
    pub coulomb: f64,
}

/// One joint of the tree and the body it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name (for messages).
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis, in the joint frame.
    pub axis: Vector3<f64>,
    /// Placement of the joint frame (at `q = 0`) in the parent body's frame.
    pub placement: Se3<f64>,
    /// Index of the parent body (the body of an earlier joint), or `None` for the fixed base.
    pub parent: Option<usize>,
    /// Passive friction.
    pub friction: JointFriction,
}

impl Joint {
    /// The joint's own motion `X_J(q)`: rotation about or translation along the axis.
    #[inline]
    pub fn motion<T: Real>(&self, q: T) -> Se3<T> {
        let k = self.axis.map(T::from_f64);
        match self.kind {
            JointKind::Revolute => {
                // Rodrigues: R = 1 + s [k] + (1 - c) [k]^2.
                let (s, c) = q.sin_cos();
                let kx = super::spatial::skew(&k);
                let rot = Matrix3::identity() + kx * s + kx * kx * (T::one() - c);
                Se3::new(rot, Vector3::zeros())
            }
            JointKind::Prismatic => Se3::new(Matrix3::identity(), k * q),
        }
    }

    /// Placement of the child body in the parent body at position `q`: `placement * X_J(q)`.
    #[inline]
    pub fn local_placement<T: Real>(&self, q: T) -> Se3<T> {
        Se3::<T>::lift(&self.placement) * self.motion(q)
    }

    /// The motion subspace `S` (a unit-rate motion of the child, in the child frame).
    #[inline]
    pub fn subspace<T: Real>(&self) -> Motion<T> {
        let k = self.axis.map(T::from_f64);
        match self.kind {
            JointKind::Revolute => Motion::new(Vector3::zeros(), k),
            JointKind::Prismatic => Motion::new(k, Vector3::zeros()),
        }
    }
}

/// A fixed-base kinematic tree with one degree of freedom per joint, in topological order
/// (every joint's parent comes before it). DoF `i` is joint `i` and moves body `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    joints: Vec<Joint>,
    inertias: Vec<RigidInertia<f64>>,
    gravity: Vector3<f64>,
    coulomb_smoothing: f64,
}

/// Default velocity scale of the smooth Coulomb friction `tanh(qdot / smoothing)` (rad/s or m/s).
pub const DEFAULT_COULOMB_SMOOTHING: f64 = 1e-2;

impl Model {
    /// Number of degrees of freedom (= joints = moving bodies).
    #[inline]
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    /// The joints, in DoF order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The rigid inertia of each moving body in its own frame (merged bodies included).
    pub fn inertias(&self) -> &[RigidInertia<f64>] {
        &self.inertias
    }

    /// Gravity acceleration in the base frame (m/s^2).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Index of the joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The same model under another gravity vector.
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Result<Self, RbdError> {
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(RbdError::NonFinite {
                what: "gravity".into(),
            });
        }
        self.gravity = gravity;
        Ok(self)
    }

    /// Velocity scale of the smooth Coulomb friction.
    pub fn coulomb_smoothing(&self) -> f64 {
        self.coulomb_smoothing
    }

    /// The same model with another Coulomb smoothing scale (`> 0`).
    pub fn with_coulomb_smoothing(mut self, smoothing: f64) -> Result<Self, RbdError> {
        if !(smoothing.is_finite() && smoothing > 0.0) {
            return Err(RbdError::InvalidParameter {
                what: "coulomb smoothing".into(),
                message: format!("{smoothing} must be finite and > 0"),
            });
        }
        self.coulomb_smoothing = smoothing;
        Ok(self)
    }

    /// The same model without Coulomb friction (viscous damping kept).
    pub fn without_coulomb(&self) -> Model {
        let mut m = self.clone();
        for j in &mut m.joints {
            j.friction.coulomb = 0.0;
        }
        m
    }

    /// Whether any joint has Coulomb friction.
    pub fn has_coulomb(&self) -> bool {
        self.joints.iter().any(|j| j.friction.coulomb > 0.0)
    }

    /// Passive joint torques `-d qdot - f tanh(qdot / smoothing)` into `out` (length `nv`).
    #[inline]
    pub fn passive_torque(&self, v: &[f64], out: &mut [f64]) {
        let s = self.coulomb_smoothing;
        for ((o, j), &vi) in out.iter_mut().zip(&self.joints).zip(v) {
            let fr = j.friction;
            let mut t = -fr.damping * vi;
            if fr.coulomb > 0.0 {
                t -= fr.coulomb * (vi / s).tanh();
            }
            *o = t;
        }
    }

    /// Slope `d(passive torque_i)/d(qdot_i)` (the passive torque is diagonal in `qdot`):
    /// `-d - (f / smoothing) (1 - tanh^2(qdot / smoothing))`.
    pub fn passive_torque_slope(&self, v: &[f64], out: &mut [f64]) {
        let s = self.coulomb_smoothing;
        for ((o, j), &vi) in out.iter_mut().zip(&self.joints).zip(v) {
            let fr = j.friction;
            let th = (vi / s).tanh();
            *o = -fr.damping - fr.coulomb / s * (1.0 - th * th);
        }
    }
}

/// Where a body or joint attaches: a moving body (or the base) and a fixed offset in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    body: Option<usize>,
    placement: Se3<f64>,
}

impl Frame {
    /// The base frame.
    pub fn base() -> Frame {
        Frame {
            body: None,
            placement: Se3::identity(),
        }
    }

    /// The moving body this frame is fixed to (`None`: the base).
    pub fn body(&self) -> Option<usize> {
        self.body
    }

    /// Placement of this frame in its body's frame.
    pub fn placement(&self) -> &Se3<f64> {
        &self.placement
    }

    /// The frame behind a fixed joint with placement `m` in this frame (the fixed joint's
    /// child is merged into this frame's body).
    pub fn fixed(&self, m: &Se3<f64>) -> Frame {
        Frame {
            body: self.body,
            placement: self.placement * *m,
        }
    }
}

/// Builds a [`Model`] body by body, merging bodies behind fixed joints into their parents
/// (as Pinocchio does when it reads a URDF).
#[derive(Debug, Clone)]
pub struct ModelBuilder {
    joints: Vec<Joint>,
    inertias: Vec<RigidInertia<f64>>,
    gravity: Vector3<f64>,
}

impl Default for ModelBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl ModelBuilder {
    /// An empty tree with gravity `(0, 0, -9.81)`.
    pub fn new() -> Self {
        ModelBuilder {
            joints: Vec::new(),
            inertias: Vec::new(),
            gravity: Vector3::new(0.0, 0.0, -9.81),
        }
    }

    /// Number of joints added so far.
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    /// Adds a joint behind `parent` with placement `placement` in `parent`'s frame, moving a new
    /// (so far massless) body. Returns the new body's frame. The axis is normalised.
    pub fn add_joint(
        &mut self,
        parent: &Frame,
        name: impl Into<String>,
        kind: JointKind,
        placement: Se3<f64>,
        axis: Vector3<f64>,
        friction: JointFriction,
    ) -> Result<Frame, RbdError> {
        let name = name.into();
        if let Some(b) = parent.body
            && b >= self.joints.len()
        {
            return Err(RbdError::InvalidParent { joint: name });
        }
        let finite = placement
            .rot
            .iter()
            .chain(placement.trans.iter())
            .chain(axis.iter());
        if !finite.copied().all(f64::is_finite) {
            return Err(RbdError::NonFinite {
                what: format!("joint {name}: placement or axis"),
            });
        }
        let norm = axis.norm();
        if norm < 1e-12 {
            return Err(RbdError::ZeroAxis { joint: name });
        }
        for (what, v) in [
            ("damping", friction.damping),
            ("friction", friction.coulomb),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RbdError::InvalidParameter {
                    what: format!("joint {name}: {what}"),
                    message: format!("{v} must be finite and >= 0"),
                });
            }
        }
        self.joints.push(Joint {
            name,
            kind,
            axis: axis / norm,
            placement: parent.placement * placement,
            parent: parent.body,
            friction,
        });
        self.inertias.push(RigidInertia::zero());
        Ok(Frame {
            body: Some(self.joints.len() - 1),
            placement: Se3::identity(),
        })
    }

    /// Adds a rigid inertia given in frame `at` to that frame's body. Inertia on the base is
    /// dropped (the base does not move).
    pub fn add_inertia(&mut self, at: &Frame, inertia: &RigidInertia<f64>) -> Result<(), RbdError> {
        let finite = std::iter::once(inertia.mass)
            .chain(inertia.h.iter().copied())
            .chain(inertia.i_o.iter().copied());
        if !finite.clone().all(f64::is_finite) {
            return Err(RbdError::NonFinite {
                what: "body inertia".into(),
            });
        }
        if inertia.mass < 0.0 {
            return Err(RbdError::InvalidParameter {
                what: "body mass".into(),
                message: format!("{} must be >= 0", inertia.mass),
            });
        }
        match at.body {
            None => {}
            Some(b) if b < self.inertias.len() => {
                self.inertias[b] += at.placement.act_inertia(inertia);
            }
            Some(_) => {
                return Err(RbdError::InvalidParent {
                    joint: "(inertia frame)".into(),
                });
            }
        }
        Ok(())
    }

    /// Sets gravity (m/s^2, base frame).
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> Self {
        self.gravity = gravity;
        self
    }

    /// The finished model.
    pub fn build(self) -> Result<Model, RbdError> {
        let model = Model {
            joints: self.joints,
            inertias: self.inertias,
            gravity: Vector3::zeros(),
            coulomb_smoothing: DEFAULT_COULOMB_SMOOTHING,
        };
        model.with_gravity(self.gravity)
    }
}
