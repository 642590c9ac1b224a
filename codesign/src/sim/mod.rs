//! Closed-loop trials: one simulation of plant + fixed controller + physical adaptation under one
//! disturbance, with optional sensor noise, onto a fixed output grid.
//!
//! [`Prepared`] holds everything that does not change between trials of one candidate (the
//! discretised matrices of the exact path, the integrator settings), so that a sweep prepares
//! once per parameter value and runs every (disturbance, trial) pair against it.
//!
//! Three integration paths, picked by [`Method::Auto`]:
//! - **exact**: plant, adaptation and feedback are linear (no saturation, or a sampled controller
//!   whose input is held between samples): the zero-order-hold discretisation
//!   `x_{k+1} = Phi x_k + Gamma w_k` is exact on the output grid (pulse inputs are exact when
//!   their edges fall on the grid, averaged over the step otherwise);
//! - **dopri5**: continuous-time feedback on a nonlinear loop, adaptive Dormand-Prince with the
//!   pulse edges as breakpoints and the limits as stop events located in time;
//! - **rosenbrock** (only when asked for, `method = "rosenbrock"`): continuous-time feedback on a
//!   stiff nonlinear loop, adaptive Rosenbrock Rodas5P with the same breakpoints and stop
//!   events;
//! - **rk4**: sampled-data feedback on a nonlinear loop: fixed-step RK4 sub-steps between samples
//!   with the input held (zero-order hold).

mod disturbance;
mod exact;
mod loop_jacobian;
pub use exact::effective_linear;
pub(crate) use exact::interior_edges;
mod noise;
mod nonlinear;
mod sensitivity;
mod tracking;
pub use sensitivity::{ParamDirection, TrialSensitivity};
pub use tracking::{InputStats, input_stats, tracks, tracks_law};

pub use disturbance::{Disturbance, Pulse};
pub use noise::{GOLDEN, NoiseModel, StateNoise, mix64, splitmix64, trial_seed};

use nalgebra::DMatrix;

use crate::component_law::AppliedForce;
use crate::control::Controller;
use crate::plant::Plant;

/// How to integrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Exact discretisation where the loop is linear, otherwise Dormand-Prince (continuous
    /// feedback) or RK4 (sampled feedback).
    Auto,
    /// Exact zero-order-hold discretisation (linear loops only).
    Exact,
    /// Adaptive Dormand-Prince 5(4).
    Dopri5,
    /// Adaptive Rosenbrock Rodas5P (order 5(4), L-stable, stiffly accurate; a fresh
    /// finite-difference Jacobian per step; [`solvers::ode::Rosenbrock`]) for a stiff
    /// continuous loop: steps sized by accuracy where a fast closed-loop mode (a large
    /// derivative gain on a light link) holds Dormand-Prince to its stability bound.
    Rosenbrock,
    /// Fixed-step RK4 with `substeps` steps per output interval.
    Rk4,
}

/// Simulation settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimSettings {
    /// Final time (s).
    pub horizon: f64,
    /// Output grid step (s); also the control period unless the controller has its own.
    pub dt: f64,
    /// Integration path.
    pub method: Method,
    /// Dormand-Prince relative tolerance.
    pub rtol: f64,
    /// Dormand-Prince absolute tolerance.
    pub atol: f64,
    /// RK4 sub-steps per output interval.
    pub substeps: usize,
    /// Dormand-Prince step-count guard.
    pub max_steps: usize,
    /// A trial whose state leaves `|x_i| <= divergence` (or turns non-finite) has diverged.
    pub divergence: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            horizon: 4.0,
            dt: 0.002,
            method: Method::Auto,
            rtol: 1e-8,
            atol: 1e-10,
            substeps: 1,
            max_steps: 200_000,
            divergence: 1e6,
        }
    }
}

