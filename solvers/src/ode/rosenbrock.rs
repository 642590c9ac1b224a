//! Adaptive Rosenbrock-W integrator for stiff systems: ROS34PW2 of Rang and Angermann (2005),
//! with dense output, stop events and breakpoints (the same contract as
//! [`Dopri5::integrate`](super::Dopri5::integrate)).
//!
//! A step of a Rosenbrock-W method solves four linear systems with the one matrix
//! `I / (h gamma) - W` instead of iterating a nonlinear one (Hairer and Wanner, *Solving
//! Ordinary Differential Equations II*, section IV.7). ROS34PW2 is of order 3 for **any** `W`
//! (a W-method), with an embedded order-2 solution for the error estimate, L-stable and stiffly
//! accurate: a closed loop with a stiff fast mode (a large derivative gain on a light link) is
//! integrated with steps sized by accuracy, not by the explicit stability bound `|h lambda| < 3.3`
//! of Dormand-Prince.
//!
//! - `W` is the forward-difference Jacobian `df/dx` (one right-hand side per state), taken at a
//!   step's start and kept for up to [`RosenbrockSettings::jacobian_age`] accepted steps: since
//!   the order does not depend on `W`, a lagged Jacobian costs stability margin only. It is
//!   refreshed at once after a rejected step taken with an older one. The time dependence is
//!   treated the W-method way (the autonomised system's `W` has no `df/dt` column), so the method
//!   needs no time derivative of `f`.
//! - The stages are in the transformed variables `u_i = sum_j gamma_ij k_j` (Hairer-Wanner
//!   IV.7, eq 7.25): `(I / (h gamma) - W) u_i = f(x + sum_j a_ij u_j) + sum_j (c_ij / h) u_j`,
//!   `x_new = x + sum_j m_j u_j`, the coefficients derived once from the published tableau.
//! - The error is the RMS norm of `x_new - x_hat` with weights `atol + rtol * max(|x|, |x_new|)`;
//!   the step-size factor `safety * err^(-1/3)` is clamped to `[fac_min, fac_max]` and not
//!   allowed to grow after a rejection.
//! - Dense output: the cubic Hermite interpolant of `(x, f(x))` at both ends of a step (third
//!   order, as the method; `f(x_new)` is the next step's first stage, so it costs nothing).
//!
//! Work per accepted step: four right-hand sides (three stages and `f(x_new)`), one LU of the
//! `n x n` iteration matrix, four triangular solves, and `n` right-hand sides per Jacobian.
//! Runs do not allocate.

// The tableau keeps the digits as published; the small dense kernels index several arrays at once.
#![allow(clippy::excessive_precision, clippy::needless_range_loop)]

use super::dopri5::{all_finite, check_inputs, start_run, violated};
use super::{OdeError, OdeOutcome, OdeStats, OdeStatus, OdeSystem, StopEvents};

/// `gamma`, the diagonal of ROS34PW2's `Gamma` (Rang and Angermann 2005, table 4).
const GAMMA: f64 = 4.358_665_215_084_59e-1;
/// `alpha_ij` (strictly lower triangular), row-major 4 x 4.
const ALPHA: [[f64; 4]; 4] = [
    [0.0, 0.0, 0.0, 0.0],
    [8.717_330_430_169_180_1e-1, 0.0, 0.0, 0.0],
    [
        8.445_706_001_536_942_3e-1,
        -1.129_906_423_648_418_5e-1,
        0.0,
        0.0,
    ],
    [0.0, 0.0, 1.0, 0.0],
];
/// `gamma_ij` below the diagonal.
const GAMMA_LOWER: [[f64; 4]; 4] = [
    [0.0, 0.0, 0.0, 0.0],
    [-8.717_330_430_169_180_1e-1, 0.0, 0.0, 0.0],
    [
        -9.033_805_701_304_408_2e-1,
        5.418_067_238_809_532_6e-2,
        0.0,
        0.0,
    ],
    [
        2.421_238_070_609_534_6e-1,
        -1.223_250_583_904_514_7,
        5.452_602_553_351_021_4e-1,
        0.0,
    ],
];
/// Weights of the third-order solution (the last row of `alpha + Gamma`: stiffly accurate).
const B: [f64; 4] = [
    2.421_238_070_609_534_6e-1,
    -1.223_250_583_904_514_7,
    1.545_260_255_335_102,
    4.358_665_215_084_59e-1,
];
/// Weights of the embedded second-order solution.
const B_HAT: [f64; 4] = [
    3.781_090_314_581_936_9e-1,
    -9.604_229_221_242_317_8e-2,
    0.5,
    2.179_332_607_542_295e-1,
];

