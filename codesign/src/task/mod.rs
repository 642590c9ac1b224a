//! Tasks: the motion a robot is asked to make, as reference trajectories of its joints (or, for
//! linear plants, of its states) over the task's clock `t` in `[0, duration]`.
//!
//! One concept per file: [`Waypoints`] (validated `(t, q)` lists), the three profiles
//! ([`ExpressionProfile`]: a formula in `t`, with exact velocity and acceleration from
//! [`solvers::expr::Taylor2`] numbers; [`MinimumJerk`]: rest-to-rest moves through waypoints in
//! closed form; [`SplineProfile`]: a C2 cubic spline through waypoints or recorded samples,
//! natural or periodic), [`recording`] (references read from files), and here the [`Task`] that
//! puts them on the plant's state.
//!
//! A referenced DoF gets its position and velocity from the profile, and its acceleration for
//! feed-forward (`xdot_ref` at its velocity state); a referenced state of a linear plant gets the
//! profile's value and derivative. Everything else holds the operating point. After the task's
//! duration the reference holds its last pose at rest. Evaluation does not allocate.
//!
//! ```
//! use codesign::task::{ExpressionProfile, Profile, Reference, Target, Task};
//! // a pendulum (states theta, theta_dot) swinging q = 0.3 sin(2 pi t)
//! let swing = Profile::Expression(ExpressionProfile::new("0.3*sin(2*pi*t)").unwrap());
//! let r = Reference { name: "hinge".into(), target: Target::Dof { position: 0, velocity: 1 }, profile: swing };
//! let task = Task::new(2.0, false, vec![0.0, 0.0], vec![r]).unwrap();
//! let (mut x, mut xd) = (vec![0.0; 2], vec![0.0; 2]);
//! task.reference(0.25, &mut x, &mut xd);
//! let w = 2.0 * std::f64::consts::PI;
//! assert!((x[0] - 0.3).abs() < 1e-15 && x[1].abs() < 1e-14); // at the top of the swing
//! assert!((xd[1] + 0.3 * w * w).abs() < 1e-12); // qdd_ref
//! ```

mod error;
mod expression;
mod minimum_jerk;
pub mod recording;
mod spline;
mod waypoints;

pub use error::TaskError;
pub use expression::{ExpressionProfile, VARIABLE};
pub use minimum_jerk::MinimumJerk;
pub use spline::SplineProfile;
pub use waypoints::Waypoints;

use serde::Serialize;

/// A reference profile: `[q, qd, qdd]` as a function of the task's time.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// A formula in `t`.
    Expression(ExpressionProfile),
    /// Minimum-jerk moves through waypoints.
    MinimumJerk(MinimumJerk),
    /// A C2 cubic spline through waypoints or recorded samples.
    Spline(SplineProfile),
}

impl Profile {
    /// `[q, qd, qdd]` at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 3] {
        match self {
            Profile::Expression(p) => p.eval(t),
            Profile::MinimumJerk(p) => p.eval(t),
            Profile::Spline(p) => p.eval(t),
        }
    }

    /// Times where the profile has a knot (waypoints, samples), for checks that sample it.
    pub fn knots(&self) -> &[f64] {
        match self {
            Profile::Expression(_) => &[],
            Profile::MinimumJerk(p) => p.times(),
            Profile::Spline(p) => p.spline().x(),
        }
    }
}

/// What a reference drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// A DoF: its position follows the profile, its velocity the profile's derivative.
    Dof {
        /// Index of the position state.
        position: usize,
        /// Index of the velocity state.
        velocity: usize,
    },
    /// One state of a linear plant.
    State(usize),
}

impl Target {
    /// The states it sets.
    pub fn states(&self) -> Vec<usize> {
        match *self {
            Target::Dof { position, velocity } => vec![position, velocity],
            Target::State(i) => vec![i],
        }
    }
}

/// One referenced joint or state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reference {
    /// The joint's or state's name (as in the problem file).
    pub name: String,
    /// What it drives.
    pub target: Target,
    /// The profile.
    pub profile: Profile,
}

/// A task: references over `[0, duration]` on a plant's state (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Task {
    duration: f64,
    periodic: bool,
    hold: Vec<f64>,
    references: Vec<Reference>,
}