impl SimSettings {
    /// Most output samples of one trial (`horizon / dt + 1`).
    pub const MAX_SAMPLES: usize = 10_000_000;
    /// Most RK4 sub-steps per output step.
    pub const MAX_SUBSTEPS: usize = 1000;

    /// Checks every setting (the one definition of their limits; the problem loader reports
    /// the same limits with file locations).
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(setting("simulation.dt", "must be finite and > 0"));
        }
        if !(self.horizon.is_finite() && self.horizon >= self.dt) {
            return Err(setting(
                "simulation.horizon",
                "must be finite and at least one dt",
            ));
        }
        if self.n_samples() > Self::MAX_SAMPLES {
            return Err(setting(
                "simulation",
                format!(
                    "horizon / dt is too large (over {:e} samples)",
                    Self::MAX_SAMPLES as f64
                ),
            ));
        }
        if !(self.rtol > 0.0 && self.rtol < 1.0 && self.atol > 0.0) {
            return Err(setting("simulation.rtol", "need 0 < rtol < 1 and atol > 0"));
        }
        if self.substeps == 0 || self.substeps > Self::MAX_SUBSTEPS {
            return Err(setting(
                "simulation.substeps",
                format!("must be 1 to {}", Self::MAX_SUBSTEPS),
            ));
        }
        if !(self.divergence.is_finite() && self.divergence > 0.0) {
            return Err(setting("simulation.divergence", "must be finite and > 0"));
        }
        Ok(())
    }

    /// Number of output samples `0, dt, ..., horizon`.
    pub fn n_samples(&self) -> usize {
        // `as` saturates (a horizon / dt past usize::MAX); the sum must too.
        ((self.horizon / self.dt + 1e-9).floor() as usize).saturating_add(1)
    }

    /// The output grid.
    pub fn grid(&self) -> Vec<f64> {
        (0..self.n_samples()).map(|i| i as f64 * self.dt).collect()
    }
}

/// Kind of a state limit, for the failure reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitKind {
    /// A travel limit (the cart's rail).
    Rail,
    /// An angle limit (the pendulum fell).
    Angle,
    /// Any other state bound.
    State,
}

/// A feasibility bound `lo < x_i < hi`; leaving it ends the trial as failed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StateLimit {
    /// State index.
    pub state: usize,
    /// State name (for the reason).
    pub name: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// What the limit means.
    pub kind: LimitKind,
}

/// Why a trial failed.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FailReason {
    /// A state left its bound.
    Limit {
        /// The state's name.
        state: String,
        /// The bound's kind.
        kind: LimitKind,
    },
    /// The state grew past the divergence threshold or became non-finite.
    Diverged,
    /// The integrator stopped before the horizon.
    Integrator(IntegratorStop),
    /// A pulse pushes a DoF the exact path's discretisation was not prepared for
    /// ([`LoopSpec::pushed`]): a loop prepared for other disturbances than it runs.
    UnpreparedPulse {
        /// The DoF's index.
        dof: usize,
    },
    /// A component's force was not a finite number (an expression outside its domain, a table
    /// queried outside its range without `extrapolate`): the law's own diagnosis.
    Force {
        /// The DoF the component acts at.
        dof: String,
        /// Why the force is undefined there ([`crate::component_law::ForceLaw::diagnose`]).
        message: String,
    },
}

impl std::fmt::Display for FailReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FailReason::Limit { state, kind } => match kind {
                LimitKind::Rail => write!(f, "rail limit ({state})"),
                LimitKind::Angle => write!(f, "angle limit ({state})"),
                LimitKind::State => write!(f, "state limit ({state})"),
            },
            FailReason::Diverged => write!(f, "diverged"),
            FailReason::Integrator(m) => write!(f, "integrator: {m}"),
            FailReason::UnpreparedPulse { dof } => write!(
                f,
                "a pulse pushes DoF {dof}, which the exact path was not prepared for"
            ),
            FailReason::Force { dof, message } => write!(f, "undefined force at {dof}: {message}"),
        }
    }
}