/// Event buffers reserved by [`Rosenbrock::new`]; more are allocated once, on first use.
const DEFAULT_EVENT_CAPACITY: usize = 8;
/// Iteration cap of the event root finder.
const EVENT_MAX_ITER: usize = 200;

/// Settings of [`Rosenbrock`] (checked by [`validate`](Self::validate), done by
/// [`Rosenbrock::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RosenbrockSettings {
    /// Relative tolerance, in `(0, 1)`. Default `1e-6`.
    pub rtol: f64,
    /// Absolute tolerance, `> 0`. Default `1e-9`.
    pub atol: f64,
    /// Initial step size; `None` (default) chooses it by Hairer's heuristic (also on every
    /// restart at a breakpoint).
    pub h_init: Option<f64>,
    /// Largest step size, `> 0` (may be infinite). Default `f64::INFINITY`.
    pub h_max: f64,
    /// Largest number of attempted steps per run, `>= 1`. Default `100_000`.
    pub max_steps: usize,
    /// Safety factor of the step-size controller, in `(0, 1)`. Default `0.9`.
    pub safety: f64,
    /// Smallest step-size ratio, in `(0, 1]`. Default `0.2`.
    pub fac_min: f64,
    /// Largest step-size ratio, `>= 1`. Default `6`.
    pub fac_max: f64,
    /// Most accepted steps a Jacobian is used for, `>= 1`. Default `8`.
    pub jacobian_age: usize,
    /// Absolute tolerance on located event times, `> 0`. Default `1e-12`.
    pub event_tol: f64,
}

impl Default for RosenbrockSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_init: None,
            h_max: f64::INFINITY,
            max_steps: 100_000,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 6.0,
            jacobian_age: 8,
            event_tol: 1e-12,
        }
    }
}

impl RosenbrockSettings {
    /// Sets `rtol` and `atol`.
    pub fn with_tolerances(mut self, rtol: f64, atol: f64) -> Self {
        self.rtol = rtol;
        self.atol = atol;
        self
    }

    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), OdeError> {
        let bad = |name, value: f64, reason| {
            Err(OdeError::InvalidSetting {
                name,
                value,
                reason,
            })
        };
        if !(self.rtol > 0.0 && self.rtol < 1.0) {
            return bad("rtol", self.rtol, "must be in (0, 1)");
        }
        if !(self.atol > 0.0 && self.atol.is_finite()) {
            return bad("atol", self.atol, "must be positive and finite");
        }
        if let Some(h) = self.h_init
            && !(h > 0.0 && h.is_finite())
        {
            return bad("h_init", h, "must be positive and finite");
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return bad("h_max", self.h_max, "must be positive");
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "must be at least 1");
        }
        if !(self.safety > 0.0 && self.safety < 1.0) {
            return bad("safety", self.safety, "must be in (0, 1)");
        }
        if !(self.fac_min > 0.0 && self.fac_min <= 1.0) {
            return bad("fac_min", self.fac_min, "must be in (0, 1]");
        }
        if !(self.fac_max >= 1.0 && self.fac_max.is_finite()) {
            return bad("fac_max", self.fac_max, "must be finite and at least 1");
        }
        if self.jacobian_age == 0 {
            return bad("jacobian_age", 0.0, "must be at least 1");
        }
        if !(self.event_tol > 0.0 && self.event_tol.is_finite()) {
            return bad("event_tol", self.event_tol, "must be positive and finite");
        }
        Ok(())
    }
}

/// The method's coefficients in the transformed variables (module docs).
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    /// `A Gamma^-1`, strictly lower triangular.
    a: [[f64; 4]; 4],
    /// `-(Gamma^-1)` below the diagonal.
    c: [[f64; 4]; 4],
    /// `b Gamma^-1`.
    m: [f64; 4],
    /// `(b - b_hat) Gamma^-1`.
    e: [f64; 4],
    /// Stage times `sum_j alpha_ij`.
    t: [f64; 4],
}

