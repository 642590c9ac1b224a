//! The integrated path for nonlinear loops: Dormand-Prince (or, when asked for, the stiff
//! Rosenbrock method Rodas5P) for continuous feedback, RK4 with a zero-order hold for sampled
//! feedback.
//!
//! A component force that is not a finite number (an expression outside its domain, a table
//! queried outside its range) makes the state non-finite and the trial fail; the right-hand side
//! notes where the last such force was evaluated, so that the failure carries the law's diagnosis
//! ([`FailReason::Force`]) instead of "diverged". The watch is compiled in only for loops with a
//! law that can be undefined (an expression, a table without extrapolation): one sum and one
//! `is_finite` test per evaluation, a branch never taken on a healthy trial (the slow path finds
//! the force); loops with built-in laws run the right-hand side they always did.

use std::cell::{Cell, RefCell};

use solvers::ode::{
    Dopri5, Dopri5Settings, OdeError, OdeOutcome, OdeStatus, OdeSystem, Rk4, Rosenbrock,
    RosenbrockMethod, RosenbrockSettings, StopEvents,
};

use super::noise::NoiseSampler;
use super::tracking::Tracking;
use super::{
    CostIntegral, Disturbance, FailReason, IntegratorStop, LoopSpec, Method, RunCtx, RunningCost,
    SimError, SimSettings, StateLimit, Trial, TrialStatus,
};
use crate::component_law::{AppliedForce, ForceLaw, TableExtrapolation};
use crate::control::{Controller, LawScratch};
use crate::plant::Plant;
use crate::task::ReferencePoint;
use solvers::rbd::ForwardJacobian;

/// A nonlinear loop, ready to integrate.
#[derive(Debug, Clone)]
pub(crate) struct NonlinearLoop {
    pub(super) plant: Plant,
    pub(super) controller: Controller,
    pub(super) delta_rm: Option<Vec<f64>>,
    pub(super) forces: Vec<AppliedForce>,
    pub(super) x_eq: Vec<f64>,
    /// The resolved integrator: [`Method::Rk4`], [`Method::Dopri5`] or [`Method::Rosenbrock`].
    pub(super) method: Method,
    /// Whether a force law can be undefined (an expression, a table without extrapolation):
    /// only then does the right-hand side watch for non-finite forces.
    pub(super) check_forces: bool,
    /// The running cost integrated as two extra states (`int e'Gamma e`, `int u'gamma u`).
    pub(super) cost: Option<RunningCost>,
    /// A loop that applies its controller's tracking law ([`Controller::track`]): along a
    /// task, or a law the regulation feedback `u* - K (x - x*)` cannot express (computed
    /// torque, a PID's integral). `None`: the regulation feedback.
    pub(super) tracking: Option<Tracking>,
    /// Whether the tracking law's feed-forward depends on the reference alone
    /// ([`Controller::track_feedforward`]): the right-hand side keeps it per time.
    pub(super) separable_feedforward: bool,
    pub(super) nx: usize,
    pub(super) nu: usize,
    pub(super) nd: usize,
}

/// The right-hand side of the closed loop. With `held = Some(u)` the input is held (sampled
/// control); otherwise `u = controller(x)` (continuous feedback).
struct LoopRhs<'a, const CHECK: bool> {
    l: &'a NonlinearLoop,
    d: &'a Disturbance,
    held: Option<&'a [f64]>,
    /// The integrators' rates held with the input (a sampled tracking loop with a PID).
    held_rates: Option<&'a [f64]>,
    /// The last evaluation with a non-finite component force: `(force index, q, qd)`.
    bad_force: &'a BadForce,
    scratch: &'a RhsScratch,
}

/// Scratch of the right-hand side, sized from the loop once per trial (the solvers call the
/// right-hand side through `&self`, so it sits behind a `RefCell`): the input `u` of continuous
/// feedback and the generalised forces, one per DoF. No allocation per evaluation.
struct RhsScratch(RefCell<Buffers>);