/// Why the integrator stopped a trial before the horizon (from [`solvers::ode::OdeStatus`] and
/// [`solvers::ode::OdeError`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum IntegratorStop {
    /// The step-count guard (`simulation.max_steps`) was reached.
    MaxSteps,
    /// The step size fell below the round-off level of the time (a singularity, or a very
    /// stiff loop).
    StepSizeTooSmall,
    /// The loop has no state to integrate.
    EmptyState,
    /// The integrator refused its input (the solver's [`solvers::ode::OdeError`], in words).
    Refused(String),
}

impl std::fmt::Display for IntegratorStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IntegratorStop::MaxSteps => write!(f, "step-count guard reached"),
            IntegratorStop::StepSizeTooSmall => write!(f, "step size too small"),
            IntegratorStop::EmptyState => write!(f, "empty state"),
            IntegratorStop::Refused(m) => write!(f, "{m}"),
        }
    }
}

/// How a trial ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum TrialStatus {
    /// Reached the horizon inside every limit.
    Completed,
    /// Failed at time `t`.
    Failed {
        /// Why.
        reason: FailReason,
        /// When (s).
        t: f64,
    },
}

impl TrialStatus {
    /// True when the trial completed.
    pub fn is_ok(&self) -> bool {
        matches!(self, TrialStatus::Completed)
    }
}

/// The running cost `e^T Gamma e + u^T gamma u`, `e = x - x*`, that a nonlinear loop integrates
/// as extra states of its integrator (the exact path's cost is formed from the trial instead:
/// [`crate::cost::WindowModel`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunningCost {
    /// Gamma (`n x n`).
    pub gamma_x: DMatrix<f64>,
    /// gamma (`m x m`).
    pub gamma_u: DMatrix<f64>,
    /// x*.
    pub reference: Vec<f64>,
}

impl RunningCost {
    /// `(e^T Gamma e, u^T gamma u)` at `(x, u)`.
    #[inline]
    pub fn rates(&self, x: &[f64], u: &[f64]) -> (f64, f64) {
        self.rates_about(x, &self.reference, u)
    }

    /// The rates with the error taken about `r` instead of `x*` (a task's `x_ref(t)`).
    #[inline]
    pub fn rates_about(&self, x: &[f64], r: &[f64], u: &[f64]) -> (f64, f64) {
        (
            quad(&self.gamma_x, |i| x[i] - r[i]),
            quad(&self.gamma_u, |i| u[i]),
        )
    }
}

/// `v^T W v` with `v_i = v(i)`.
#[inline]
fn quad(w: &DMatrix<f64>, v: impl Fn(usize) -> f64) -> f64 {
    let n = w.nrows();
    let mut s = 0.0;
    for j in 0..n {
        let mut r = 0.0;
        for i in 0..n {
            r += w[(i, j)] * v(i);
        }
        s += r * v(j);
    }
    s
}

/// The cost integrated with a nonlinear loop's state, from 0 to the trial's last row.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CostIntegral {
    /// `int e^T Gamma e dt`.
    pub state: f64,
    /// `int u^T gamma u dt`.
    pub input: f64,
}

/// One simulated trial on the output grid.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trial {
    /// How it ended.
    pub status: TrialStatus,
    /// Rows written (samples `0..rows` of the grid); all of them when completed.
    pub rows: usize,
    /// Number of states.
    pub nx: usize,
    /// Number of inputs.
    pub nu: usize,
    /// States, row-major `rows x nx`.
    pub x: Vec<f64>,
    /// Applied inputs, row-major `rows x nu`.
    pub u: Vec<f64>,
    /// The cost integrated by the integrator (nonlinear loops prepared with
    /// [`Prepared::integrating_cost`]); `None` on the exact path.
    pub integral: Option<CostIntegral>,
}