impl Coefficients {
    fn ros34pw2() -> Self {
        // Gamma^-1 by forward substitution (lower triangular, diagonal gamma).
        let mut g = GAMMA_LOWER;
        for (i, row) in g.iter_mut().enumerate() {
            row[i] = GAMMA;
        }
        let mut inv = [[0.0; 4]; 4];
        for j in 0..4 {
            for i in j..4 {
                let mut s = if i == j { 1.0 } else { 0.0 };
                for k in j..i {
                    s -= g[i][k] * inv[k][j];
                }
                inv[i][j] = s / g[i][i];
            }
        }
        let mut co = Coefficients {
            a: [[0.0; 4]; 4],
            c: [[0.0; 4]; 4],
            m: [0.0; 4],
            e: [0.0; 4],
            t: [0.0; 4],
        };
        for i in 0..4 {
            co.t[i] = ALPHA[i].iter().sum();
            for j in 0..i {
                co.a[i][j] = (0..4).map(|k| ALPHA[i][k] * inv[k][j]).sum();
                co.c[i][j] = -inv[i][j];
            }
            co.m[i] = (0..4).map(|k| B[k] * inv[k][i]).sum();
            co.e[i] = (0..4).map(|k| (B[k] - B_HAT[k]) * inv[k][i]).sum();
        }
        co
    }
}

/// Rosenbrock-W (ROS34PW2) integrator: settings plus a workspace for one system dimension.
///
/// Build once with [`new`](Self::new) and call [`integrate`](Self::integrate) as often as
/// needed; runs do not allocate (except once, the first time more than 8 stop events are
/// passed).
#[derive(Debug, Clone)]
pub struct Rosenbrock {
    settings: RosenbrockSettings,
    co: Coefficients,
    dim: usize,
    x: Vec<f64>,
    x_new: Vec<f64>,
    /// `f(t, x)`, then (after a step) `f(t_new, x_new)` in `f1`.
    f0: Vec<f64>,
    f1: Vec<f64>,
    y: Vec<f64>,
    rhs: Vec<f64>,
    u: [Vec<f64>; 4],
    /// `W`, row-major `n x n`.
    jac: Vec<f64>,
    /// LU factors of `I / (h gamma) - W` (row-major) and the row pivots.
    lu: Vec<f64>,
    piv: Vec<usize>,
    dense: Vec<f64>,
    g_old: Vec<f64>,
    g_new: Vec<f64>,
    g_tmp: Vec<f64>,
}

/// Where the current step ends relative to the next stop point.
#[derive(Clone, Copy, PartialEq)]
enum StepEnd {
    Free,
    AtEnd,
    AtBreakpoint,
}

/// How a trial step went.
enum Trial {
    /// The scaled error norm (finite).
    Error(f64),
    /// A non-finite value, or a singular iteration matrix.
    Failed,
}