/// The buffers behind [`RhsScratch`].
struct Buffers {
    u: Vec<f64>,
    tau: Vec<f64>,
    /// The integrators' rates (a PID).
    dz: Vec<f64>,
    /// The reference at the evaluation's time (a tracking loop).
    r: ReferencePoint,
    /// The time `r` and `u_ff` are of (`None`: neither is current). Both are functions of the
    /// time alone, so evaluations at one time (an implicit method's Jacobian columns, the
    /// stages at a step's end) reuse them: the same bits as evaluating them again.
    r_t: Option<f64>,
    /// The tracking law's feed-forward at `r` ([`Controller::track_feedforward`]).
    u_ff: Vec<f64>,
    law: LawScratch,
    /// The analytic Jacobian's buffers (loops that have one,
    /// [`NonlinearLoop::has_analytic_jacobian`]): forward dynamics' partials, `qdd` and
    /// `d tau / dx`.
    jac: Option<(ForwardJacobian, Vec<f64>)>,
}

impl RhsScratch {
    fn new(l: &NonlinearLoop) -> Self {
        RhsScratch(RefCell::new(Buffers {
            u: vec![0.0; l.nu],
            tau: vec![0.0; l.nd],
            dz: vec![0.0; l.ni()],
            r: ReferencePoint::at_rest(&l.x_eq),
            r_t: None,
            u_ff: vec![0.0; l.nu],
            law: l.controller.scratch(),
            jac: (l.method == Method::Rosenbrock && l.has_analytic_jacobian()).then(|| {
                let nv = l.nx / 2;
                (ForwardJacobian::new(nv), vec![0.0; nv * (l.nx + 1)])
            }),
        }))
    }
}

/// Where a component force was last not finite: `(force index, q, qd)`.
type BadForce = Cell<Option<(usize, f64, f64)>>;

impl<'a, const CHECK: bool> LoopRhs<'a, CHECK> {
    /// Off the hot path: remembers which component force was not finite at `x`, and where.
    #[cold]
    #[inline(never)]
    fn note_bad_force(&self, x: &[f64]) {
        for (i, f) in self.l.forces.iter().enumerate() {
            let (q, qd) = (x[f.position], x[f.velocity]);
            if !f.law.force(q, qd).is_finite() {
                self.bad_force.set(Some((i, q, qd)));
                return;
            }
        }
    }

    fn new(
        l: &'a NonlinearLoop,
        d: &'a Disturbance,
        held: Option<(&'a [f64], &'a [f64])>,
        bad_force: &'a BadForce,
        scratch: &'a RhsScratch,
    ) -> Self {
        LoopRhs {
            l,
            d,
            held: held.map(|h| h.0),
            held_rates: held.map(|h| h.1),
            bad_force,
            scratch,
        }
    }
}