impl Trial {
    /// The trajectory of one state.
    pub fn state(&self, i: usize) -> impl Iterator<Item = f64> + '_ {
        self.x.chunks_exact(self.nx).map(move |r| r[i])
    }
}

/// What a trial runs on: the physical system and its fixed controller.
#[derive(Debug, Clone)]
pub struct LoopSpec<'a> {
    /// The plant.
    pub plant: &'a Plant,
    /// The controller (held fixed).
    pub controller: &'a Controller,
    /// A matrix adaptation `A + delta` (the paper's eq 2), if any.
    pub delta_a: Option<&'a DMatrix<f64>>,
    /// Components attached at DoFs.
    pub forces: &'a [AppliedForce],
    /// Feasibility limits.
    pub limits: &'a [StateLimit],
    /// Equilibrium (linearisation point of the plant).
    pub x_eq: &'a [f64],
    /// The task the controller tracks, if any: trials start on its reference and the
    /// controller applies its tracking law along it ([`Controller::track`]).
    pub task: Option<&'a crate::task::Task>,
    /// The DoFs a pulse may push, sorted and distinct ([`Disturbance::pushed_dofs`] of the
    /// disturbances the loop will run): the exact path discretises the forcing columns of
    /// these only (a 150-mass chain released from an offset has none, so its discretisation
    /// and window model are `n + 1` wide instead of `n + 1 + 150`). A trial whose pulse pushes
    /// another DoF fails on that path ([`FailReason::UnpreparedPulse`]).
    pub pushed: &'a [usize],
}

impl LoopSpec<'_> {
    /// The components' generalised forces at the equilibrium, one per DoF (a preload, a
    /// gravity balancer's torque at the operating point).
    pub fn static_forces(&self) -> Vec<f64> {
        let mut tau = vec![0.0; self.plant.dofs().len()];
        for f in self.forces {
            tau[f.dof] += f.law.force(self.x_eq[f.position], self.x_eq[f.velocity]);
        }
        tau
    }

    /// The loop's feed-forward: the controller's `u_ref` as the plant holds its equilibrium with
    /// the components' static forces acting ([`Plant::holding_input`]: a URDF robot's gravity
    /// feed-forward less what a balancer carries; `u_ref` itself for the other kinds). The trials
    /// run with it and the linearisation is taken at it.
    pub fn feedforward(&self) -> Vec<f64> {
        self.plant
            .holding_input(&self.controller.u_ref, &self.static_forces())
    }
}

/// Errors preparing a simulation (all caught before any trial runs).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum SimError {
    /// A setting is invalid.
    #[error("{what}: {message}")]
    Setting {
        /// Which key.
        what: String,
        /// What is wrong.
        message: String,
    },
}

fn setting(what: &str, message: impl Into<String>) -> SimError {
    SimError::Setting {
        what: what.into(),
        message: message.into(),
    }
}

/// The resolved integration path.
#[derive(Debug, Clone)]
enum Path {
    Exact(Box<exact::ExactLoop>),
    Nonlinear(Box<nonlinear::NonlinearLoop>),
}

/// A loop ready to run trials.
#[derive(Debug, Clone)]
pub struct Prepared {
    path: Path,
    settings: SimSettings,
    nx: usize,
    nu: usize,
    /// Control update every `ratio` output steps (sampled controllers).
    ratio: Option<usize>,
    limits: Vec<StateLimit>,
}

impl Prepared {
    /// Validates and prepares a loop.
    pub fn new(spec: &LoopSpec<'_>, settings: &SimSettings) -> Result<Self, SimError> {
        settings.validate()?;
        check_loop(spec)?;
        let ratio = control_ratio(spec.controller, settings)?;
        let path = resolve_path(spec, settings, ratio)?;
        Ok(Prepared {
            path,
            settings: settings.clone(),
            nx: spec.plant.nx(),
            nu: spec.plant.nu(),
            ratio,
            limits: spec.limits.to_vec(),
        })
    }