impl Rosenbrock {
    /// Validates `settings` and allocates the workspace for systems of dimension `dim`.
    pub fn new(dim: usize, settings: RosenbrockSettings) -> Result<Self, OdeError> {
        settings.validate()?;
        if dim == 0 {
            return Err(OdeError::ZeroDimension);
        }
        let v = || vec![0.0; dim];
        Ok(Self {
            settings,
            co: Coefficients::ros34pw2(),
            dim,
            x: v(),
            x_new: v(),
            f0: v(),
            f1: v(),
            y: v(),
            rhs: v(),
            u: [v(), v(), v(), v()],
            jac: vec![0.0; dim * dim],
            lu: vec![0.0; dim * dim],
            piv: vec![0; dim],
            dense: v(),
            g_old: vec![0.0; DEFAULT_EVENT_CAPACITY],
            g_new: vec![0.0; DEFAULT_EVENT_CAPACITY],
            g_tmp: vec![0.0; DEFAULT_EVENT_CAPACITY],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &RosenbrockSettings {
        &self.settings
    }

    /// The state at the end of the last run (at `OdeOutcome::t_end`).
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Makes room for `count` stop events so that runs with that many events do not allocate.
    pub fn reserve_events(&mut self, count: usize) {
        if self.g_old.len() < count {
            self.g_old.resize(count, 0.0);
            self.g_new.resize(count, 0.0);
            self.g_tmp.resize(count, 0.0);
        }
    }

    /// Integrates `x' = f(t, x)`, `x(t0) = x0`, to the last output time: the arguments, the
    /// output rows, stop events and breakpoints as [`Dopri5::integrate`](super::Dopri5::integrate)
    /// (the output rows from the Hermite dense output). `OdeStats::rhs_evals` counts the
    /// Jacobian's evaluations too.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate<S: OdeSystem + ?Sized, E: StopEvents + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &[f64],
        t_out: &[f64],
        out: &mut [f64],
        events: &E,
        breakpoints: &[f64],
    ) -> Result<OdeOutcome, OdeError> {
        let n = self.dim;
        check_inputs(n, sys.dim(), t0, x0, t_out, out, breakpoints)?;
        let n_ev = events.count();
        self.reserve_events(n_ev);
        let s = self.settings;
        let mut stats = OdeStats::default();
        self.x.copy_from_slice(x0);
        let mut t = t0;
        let outcome = |status, n_out, t_end, stats| OdeOutcome {
            status,
            n_out,
            t_end,
            stats,
        };
        let (mut n_out, t_end) =
            match start_run(t0, x0, t_out, out, events, &mut self.g_old[..n_ev]) {
                Ok(go) => go,
                Err(ended) => return Ok(ended),
            };
        let mut bp = breakpoints.partition_point(|&b| b <= t0);
        sys.rhs(t, &self.x, &mut self.f0);
        stats.rhs_evals += 1;
        if !all_finite(&self.f0) {
            return Ok(outcome(OdeStatus::NonFinite { t }, n_out, t, stats));
        }
        let mut h = self.start_step(sys, t, &mut stats);
        // accepted steps since the Jacobian was taken (`None`: none taken yet)
        let mut jac_age: Option<usize> = None;
        let mut last_rejected = false;
        let mut last_failed = false;
        let mut attempts = 0usize;
        loop {
            if attempts >= s.max_steps {
                return Ok(outcome(OdeStatus::MaxSteps { t }, n_out, t, stats));
            }
            attempts += 1;
            let (t_stop, stop_kind) = match breakpoints.get(bp) {
                Some(&b) if b < t_end => (b, StepEnd::AtBreakpoint),
                _ => (t_end, StepEnd::AtEnd),
            };
            let mut hh = h.min(s.h_max);
            let mut end = StepEnd::Free;
            if t + hh >= t_stop || (t + 1.01 * hh >= t_stop && t_stop - t <= s.h_max) {
                hh = t_stop - t;
                end = stop_kind;
            } else if hh <= 10.0 * f64::EPSILON * t.abs() || hh < f64::MIN_POSITIVE {
                let status = if last_failed {
                    OdeStatus::NonFinite { t }
                } else {
                    OdeStatus::StepSizeTooSmall { t }
                };
                return Ok(outcome(status, n_out, t, stats));
            }
            let t_full = match end {
                StepEnd::Free => t + hh,
                StepEnd::AtEnd => t_stop,
                StepEnd::AtBreakpoint => t_stop.next_down().max(t),
            };
            let stale = match jac_age {
                None => true,
                Some(age) => age >= s.jacobian_age || (last_rejected && age > 0),
            };
            if stale {
                self.jacobian(sys, t, &mut stats);
                jac_age = Some(0);
            }
            let trial = self.trial_step(sys, t, hh, t_full);
            stats.rhs_evals += 3;
            let err = match trial {
                Trial::Error(e) => e,
                Trial::Failed => {
                    stats.rejected += 1;
                    last_rejected = true;
                    last_failed = true;
                    h = hh * s.fac_min.min(0.25);
                    continue;
                }
            };
            last_failed = false;
            let fac = (s.safety * err.max(1e-10).powf(-1.0 / 3.0)).clamp(s.fac_min, s.fac_max);
            if err > 1.0 {
                stats.rejected += 1;
                last_rejected = true;
                h = hh * fac.min(1.0);
                continue;
            }
            // Accepted: f(t_new, x_new), the next step's first stage and the interpolant's end.
            let t_new = if end == StepEnd::Free { t + hh } else { t_stop };
            sys.rhs(t_full, &self.x_new, &mut self.f1);
            stats.rhs_evals += 1;
            if !all_finite(&self.f1) {
                stats.rejected += 1;
                last_rejected = true;
                last_failed = true;
                h = hh * s.fac_min.min(0.25);
                continue;
            }
            stats.steps += 1;
            jac_age = jac_age.map(|a| a + 1);
            if n_ev > 0 {
                events.eval(t_new, &self.x_new, &mut self.g_new[..n_ev]);
                if self.g_new[..n_ev].iter().any(|&g| violated(g)) {
                    let (index, t_ev) = self.locate_event(events, n_ev, t, hh, t_new);
                    while n_out < t_out.len() && t_out[n_out] <= t_ev {
                        self.dense_at(t_out[n_out], t, hh, t_new);
                        out[n_out * n..(n_out + 1) * n].copy_from_slice(&self.dense);
                        n_out += 1;
                    }
                    self.dense_at(t_ev, t, hh, t_new);
                    self.x.copy_from_slice(&self.dense);
                    let status = OdeStatus::Event { index, t: t_ev };
                    return Ok(outcome(status, n_out, t_ev, stats));
                }
                self.g_old[..n_ev].copy_from_slice(&self.g_new[..n_ev]);
            }
            while n_out < t_out.len() && t_out[n_out] <= t_new {
                self.dense_at(t_out[n_out], t, hh, t_new);
                out[n_out * n..(n_out + 1) * n].copy_from_slice(&self.dense);
                n_out += 1;
            }
            std::mem::swap(&mut self.x, &mut self.x_new);
            std::mem::swap(&mut self.f0, &mut self.f1);
            t = t_new;
            match end {
                StepEnd::AtEnd => return Ok(outcome(OdeStatus::Completed, n_out, t, stats)),
                StepEnd::AtBreakpoint => {
                    while breakpoints.get(bp).is_some_and(|&b| b <= t) {
                        bp += 1;
                    }
                    // the right-hand side after the jump
                    sys.rhs(t, &self.x, &mut self.f0);
                    stats.rhs_evals += 1;
                    if !all_finite(&self.f0) {
                        return Ok(outcome(OdeStatus::NonFinite { t }, n_out, t, stats));
                    }
                    h = self.start_step(sys, t, &mut stats);
                    last_rejected = false;
                }
                StepEnd::Free => {
                    h = if last_rejected {
                        hh * fac.min(1.0)
                    } else {
                        hh * fac
                    };
                    last_rejected = false;
                }
            }
        }
    }

    /// `W = df/dx` at `(t, x)` by forward differences (`f0 = f(t, x)`), into `jac`.
    fn jacobian<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, stats: &mut OdeStats) {
        let n = self.dim;
        let Self {
            x, f0, y, rhs, jac, ..
        } = self;
        y.copy_from_slice(x);
        for j in 0..n {
            let xj = x[j];
            let delta = (f64::EPSILON * xj.abs().max(1e-5)).sqrt();
            y[j] = xj + delta;
            let delta = y[j] - xj;
            sys.rhs(t, y, rhs);
            for i in 0..n {
                jac[i * n + j] = (rhs[i] - f0[i]) / delta;
            }
            y[j] = xj;
        }
        stats.rhs_evals += n;
    }

    /// LU factorisation with partial pivoting of `I / (h gamma) - W` into `lu`, `piv`; `false`
    /// if it is singular or not finite.
    fn factor(&mut self, hh: f64) -> bool {
        let n = self.dim;
        let Self { jac, lu, piv, .. } = self;
        let d = 1.0 / (hh * GAMMA);
        for (l, &w) in lu.iter_mut().zip(jac.iter()) {
            *l = -w;
        }
        for i in 0..n {
            lu[i * n + i] += d;
        }
        for k in 0..n {
            let mut p = k;
            let mut best = lu[k * n + k].abs();
            for i in k + 1..n {
                let v = lu[i * n + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return false;
            }
            piv[k] = p;
            if p != k {
                for j in 0..n {
                    lu.swap(k * n + j, p * n + j);
                }
            }
            let inv = 1.0 / lu[k * n + k];
            for i in k + 1..n {
                let l = lu[i * n + k] * inv;
                lu[i * n + k] = l;
                if l != 0.0 {
                    for j in k + 1..n {
                        lu[i * n + j] -= l * lu[k * n + j];
                    }
                }
            }
        }
        true
    }

    /// Solves `(I / (h gamma) - W) z = b` in place (`b` in, `z` out) with the factors.
    fn solve(lu: &[f64], piv: &[usize], b: &mut [f64]) {
        let n = b.len();
        for k in 0..n {
            b.swap(k, piv[k]);
        }
        for i in 0..n {
            let mut s = b[i];
            for j in 0..i {
                s -= lu[i * n + j] * b[j];
            }
            b[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for j in i + 1..n {
                s -= lu[i * n + j] * b[j];
            }
            b[i] = s / lu[i * n + i];
        }
    }

    /// One trial step of size `hh` from `(t, x)` with `f0 = f(t, x)`: writes `x_new` and
    /// returns the scaled error norm. The stage at the step's end is evaluated at `t_full`.
    fn trial_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        hh: f64,
        t_full: f64,
    ) -> Trial {
        if !self.factor(hh) {
            return Trial::Failed;
        }
        let n = self.dim;
        let co = self.co;
        let Self {
            x,
            x_new,
            f0,
            y,
            rhs,
            u,
            lu,
            piv,
            settings,
            ..
        } = self;
        for i in 0..4 {
            let (done, rest) = u.split_at_mut(i);
            let ui = &mut rest[0];
            if i == 0 {
                ui.copy_from_slice(f0);
            } else {
                for k in 0..n {
                    let mut s = x[k];
                    for (j, uj) in done.iter().enumerate() {
                        s += co.a[i][j] * uj[k];
                    }
                    y[k] = s;
                }
                let ti = if co.t[i] >= 1.0 {
                    t_full
                } else {
                    t + co.t[i] * hh
                };
                sys.rhs(ti, y, rhs);
                for k in 0..n {
                    let mut s = rhs[k];
                    for (j, uj) in done.iter().enumerate() {
                        s += co.c[i][j] / hh * uj[k];
                    }
                    ui[k] = s;
                }
            }
            Self::solve(lu, piv, ui);
        }
        let mut sum = 0.0;
        for k in 0..n {
            let (mut dx, mut e) = (0.0, 0.0);
            for j in 0..4 {
                dx += co.m[j] * u[j][k];
                e += co.e[j] * u[j][k];
            }
            x_new[k] = x[k] + dx;
            if !x_new[k].is_finite() {
                return Trial::Failed;
            }
            let sk = settings.atol + settings.rtol * x[k].abs().max(x_new[k].abs());
            sum += (e / sk) * (e / sk);
        }
        let err = (sum / n as f64).sqrt();
        if err.is_finite() {
            Trial::Error(err)
        } else {
            Trial::Failed
        }
    }

    /// Initial step size at `(t, x)` with `f0 = f(t, x)`: `h_init` if set, else Hairer's
    /// heuristic for a third-order method (one extra evaluation).
    fn start_step<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, stats: &mut OdeStats) -> f64 {
        let s = self.settings;
        if let Some(h) = s.h_init {
            return h.min(s.h_max);
        }
        let n = self.dim;
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..n {
            let sk = s.atol + s.rtol * self.x[i].abs();
            dnf += (self.f0[i] / sk).powi(2);
            dny += (self.x[i] / sk).powi(2);
        }
        dnf /= n as f64;
        dny /= n as f64;
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            0.01 * (dny / dnf).sqrt()
        };
        h = h.min(s.h_max);
        for i in 0..n {
            self.y[i] = self.x[i] + h * self.f0[i];
        }
        sys.rhs(t + h, &self.y, &mut self.rhs);
        stats.rhs_evals += 1;
        let mut der2 = 0.0;
        for i in 0..n {
            let sk = s.atol + s.rtol * self.x[i].abs();
            der2 += ((self.rhs[i] - self.f0[i]) / sk).powi(2);
        }
        let der2 = (der2 / n as f64).sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if !der12.is_finite() {
            h * 1e-3
        } else if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(1.0 / 3.0)
        };
        (100.0 * h).min(h1).min(s.h_max)
    }

    /// The cubic Hermite interpolant of the step `[t, t_new]` at `tq`, into `dense`.
    fn dense_at(&mut self, tq: f64, t: f64, hh: f64, t_new: f64) {
        if tq >= t_new {
            self.dense.copy_from_slice(&self.x_new);
            return;
        }
        let th = ((tq - t) / hh).clamp(0.0, 1.0);
        let (th2, th3) = (th * th, th * th * th);
        let h00 = 2.0 * th3 - 3.0 * th2 + 1.0;
        let h10 = (th3 - 2.0 * th2 + th) * hh;
        let h01 = -2.0 * th3 + 3.0 * th2;
        let h11 = (th3 - th2) * hh;
        let Self {
            x,
            x_new,
            f0,
            f1,
            dense,
            ..
        } = self;
        for i in 0..x.len() {
            dense[i] = h00 * x[i] + h10 * f0[i] + h01 * x_new[i] + h11 * f1[i];
        }
    }

    /// Locates the earliest event crossing in the accepted step `[t, t_new]` by the Illinois
    /// method on the dense output (as Dormand-Prince does).
    fn locate_event<E: StopEvents + ?Sized>(
        &mut self,
        events: &E,
        n_ev: usize,
        t: f64,
        hh: f64,
        t_new: f64,
    ) -> (usize, f64) {
        let tol = self.settings.event_tol;
        let mut best = (usize::MAX, f64::INFINITY);
        for i in 0..n_ev {
            if self.g_new[i] > 0.0 {
                continue;
            }
            let (mut a, mut fa) = (t, self.g_old[i]);
            let (mut b, mut fb) = (t_new, self.g_new[i]);
            if a >= best.1 {
                continue;
            }
            let mut side = 0i8;
            for _ in 0..EVENT_MAX_ITER {
                if b - a <= tol {
                    break;
                }
                let mut c = if fb.is_finite() {
                    b - fb * (b - a) / (fb - fa)
                } else {
                    f64::NAN
                };
                if !(c > a && c < b) {
                    c = 0.5 * (a + b);
                    if !(c > a && c < b) {
                        break;
                    }
                }
                self.dense_at(c, t, hh, t_new);
                events.eval(c, &self.dense, &mut self.g_tmp[..n_ev]);
                let fc = self.g_tmp[i];
                if fc > 0.0 {
                    a = c;
                    fa = fc;
                    if side == 1 {
                        fb *= 0.5;
                    }
                    side = 1;
                } else {
                    b = c;
                    fb = fc;
                    if side == -1 {
                        fa *= 0.5;
                    }
                    side = -1;
                }
            }
            if b < best.1 {
                best = (i, b);
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::{Dopri5, Dopri5Settings, FnEvents, FnSystem, NoEvents};

    /// `x1' = cos t - x1^3`, `x2' = sin(2 t) - (1 + x1^2) x2`: nonlinear, non-autonomous,
    /// bounded.
    fn test_rhs(t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = t.cos() - x[0] * x[0] * x[0];
        dx[1] = (2.0 * t).sin() - (1.0 + x[0] * x[0]) * x[1];
    }

    /// One step from `(t, x)` with `W` as given; returns `(x_new, x_new - x_hat)`.
    fn one_step(w: &[f64], h: f64) -> (Vec<f64>, Vec<f64>) {
        let sys = FnSystem::new(2, test_rhs);
        let mut r = Rosenbrock::new(2, RosenbrockSettings::default()).unwrap();
        let t = 0.3;
        r.x.copy_from_slice(&[0.7, -0.4]);
        sys.rhs(t, &r.x.clone(), &mut r.f0);
        r.jac.copy_from_slice(w);
        assert!(matches!(r.trial_step(&sys, t, h, t + h), Trial::Error(_)));
        let co = r.co;
        let e = (0..2)
            .map(|k| (0..4).map(|j| co.e[j] * r.u[j][k]).sum())
            .collect();
        (r.x_new.clone(), e)
    }

    /// A reference step by Dormand-Prince at rtol 1e-13.
    fn reference(h: f64) -> Vec<f64> {
        let sys = FnSystem::new(2, test_rhs);
        let s = Dopri5Settings::default().with_tolerances(1e-13, 1e-15);
        let mut d = Dopri5::new(2, s).unwrap();
        let mut out = [0.0; 2];
        d.integrate(
            &sys,
            0.3,
            &[0.7, -0.4],
            &[0.3 + h],
            &mut out,
            &NoEvents,
            &[],
        )
        .unwrap();
        out.to_vec()
    }

    /// The local error of the third-order solution falls as `h^4` and the embedded estimate as
    /// `h^3`, for the exact Jacobian and for arbitrary `W` alike (a W-method): halving `h`
    /// divides them by about 16 and 8.
    #[test]
    fn local_errors_have_the_orders_of_a_w_method() {
        let exact_w = {
            let (x1, x2) = (0.7, -0.4);
            vec![-3.0 * x1 * x1, 0.0, -2.0 * x1 * x2, -(1.0 + x1 * x1)]
        };
        for w in [exact_w, vec![0.0; 4], vec![3.0, -1.0, 2.0, -5.0]] {
            let mut prev: Option<(f64, f64)> = None;
            for h in [0.04, 0.02, 0.01] {
                let (x, e) = one_step(&w, h);
                let r = reference(h);
                let err = ((x[0] - r[0]).powi(2) + (x[1] - r[1]).powi(2)).sqrt();
                let est = (e[0] * e[0] + e[1] * e[1]).sqrt();
                if let Some((pe, pest)) = prev {
                    let (p, q) = ((pe / err).log2(), (pest / est).log2());
                    assert!((3.6..4.6).contains(&p), "W {w:?}: local order {p}");
                    assert!((2.6..3.6).contains(&q), "W {w:?}: estimate order {q}");
                }
                prev = Some((err, est));
            }
        }
    }

    /// Prothero-Robinson `x' = lambda (x - g(t)) + g'(t)`, `x = g(t) = sin t`, with
    /// `lambda = -1e6`: the solution stays within the tolerance's scale of `sin t` in a few
    /// dozen steps, where Dormand-Prince needs its stability bound `|h lambda| < 3.3` (about a
    /// million steps over the span).
    #[test]
    fn stiff_problem_takes_accuracy_sized_steps() {
        let lambda = -1e6;
        let sys = FnSystem::new(1, move |t: f64, x: &[f64], dx: &mut [f64]| {
            dx[0] = lambda * (x[0] - t.sin()) + t.cos();
        });
        let s = RosenbrockSettings::default().with_tolerances(1e-6, 1e-9);
        let mut r = Rosenbrock::new(1, s).unwrap();
        let grid: Vec<f64> = (0..=40).map(|i| i as f64 * 0.1).collect();
        let mut out = vec![0.0; grid.len()];
        let o = r
            .integrate(&sys, 0.0, &[0.0], &grid, &mut out, &NoEvents, &[])
            .unwrap();
        assert_eq!(o.status, OdeStatus::Completed);
        assert!(o.stats.steps < 200, "{:?}", o.stats);
        for (t, x) in grid.iter().zip(&out) {
            assert!((x - t.sin()).abs() < 1e-5, "t {t}: {x} vs {}", t.sin());
        }
    }

    /// A smooth non-stiff problem at rtol 1e-8 agrees with Dormand-Prince at 1e-12 on the
    /// output grid (through the dense output) to the tolerance's scale.
    #[test]
    fn dense_output_agrees_with_a_tight_reference() {
        let sys = FnSystem::new(2, test_rhs);
        let grid: Vec<f64> = (0..=50).map(|i| i as f64 * 0.1).collect();
        let mut out = vec![0.0; 2 * grid.len()];
        let s = RosenbrockSettings::default().with_tolerances(1e-8, 1e-10);
        let mut r = Rosenbrock::new(2, s).unwrap();
        let o = r
            .integrate(&sys, 0.0, &[0.7, -0.4], &grid, &mut out, &NoEvents, &[])
            .unwrap();
        assert_eq!(o.status, OdeStatus::Completed);
        assert_eq!(o.n_out, grid.len());
        let mut reference = vec![0.0; 2 * grid.len()];
        let tight = Dopri5Settings::default().with_tolerances(1e-12, 1e-14);
        Dopri5::new(2, tight)
            .unwrap()
            .integrate(
                &sys,
                0.0,
                &[0.7, -0.4],
                &grid,
                &mut reference,
                &NoEvents,
                &[],
            )
            .unwrap();
        let worst = out
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6 && worst > 0.0, "worst {worst}");
    }

    /// An event is located on the dense output; a breakpoint's jump is honoured exactly.
    #[test]
    fn events_and_breakpoints() {
        // x' = 1 before t = 0.25, 3 after; the event x = 1 fires at t = 0.25 + 0.75 / 3.
        let sys = FnSystem::new(1, |t: f64, _x: &[f64], dx: &mut [f64]| {
            dx[0] = if t < 0.25 { 1.0 } else { 3.0 };
        });
        let ev = FnEvents::new(1, |_t: f64, x: &[f64], g: &mut [f64]| g[0] = 1.0 - x[0]);
        let grid = [0.0, 0.2, 0.4, 0.6, 1.0];
        let mut out = [0.0; 5];
        let mut r = Rosenbrock::new(1, RosenbrockSettings::default()).unwrap();
        let o = r
            .integrate(&sys, 0.0, &[0.0], &grid, &mut out, &ev, &[0.25])
            .unwrap();
        let OdeStatus::Event { index: 0, t } = o.status else {
            panic!("{:?}", o.status)
        };
        assert!((t - 0.5).abs() < 1e-9, "{t}");
        assert_eq!(o.n_out, 3);
        assert!(
            (out[1] - 0.2).abs() < 1e-12 && (out[2] - 0.7).abs() < 1e-9,
            "{out:?}"
        );
        assert!((r.state()[0] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn bad_settings_and_input_are_refused() {
        let d = RosenbrockSettings::default();
        for bad in [
            RosenbrockSettings { rtol: 0.0, ..d },
            RosenbrockSettings { atol: 0.0, ..d },
            RosenbrockSettings {
                jacobian_age: 0,
                ..d
            },
            RosenbrockSettings { fac_max: 0.5, ..d },
            RosenbrockSettings {
                h_max: f64::NAN,
                ..d
            },
        ] {
            assert!(Rosenbrock::new(2, bad).is_err(), "{bad:?}");
        }
        assert_eq!(Rosenbrock::new(0, d).unwrap_err(), OdeError::ZeroDimension);
        let sys = FnSystem::new(1, |_t: f64, x: &[f64], dx: &mut [f64]| dx[0] = -x[0]);
        let mut r = Rosenbrock::new(1, d).unwrap();
        let mut out = [0.0; 2];
        assert!(
            r.integrate(
                &sys,
                0.0,
                &[f64::NAN],
                &[0.0, 1.0],
                &mut out,
                &NoEvents,
                &[]
            )
            .is_err()
        );
    }
}