impl<const CHECK: bool> OdeSystem for LoopRhs<'_, CHECK> {
    fn dim(&self) -> usize {
        self.l.dim()
    }

    /// The integrated cost's two states: nothing depends on them.
    fn quadratures(&self) -> usize {
        if self.l.cost.is_some() { 2 } else { 0 }
    }

    /// The analytic Jacobian where the loop has one (continuous feedback,
    /// [`NonlinearLoop::has_analytic_jacobian`]).
    fn jacobian(&self, t: f64, x: &[f64], f: &[f64], jac: &mut [f64]) -> bool {
        if self.held.is_some() {
            return false;
        }
        let l = self.l;
        let n = l.nx;
        let mut scratch = self.scratch.0.borrow_mut();
        let Buffers {
            u,
            dz,
            r,
            r_t,
            u_ff,
            law,
            jac: Some((fj, work)),
            ..
        } = &mut *scratch
        else {
            return false;
        };
        // the input at `x`, as `rhs` computes it
        match &l.tracking {
            Some(tr) => {
                if *r_t != Some(t) {
                    tr.reference(t, r);
                    l.controller.track_feedforward(r, law, u_ff);
                    *r_t = Some(t);
                }
                u.copy_from_slice(u_ff);
                l.controller.track_after_feedforward(&x[..n], r, &[], u, dz);
            }
            None => l.controller.control(&x[..n], u),
        }
        let e_ref = match (&l.tracking, &l.cost) {
            (Some(tr), _) if tr.has_task() => r.x.as_slice(),
            (_, Some(c)) => c.reference.as_slice(),
            _ => &[],
        };
        l.analytic_jacobian(x, f, u, e_ref, fj, work, jac)
    }

    #[inline]
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let l = self.l;
        let n = l.nx;
        let ni = l.ni();
        let mut scratch = self.scratch.0.borrow_mut();
        let Buffers {
            u: ubuf,
            tau,
            dz,
            r,
            r_t,
            u_ff,
            law,
            ..
        } = &mut *scratch;
        // a held input (sampled control) keeps nothing: its feed-forward is not computed here
        let fresh = self.held.is_some() || *r_t != Some(t);
        if let Some(tr) = &l.tracking
            && fresh
        {
            tr.reference(t, r);
            *r_t = self.held.is_none().then_some(t);
        }
        let u: &[f64] = match (self.held, &l.tracking) {
            (Some(h), _) => h,
            (None, Some(_)) => {
                let z = &x[n..n + ni];
                if l.separable_feedforward {
                    if fresh {
                        l.controller.track_feedforward(r, law, u_ff);
                    }
                    ubuf.copy_from_slice(u_ff);
                    l.controller
                        .track_after_feedforward(&x[..n], r, z, ubuf, dz);
                } else {
                    l.controller.track(&x[..n], r, z, law, ubuf, dz);
                }
                ubuf
            }
            (None, None) => {
                l.controller.control(&x[..n], ubuf);
                ubuf
            }
        };
        tau.fill(0.0);
        let mut sum = 0.0;
        for f in &l.forces {
            let v = f.law.force(x[f.position], x[f.velocity]);
            tau[f.dof] += v;
            if CHECK {
                sum += v;
            }
        }
        if CHECK && !sum.is_finite() {
            self.note_bad_force(x);
        }
        self.d.add_forces(t, tau);
        l.plant.rhs(&x[..n], u, tau, &mut dx[..n]);
        if let Some(m) = &l.delta_rm {
            for (i, row) in m.chunks_exact(n).enumerate() {
                let mut s = 0.0;
                for j in 0..n {
                    s += row[j] * x[j];
                }
                dx[i] += s;
            }
        }
        // a held input holds its integrators' rates too (a sampled PID's forward-Euler sum)
        let rates: &[f64] = match self.held_rates {
            Some(h) => h,
            None => dz,
        };
        dx[n..n + ni].copy_from_slice(&rates[..ni]);
        if let Some(c) = &l.cost {
            let e_ref = match &l.tracking {
                Some(tr) if tr.has_task() => r.x.as_slice(),
                _ => c.reference.as_slice(),
            };
            let (rs, ri) = c.rates_about(&x[..n], e_ref, u);
            dx[n + ni] = rs;
            dx[n + ni + 1] = ri;
        }
    }
}

/// The adaptive integrator of a continuous loop: Dormand-Prince, or Rosenbrock-W where asked.
enum Adaptive {
    Dopri5(Box<Dopri5>),
    Rosenbrock(Box<Rosenbrock>),
}