impl Task {
    /// A task of `duration` seconds on a plant whose operating point is `hold` (one entry per
    /// state). Errors: a duration that is not finite and `> 0`, a target outside the state, or
    /// two references that set one state.
    pub fn new(
        duration: f64,
        periodic: bool,
        hold: Vec<f64>,
        references: Vec<Reference>,
    ) -> Result<Task, TaskError> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(TaskError::Duration { duration });
        }
        let n = hold.len();
        let mut owner: Vec<Option<&str>> = vec![None; n];
        for r in &references {
            for s in r.target.states() {
                match owner.get(s) {
                    None => {
                        return Err(TaskError::NoSuchState {
                            name: r.name.clone(),
                            state: s,
                            states: n,
                        });
                    }
                    Some(Some(other)) => {
                        return Err(TaskError::SetTwice {
                            name: r.name.clone(),
                            other: other.to_string(),
                        });
                    }
                    Some(None) => owner[s] = Some(&r.name),
                }
            }
        }
        Ok(Task {
            duration,
            periodic,
            hold,
            references,
        })
    }

    /// The task's duration (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Whether waypoint lists and recordings repeat.
    pub fn periodic(&self) -> bool {
        self.periodic
    }

    /// The references.
    pub fn references(&self) -> &[Reference] {
        &self.references
    }

    /// The operating point every unreferenced state holds.
    pub fn hold(&self) -> &[f64] {
        &self.hold
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.hold.len()
    }

    /// The reference state `x_ref(t)` and its time derivative `xdot_ref(t)` (for a DoF, the
    /// acceleration at its velocity state). Both slices have one entry per state.
    #[inline]
    pub fn reference(&self, t: f64, x_ref: &mut [f64], xdot_ref: &mut [f64]) {
        x_ref.copy_from_slice(&self.hold);
        xdot_ref.fill(0.0);
        let over = t > self.duration;
        let t = t.clamp(0.0, self.duration);
        for r in &self.references {
            let [q, mut qd, mut qdd] = r.profile.eval(t);
            if over {
                (qd, qdd) = (0.0, 0.0);
            }
            match r.target {
                Target::Dof { position, velocity } => {
                    x_ref[position] = q;
                    x_ref[velocity] = qd;
                    xdot_ref[position] = qd;
                    xdot_ref[velocity] = qdd;
                }
                Target::State(i) => {
                    x_ref[i] = q;
                    xdot_ref[i] = qd;
                }
            }
        }
    }

    /// The reference state `x_ref(t)` alone.
    #[inline]
    pub fn state_reference(&self, t: f64, x_ref: &mut [f64]) {
        x_ref.copy_from_slice(&self.hold);
        let over = t > self.duration;
        let t = t.clamp(0.0, self.duration);
        for r in &self.references {
            let [q, qd, _] = r.profile.eval(t);
            match r.target {
                Target::Dof { position, velocity } => {
                    x_ref[position] = q;
                    x_ref[velocity] = if over { 0.0 } else { qd };
                }
                Target::State(i) => x_ref[i] = q,
            }
        }
    }

    /// `x_ref(t)` and `xdot_ref(t)` into a [`ReferencePoint`].
    #[inline]
    pub fn point_at(&self, t: f64, p: &mut ReferencePoint) {
        self.reference(t, &mut p.x, &mut p.xdot);
    }

    /// The state a task's trials start from: `x_ref(0)`.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.nx()];
        self.state_reference(0.0, &mut x);
        x
    }
}

/// A reference sample: the state `x` and its derivative `xdot` (owned buffers, reused).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferencePoint {
    /// `x_ref`.
    pub x: Vec<f64>,
    /// `xdot_ref` (for a DoF: velocity at its position state, acceleration at its velocity
    /// state).
    pub xdot: Vec<f64>,
}

impl ReferencePoint {
    /// A point at rest at `x` (a regulation loop's reference).
    pub fn at_rest(x: &[f64]) -> Self {
        ReferencePoint {
            x: x.to_vec(),
            xdot: vec![0.0; x.len()],
        }
    }
}