    /// Whether this loop runs on the exact (discretised) path.
    pub fn is_exact(&self) -> bool {
        matches!(self.path, Path::Exact(_))
    }

    /// Makes a nonlinear loop integrate `cost` with its state (the trial's
    /// [`Trial::integral`]); the exact path is left as it is (its cost is formed exactly from
    /// the trial).
    pub fn integrating_cost(mut self, cost: &RunningCost) -> Self {
        if let Path::Nonlinear(l) = &mut self.path {
            l.set_cost(cost);
        }
        self
    }

    /// The settings.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// Runs one trial of a nonlinear loop prepared with [`Prepared::integrating_cost`] with its
    /// forward sensitivities along `dirs` ([`TrialSensitivity`]); `None` on the exact path (whose
    /// gradient comes from the trial itself) or when the trial fails.
    pub fn run_sensitivity(
        &self,
        d: &Disturbance,
        noise: &NoiseModel,
        seed: u64,
        dirs: &[ParamDirection],
    ) -> Option<TrialSensitivity> {
        let Path::Nonlinear(l) = &self.path else {
            return None;
        };
        let mut sampler = noise.sampler(seed);
        let ctx = RunCtx {
            limits: &self.limits,
            settings: &self.settings,
            ratio: self.ratio,
        };
        l.run_sensitivity(&ctx, d, &mut sampler, dirs)
    }

    /// Runs one trial: disturbance `d` with noise drawn from `seed` (common random numbers: the
    /// same seed gives the same noise for every candidate loop).
    pub fn run(&self, d: &Disturbance, noise: &NoiseModel, seed: u64) -> Trial {
        let n = self.settings.n_samples();
        let mut trial = Trial {
            status: TrialStatus::Completed,
            rows: 0,
            nx: self.nx,
            nu: self.nu,
            x: vec![0.0; n * self.nx],
            u: vec![0.0; n * self.nu],
            integral: None,
        };
        let mut sampler = noise.sampler(seed);
        let ctx = RunCtx {
            limits: &self.limits,
            settings: &self.settings,
            ratio: self.ratio,
        };
        match &self.path {
            Path::Exact(l) => l.run(&ctx, d, &mut sampler, &mut trial),
            Path::Nonlinear(l) => l.run(&ctx, d, &mut sampler, &mut trial),
        }
        trial.x.truncate(trial.rows * self.nx);
        trial.u.truncate(trial.rows * self.nu);
        trial
    }
}

/// Shared per-run context of the paths.
pub(crate) struct RunCtx<'a> {
    pub limits: &'a [StateLimit],
    pub settings: &'a SimSettings,
    pub ratio: Option<usize>,
}

impl RunCtx<'_> {
    /// Checks a sampled state against the limits and the divergence bound.
    #[inline]
    pub fn check(&self, x: &[f64]) -> Option<FailReason> {
        for l in self.limits {
            let v = x[l.state];
            if !(v > l.lo && v < l.hi) {
                if !v.is_finite() {
                    return Some(FailReason::Diverged);
                }
                return Some(FailReason::Limit {
                    state: l.name.clone(),
                    kind: l.kind,
                });
            }
        }
        let lim = self.settings.divergence;
        if x.iter().any(|v| v.is_nan() || v.abs() > lim) {
            return Some(FailReason::Diverged);
        }
        None
    }
}