impl Adaptive {
    /// The integrator of `method` (Dormand-Prince unless it is [`Method::Rosenbrock`]) with the
    /// tolerances and step guard of `s`.
    fn new(method: Method, dim: usize, s: Dopri5Settings) -> Result<Self, OdeError> {
        Ok(match method {
            Method::Rosenbrock => {
                let r = RosenbrockSettings {
                    rtol: s.rtol,
                    atol: s.atol,
                    max_steps: s.max_steps,
                    method: RosenbrockMethod::Rodas5p,
                    jacobian_age: 1,
                    ..Default::default()
                };
                Adaptive::Rosenbrock(Box::new(Rosenbrock::new(dim, r)?))
            }
            _ => Adaptive::Dopri5(Box::new(Dopri5::new(dim, s)?)),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn integrate<S: OdeSystem, E: StopEvents>(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &[f64],
        t_out: &[f64],
        out: &mut [f64],
        events: &E,
        breakpoints: &[f64],
    ) -> Result<OdeOutcome, OdeError> {
        match self {
            Adaptive::Dopri5(d) => d.integrate(sys, t0, x0, t_out, out, events, breakpoints),
            Adaptive::Rosenbrock(r) => r.integrate(sys, t0, x0, t_out, out, events, breakpoints),
        }
    }
}

/// Whether a law can have no value at a finite `(q, qd)`: an expression (a domain error) or a
/// table without extrapolation (outside its range). The built-in closed forms cannot.
fn may_be_undefined(law: &ForceLaw) -> bool {
    match law {
        ForceLaw::Expression(_) => true,
        ForceLaw::Table(t) => t.table().extrapolate() == TableExtrapolation::Error,
        ForceLaw::Linear { .. } | ForceLaw::Duffing { .. } | ForceLaw::Magnet { .. } => false,
    }
}

/// Limits as stop events: `x - lo > 0`, `hi - x > 0`, and `divergence - max |x| > 0`.
pub(super) struct LimitEvents<'a> {
    pub(super) limits: &'a [StateLimit],
    pub(super) divergence: f64,
    /// The plant's states (the integrated cost after them is not bounded).
    pub(super) n: usize,
}

impl StopEvents for LimitEvents<'_> {
    fn count(&self) -> usize {
        2 * self.limits.len() + 1
    }

    fn eval(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        for (i, l) in self.limits.iter().enumerate() {
            g[2 * i] = x[l.state] - l.lo;
            g[2 * i + 1] = l.hi - x[l.state];
        }
        let m = x[..self.n].iter().fold(0.0f64, |a, v| {
            if v.is_finite() {
                a.max(v.abs())
            } else {
                f64::INFINITY
            }
        });
        g[2 * self.limits.len()] = self.divergence - m;
    }
}

impl NonlinearLoop {
    pub(crate) fn new(
        spec: &LoopSpec<'_>,
        _s: &SimSettings,
        method: Method,
    ) -> Result<Self, SimError> {
        let nx = spec.plant.nx();
        let delta_rm = spec.delta_a.map(|d| {
            let mut v = Vec::with_capacity(nx * nx);
            for i in 0..nx {
                for j in 0..nx {
                    v.push(d[(i, j)]);
                }
            }
            v
        });
        // the feed-forward that holds the adapted plant (a URDF robot's gravity torque less
        // what its components carry at the operating point)
        let mut controller = spec.controller.clone();
        controller.u_ref = spec.feedforward();
        Ok(NonlinearLoop {
            plant: spec.plant.clone(),
            controller,
            delta_rm,
            forces: spec.forces.to_vec(),
            x_eq: spec.x_eq.to_vec(),
            method,
            check_forces: spec.forces.iter().any(|f| may_be_undefined(&f.law)),
            cost: None,
            tracking: Tracking::of(spec),
            separable_feedforward: !matches!(
                spec.controller.law(),
                crate::control::ControlLaw::ComputedTorque(_)
            ),
            nx,
            nu: spec.plant.nu(),
            nd: spec.plant.dofs().len(),
        })
    }