/// Checks the loop's pieces fit together (the plant's size, gain shape, adaptation shape, forces
/// at DoFs that accept them).
fn check_loop(spec: &LoopSpec<'_>) -> Result<(), SimError> {
    let plant = spec.plant;
    let (nx, nu) = (plant.nx(), plant.nu());
    plant
        .check_size()
        .map_err(|e| setting("plant", e.to_string()))?;
    if spec.controller.nx() != nx || spec.controller.nu() != nu {
        return Err(setting(
            "controller.k",
            format!(
                "gain is {}x{}, expected {nu}x{nx} (inputs x states)",
                spec.controller.nu(),
                spec.controller.nx()
            ),
        ));
    }
    if let Some(d) = spec.delta_a
        && d.shape() != (nx, nx)
    {
        return Err(setting("adaptation.m", format!("must be {nx}x{nx}")));
    }
    for f in spec.forces {
        let dof = plant
            .dofs()
            .get(f.dof)
            .ok_or_else(|| setting("adaptation.dof", "out of range"))?;
        if !dof.accepts_force {
            return Err(setting(
                "adaptation.dof",
                format!(
                    "a force cannot act at DoF {:?} of a state_space plant without its force_input vector",
                    dof.name
                ),
            ));
        }
    }
    Ok(())
}

/// Output steps per control update of a sampled controller.
fn control_ratio(c: &Controller, s: &SimSettings) -> Result<Option<usize>, SimError> {
    let Some(h) = c.sample_period else {
        return Ok(None);
    };
    let r = h / s.dt;
    let ri = r.round();
    if ri < 1.0 || (r - ri).abs() > 1e-6 * r.max(1.0) {
        return Err(setting(
            "controller.sample_rate",
            format!(
                "the sample period {h} s must be a whole multiple of simulation.dt = {} s",
                s.dt
            ),
        ));
    }
    Ok(Some(ri as usize))
}

/// Whether the loop runs on the exact path (its trials then do not depend on the cost); `false`
/// also where it cannot be prepared at all.
pub fn runs_exact(spec: &LoopSpec<'_>, s: &SimSettings) -> bool {
    let Ok(ratio) = control_ratio(spec.controller, s) else {
        return false;
    };
    let linear = spec.plant.is_linear() && spec.forces.iter().all(|f| f.law.is_linear());
    let linear_feedback = (spec.controller.is_linear() || ratio.is_some()) && !tracks(spec);
    match s.method {
        Method::Auto | Method::Exact => linear && linear_feedback,
        Method::Dopri5 | Method::Rosenbrock | Method::Rk4 => false,
    }
}

/// The integration path [`Method::Auto`] (or the user) picks for this loop.
fn resolve_path(
    spec: &LoopSpec<'_>,
    s: &SimSettings,
    ratio: Option<usize>,
) -> Result<Path, SimError> {
    let linear = spec.plant.is_linear() && spec.forces.iter().all(|f| f.law.is_linear());
    let linear_feedback = (spec.controller.is_linear() || ratio.is_some()) && !tracks(spec);
    let method = match s.method {
        Method::Auto if linear && linear_feedback => Method::Exact,
        Method::Auto if ratio.is_some() => Method::Rk4,
        Method::Auto => Method::Dopri5,
        m => m,
    };
    match method {
        Method::Exact if !(linear && linear_feedback) => Err(setting(
            "simulation.method",
            "\"exact\" needs a linear plant, linear components and linear (unsaturated or sampled) \
             regulation feedback (a task, computed torque and a PID's integral are integrated)",
        )),
        Method::Exact => Ok(Path::Exact(Box::new(exact::ExactLoop::new(
            spec,
            s,
            ratio.is_some(),
        )?))),
        Method::Dopri5 if ratio.is_some() => Err(setting(
            "simulation.method",
            "a sampled controller (controller.sample_rate) runs with \"rk4\" or \"exact\", not \"dopri5\"",
        )),
        Method::Rosenbrock if ratio.is_some() => Err(setting(
            "simulation.method",
            "a sampled controller (controller.sample_rate) runs with \"rk4\" or \"exact\", not \"rosenbrock\"",
        )),
        Method::Rk4 | Method::Dopri5 | Method::Rosenbrock => Ok(Path::Nonlinear(Box::new(
            nonlinear::NonlinearLoop::new(spec, s, method)?,
        ))),
        Method::Auto => Err(setting(
            "simulation.method",
            "internal: method not resolved",
        )),
    }
}