    /// The right-hand side's Jacobian at `(t, x)` under `d`, analytic
    /// ([`OdeSystem::jacobian`]; `None` where the loop has none) and by central differences.
    #[cfg(test)]
    pub(super) fn jacobians(
        &self,
        d: &Disturbance,
        t: f64,
        x: &[f64],
    ) -> (Option<Vec<f64>>, Vec<f64>) {
        let (bad, scratch) = (BadForce::new(None), RhsScratch::new(self));
        let sys = LoopRhs::<false>::new(self, d, None, &bad, &scratch);
        let n = self.dim();
        let (mut f, mut fp, mut fm) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        sys.rhs(t, x, &mut f);
        let mut analytic = vec![0.0; n * n];
        let analytic = sys.jacobian(t, x, &f, &mut analytic).then_some(analytic);
        let mut fd = vec![0.0; n * n];
        let mut y = x.to_vec();
        for j in 0..n {
            let h = 1e-6 * x[j].abs().max(1e-2);
            y[j] = x[j] + h;
            sys.rhs(t, &y, &mut fp);
            y[j] = x[j] - h;
            sys.rhs(t, &y, &mut fm);
            y[j] = x[j];
            for i in 0..n {
                fd[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        (analytic, fd)
    }

    /// Integrates `cost` with the state from now on.
    pub(crate) fn set_cost(&mut self, cost: &RunningCost) {
        self.cost = Some(cost.clone());
    }

    /// Number of integrator states (a PID's, after the plant's states).
    pub(super) fn ni(&self) -> usize {
        self.tracking
            .as_ref()
            .map_or(0, |_| self.controller.law().integrators())
    }

    /// The integrated state's size: the plant's states, the integrators', then the cost's two.
    pub(super) fn dim(&self) -> usize {
        self.nx + self.ni() + if self.cost.is_some() { 2 } else { 0 }
    }

    /// The input at output row `x` (the plant's states, then the integrators') at time `t`.
    fn output_input(&self, t: f64, x: &[f64], s: &RhsScratch, u: &mut [f64]) {
        let n = self.nx;
        match &self.tracking {
            Some(tr) => {
                let mut b = s.0.borrow_mut();
                let Buffers {
                    dz, r, r_t, law, ..
                } = &mut *b;
                tr.reference(t, r);
                // `r` is the output row's now, not the cached feed-forward's
                *r_t = None;
                let ni = dz.len();
                self.controller.track(&x[..n], r, &x[n..n + ni], law, u, dz);
            }
            None => self.controller.control(&x[..n], u),
        }
    }

    pub(crate) fn run(
        &self,
        ctx: &RunCtx<'_>,
        d: &Disturbance,
        noise: &mut NoiseSampler<'_>,
        trial: &mut Trial,
    ) {
        if self.method == Method::Rk4 {
            if self.check_forces {
                self.run_rk4::<true>(ctx, d, noise, trial)
            } else {
                self.run_rk4::<false>(ctx, d, noise, trial)
            }
        } else if self.check_forces {
            self.run_dopri5::<true>(ctx, d, trial)
        } else {
            self.run_dopri5::<false>(ctx, d, trial)
        }
    }

    /// The failure reason to report: a non-finite component force noted on the way (`bad`:
    /// force index, q, qd) explains a trial that diverged or stalled the integrator; limits
    /// stand.
    fn explain(&self, reason: FailReason, bad: Option<(usize, f64, f64)>) -> FailReason {
        let (FailReason::Diverged | FailReason::Integrator(_), Some((i, q, qd))) = (&reason, bad)
        else {
            return reason;
        };
        let f = &self.forces[i];
        match f.law.diagnose(q, qd) {
            Some(message) => FailReason::Force {
                dof: self.plant.dofs()[f.dof].name.clone(),
                message,
            },
            None => reason,
        }
    }

    /// The initial integrated state: `x_eq + offset` (along a task `x_ref(0) + offset`), then
    /// the integrators' and the cost's zeros.
    fn initial(&self, d: &Disturbance) -> Vec<f64> {
        let start = match self.tracking.as_ref().and_then(Tracking::task) {
            Some(task) => task.initial_state(),
            None => self.x_eq.clone(),
        };
        (0..self.dim())
            .map(|i| {
                if i < self.nx {
                    start[i] + d.offset.get(i).copied().unwrap_or(0.0)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The integral held in the integrated state `z` (after the plant's and the integrators'
    /// states).
    fn integral(&self, z: &[f64]) -> Option<CostIntegral> {
        let i = self.nx + self.ni();
        self.cost.as_ref().map(|_| CostIntegral {
            state: z[i],
            input: z[i + 1],
        })
    }

    fn run_rk4<const CHECK: bool>(
        &self,
        ctx: &RunCtx<'_>,
        d: &Disturbance,
        noise: &mut NoiseSampler<'_>,
        trial: &mut Trial,
    ) {
        let (n, m) = (self.nx, self.nu);
        let s = ctx.settings;
        let steps = s.n_samples();
        let dt = s.dt;
        let h = dt / s.substeps as f64;
        let ratio = ctx.ratio.unwrap_or(1);
        let Ok(mut rk) = Rk4::new(self.dim()) else {
            trial.status = TrialStatus::Failed {
                reason: FailReason::Integrator(IntegratorStop::EmptyState),
                t: 0.0,
            };
            return;
        };
        let mut x = self.initial(d);
        let ni = self.ni();
        let mut y = vec![0.0; n + ni];
        let mut held = vec![0.0; m];
        let mut held_rates = vec![0.0; ni];
        let scratch = RhsScratch::new(self);
        let bad_force = BadForce::new(None);
        for k in 0..steps {
            let t0 = k as f64 * dt;
            trial.x[k * n..(k + 1) * n].copy_from_slice(&x[..n]);
            trial.integral = self.integral(&x);
            if k % ratio == 0 {
                noise.measure(&x[..n], &mut y[..n]);
                y[n..].copy_from_slice(&x[n..n + ni]);
                self.output_input(t0, &y, &scratch, &mut held);
                held_rates.copy_from_slice(&scratch.0.borrow().dz);
            }
            trial.u[k * m..(k + 1) * m].copy_from_slice(&held);
            trial.rows = k + 1;
            if let Some(reason) = ctx.check(&x[..n]) {
                let reason = self.explain(reason, bad_force.get());
                trial.status = TrialStatus::Failed { reason, t: t0 };
                return;
            }
            if k + 1 == steps {
                break;
            }
            let sys =
                LoopRhs::<CHECK>::new(self, d, Some((&held, &held_rates)), &bad_force, &scratch);
            for j in 0..s.substeps {
                let _ = rk.step_inplace(&sys, t0 + j as f64 * h, &mut x, h);
            }
        }
    }

    fn run_dopri5<const CHECK: bool>(&self, ctx: &RunCtx<'_>, d: &Disturbance, trial: &mut Trial) {
        let (n, m) = (self.nx, self.nu);
        let s = ctx.settings;
        let settings = Dopri5Settings {
            rtol: s.rtol,
            atol: s.atol,
            max_steps: s.max_steps,
            ..Default::default()
        };
        let grid = s.grid();
        let x0 = self.initial(d);
        let fail = |trial: &mut Trial, reason: FailReason, t: f64| {
            trial.status = TrialStatus::Failed { reason, t };
        };
        let scratch = RhsScratch::new(self);
        if let Some(reason) = ctx.check(&x0[..n]) {
            trial.x[..n].copy_from_slice(&x0[..n]);
            self.output_input(0.0, &x0, &scratch, &mut trial.u[..m]);
            trial.integral = self.integral(&x0);
            trial.rows = 1;
            return fail(trial, reason, 0.0);
        }
        let mut ode = match Adaptive::new(self.method, self.dim(), settings) {
            Ok(o) => o,
            Err(e) => {
                return fail(
                    trial,
                    FailReason::Integrator(IntegratorStop::Refused(e.to_string())),
                    0.0,
                );
            }
        };
        let bad_force = BadForce::new(None);
        let sys = LoopRhs::<CHECK>::new(self, d, None, &bad_force, &scratch);
        let events = LimitEvents {
            limits: ctx.limits,
            divergence: s.divergence,
            n,
        };
        let bps = d.breakpoints(s.horizon);
        // with the cost integrated, the output rows carry it after the plant's states
        let nz = self.dim();
        let mut aug = if nz > n {
            vec![0.0; grid.len() * nz]
        } else {
            Vec::new()
        };
        let out: &mut [f64] = if nz > n { &mut aug } else { &mut trial.x };
        let outcome = match ode.integrate(&sys, 0.0, &x0, &grid, out, &events, &bps) {
            Ok(o) => o,
            Err(e) => {
                return fail(
                    trial,
                    FailReason::Integrator(IntegratorStop::Refused(e.to_string())),
                    0.0,
                );
            }
        };
        trial.rows = outcome.n_out;
        if nz > n {
            for k in 0..trial.rows {
                trial.x[k * n..(k + 1) * n].copy_from_slice(&aug[k * nz..k * nz + n]);
            }
            let last = trial.rows.max(1) - 1;
            trial.integral = self.integral(&aug[last * nz..(last + 1) * nz]);
        }
        for k in 0..trial.rows {
            let us = &mut trial.u[k * m..(k + 1) * m];
            let t = grid[k];
            if nz > n {
                self.output_input(t, &aug[k * nz..(k + 1) * nz], &scratch, us);
            } else {
                self.output_input(t, &trial.x[k * n..(k + 1) * n], &scratch, us);
            }
        }
        match outcome.status {
            OdeStatus::Completed => {}
            OdeStatus::Event { index, t } => {
                let reason = if index / 2 < ctx.limits.len() {
                    let l = &ctx.limits[index / 2];
                    FailReason::Limit {
                        state: l.name.clone(),
                        kind: l.kind,
                    }
                } else {
                    FailReason::Diverged
                };
                fail(trial, self.explain(reason, bad_force.get()), t)
            }
            OdeStatus::NonFinite { t } => fail(
                trial,
                self.explain(FailReason::Diverged, bad_force.get()),
                t,
            ),
            OdeStatus::MaxSteps { t } => fail(
                trial,
                self.explain(
                    FailReason::Integrator(IntegratorStop::MaxSteps),
                    bad_force.get(),
                ),
                t,
            ),
            OdeStatus::StepSizeTooSmall { t } => fail(
                trial,
                self.explain(
                    FailReason::Integrator(IntegratorStop::StepSizeTooSmall),
                    bad_force.get(),
                ),
                t,
            ),
        }
    }
}
