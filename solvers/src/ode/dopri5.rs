//! Adaptive Dormand-Prince 5(4) with dense output, stop events and breakpoints.
//!
//! The method is the explicit Runge-Kutta pair of Dormand and Prince (1980) as implemented in
//! Hairer's DOPRI5 (Hairer, Norsett, Wanner, *Solving Ordinary Differential Equations I*,
//! 2nd ed., section II.4-II.6): FSAL (the 7th stage is the first stage of the next step), the
//! embedded 4th-order error estimate measured in the RMS norm with weights `atol + rtol *
//! max(|x_old|, |x_new|)`, the PI step-size controller (II.4, eq 4.13; `beta = 0` gives the
//! standard controller), the initial step heuristic (II.4, "starting step size"), and the
//! 4th-order continuous extension (Hairer's `CONTD5`) used both to sample the solution onto the
//! caller's output grid and to locate stop events by the Illinois method.

use super::{OdeError, OdeOutcome, OdeStats, OdeStatus, OdeSystem, StopEvents};

// Butcher tableau of Dormand-Prince 5(4).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus the embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output coefficients (Hairer's CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Event buffers reserved by [`Dopri5::new`]; more are allocated once, on first use.
const DEFAULT_EVENT_CAPACITY: usize = 8;
/// Iteration cap of the event root finder (it normally needs 5-15).
const EVENT_MAX_ITER: usize = 200;

/// Settings of [`Dopri5`]. Defaults are given per field; call [`validate`](Self::validate)
/// (done by [`Dopri5::new`]) before use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Settings {
    /// Relative tolerance, in `(0, 1)`. Default `1e-6`.
    pub rtol: f64,
    /// Absolute tolerance, `> 0` (the error weight is `atol + rtol * |x|`). Default `1e-9`.
    pub atol: f64,
    /// Initial step size; `None` (default) chooses it by Hairer's heuristic, also on every
    /// restart at a breakpoint.
    pub h_init: Option<f64>,
    /// Largest step size, `> 0` (may be infinite). Default `f64::INFINITY`.
    pub h_max: f64,
    /// Largest number of attempted (accepted plus rejected) steps per run, `>= 1`.
    /// Default `100_000`.
    pub max_steps: usize,
    /// Safety factor of the step-size controller, in `(0, 1)`. Default `0.9`.
    pub safety: f64,
    /// Smallest step-size ratio `h_new / h`, in `(0, 1]`. Default `0.2`.
    pub fac_min: f64,
    /// Largest step-size ratio `h_new / h`, `>= 1`. Default `10`.
    pub fac_max: f64,
    /// PI-controller gain `beta` in `[0, 0.2]` (Hairer II.4; `0` is the standard controller).
    /// Default `0.04`, DOPRI5's value.
    pub beta: f64,
    /// Absolute tolerance on located event times, `> 0`. Default `1e-12`.
    pub event_tol: f64,
}

impl Default for Dopri5Settings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_init: None,
            h_max: f64::INFINITY,
            max_steps: 100_000,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 10.0,
            beta: 0.04,
            event_tol: 1e-12,
        }
    }
}

impl Dopri5Settings {
    /// Sets `rtol` and `atol`.
    pub fn with_tolerances(mut self, rtol: f64, atol: f64) -> Self {
        self.rtol = rtol;
        self.atol = atol;
        self
    }

    /// Sets `h_max`.
    pub fn with_h_max(mut self, h_max: f64) -> Self {
        self.h_max = h_max;
        self
    }

    /// Sets `h_init`.
    pub fn with_h_init(mut self, h_init: f64) -> Self {
        self.h_init = Some(h_init);
        self
    }

    /// Sets `max_steps`.
    pub fn with_max_steps(mut self, max_steps: usize) -> Self {
        self.max_steps = max_steps;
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
        if !(0.0..=0.2).contains(&self.beta) {
            return bad("beta", self.beta, "must be in [0, 0.2]");
        }
        if !(self.event_tol > 0.0 && self.event_tol.is_finite()) {
            return bad("event_tol", self.event_tol, "must be positive and finite");
        }
        Ok(())
    }
}

/// Dormand-Prince 5(4) integrator: settings plus a workspace for one system dimension.
///
/// Build once with [`new`](Self::new) and call [`integrate`](Self::integrate) as often as
/// needed; runs do not allocate (except once, the first time more than 8 stop events are
/// passed; see [`reserve_events`](Self::reserve_events)).
#[derive(Debug, Clone)]
pub struct Dopri5 {
    settings: Dopri5Settings,
    dim: usize,
    x: Vec<f64>,
    x_new: Vec<f64>,
    y: Vec<f64>,
    k: [Vec<f64>; 7],
    r: [Vec<f64>; 4],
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

impl Dopri5 {
    /// Validates `settings` and allocates the workspace for systems of dimension `dim`.
    pub fn new(dim: usize, settings: Dopri5Settings) -> Result<Self, OdeError> {
        settings.validate()?;
        if dim == 0 {
            return Err(OdeError::ZeroDimension);
        }
        let v = || vec![0.0; dim];
        Ok(Self {
            settings,
            dim,
            x: v(),
            x_new: v(),
            y: v(),
            k: [v(), v(), v(), v(), v(), v(), v()],
            r: [v(), v(), v(), v()],
            dense: v(),
            g_old: vec![0.0; DEFAULT_EVENT_CAPACITY],
            g_new: vec![0.0; DEFAULT_EVENT_CAPACITY],
            g_tmp: vec![0.0; DEFAULT_EVENT_CAPACITY],
        })
    }

    /// The settings.
    pub fn settings(&self) -> &Dopri5Settings {
        &self.settings
    }

    /// The system dimension this workspace was built for.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The state at the end of the last run (at `OdeOutcome::t_end`: the final time, the event
    /// time, or the last accepted step before a failure).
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

    /// Integrates `x' = f(t, x)`, `x(t0) = x0`, from `t0` to the last output time.
    ///
    /// - `t_out`: sorted (non-decreasing) output times, all `>= t0`; the run ends at the last
    ///   one. Times equal to `t0` get `x0`. An empty grid is a no-op that completes at `t0`.
    /// - `out`: row-major `t_out.len() x dim` buffer (at least that long); row `i` receives the
    ///   state at `t_out[i]`, from the dense output (exactly the step end where they coincide).
    /// - `events`: stop events (see [`StopEvents`] for the sign convention); the run ends at the
    ///   earliest located crossing, the rows for `t_out[i] <= t_event` are written and
    ///   [`state`](Self::state) holds the state at the crossing. Pass [`NoEvents`](super::NoEvents)
    ///   or `&()` for none.
    /// - `breakpoints`: sorted times where the right-hand side jumps. No step crosses one: a step
    ///   ends exactly there (its last stages are evaluated just below it, at the next float
    ///   down), and the method restarts there with a fresh `f(t_b, x)` and a fresh initial step.
    ///   Breakpoints outside `(t0, t_end)` are ignored.
    ///
    /// Input errors (lengths, unsorted grids, non-finite input) return `Err` before any work;
    /// failures during the run are an [`OdeStatus`] in the outcome.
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

        sys.rhs(t, &self.x, &mut self.k[0]);
        stats.rhs_evals += 1;
        if !all_finite(&self.k[0]) {
            return Ok(outcome(OdeStatus::NonFinite { t }, n_out, t, stats));
        }
        let mut h = self.start_step(sys, t, &mut stats);
        let mut facold = 1e-4_f64;
        let mut last_rejected = false;
        let mut last_nonfinite = false;
        let expo1 = 0.2 - 0.75 * s.beta;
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
            // Reach the stop point exactly; stretch by up to 1% (within h_max) rather than leave
            // a sliver of a step.
            if t + hh >= t_stop || (t + 1.01 * hh >= t_stop && t_stop - t <= s.h_max) {
                hh = t_stop - t;
                end = stop_kind;
            } else if hh <= 10.0 * f64::EPSILON * t.abs() || hh < f64::MIN_POSITIVE {
                let status = if last_nonfinite {
                    OdeStatus::NonFinite { t }
                } else {
                    OdeStatus::StepSizeTooSmall { t }
                };
                return Ok(outcome(status, n_out, t, stats));
            }
            let t_full = match end {
                StepEnd::Free => t + hh,
                StepEnd::AtEnd => t_stop,
                // The left limit of the rhs: evaluate the last stages just below the jump.
                StepEnd::AtBreakpoint => t_stop.next_down().max(t),
            };
            let err = self.trial_step(sys, t, hh, t_full);
            stats.rhs_evals += 6;

            if !err.is_finite() {
                stats.rejected += 1;
                last_rejected = true;
                last_nonfinite = true;
                h = hh * s.fac_min.min(0.25);
                continue;
            }
            last_nonfinite = false;
            let fac11 = err.powf(expo1);
            if err > 1.0 {
                stats.rejected += 1;
                last_rejected = true;
                h = hh / (1.0 / s.fac_min).min(fac11 / s.safety);
                continue;
            }

            // Accepted.
            stats.steps += 1;
            let t_new = if end == StepEnd::Free { t + hh } else { t_stop };
            let mut dense_ready = false;
            if n_ev > 0 {
                events.eval(t_new, &self.x_new, &mut self.g_new[..n_ev]);
                if self.g_new[..n_ev].iter().any(|&g| violated(g)) {
                    self.prepare_dense(hh);
                    let (index, t_ev) = self.locate_event(events, n_ev, t, hh, t_new);
                    while n_out < t_out.len() && t_out[n_out] <= t_ev {
                        self.dense_at(t_out[n_out], t, hh, t_new);
                        out[n_out * n..(n_out + 1) * n].copy_from_slice(&self.dense);
                        n_out += 1;
                    }
                    self.dense_at(t_ev, t, hh, t_new);
                    self.x.copy_from_slice(&self.dense);
                    return Ok(outcome(
                        OdeStatus::Event { index, t: t_ev },
                        n_out,
                        t_ev,
                        stats,
                    ));
                }
                self.g_old[..n_ev].copy_from_slice(&self.g_new[..n_ev]);
            }
            while n_out < t_out.len() && t_out[n_out] <= t_new {
                if !dense_ready {
                    self.prepare_dense(hh);
                    dense_ready = true;
                }
                self.dense_at(t_out[n_out], t, hh, t_new);
                out[n_out * n..(n_out + 1) * n].copy_from_slice(&self.dense);
                n_out += 1;
            }
            std::mem::swap(&mut self.x, &mut self.x_new);
            t = t_new;
            if end == StepEnd::AtEnd {
                return Ok(outcome(OdeStatus::Completed, n_out, t, stats));
            }
            if end == StepEnd::AtBreakpoint {
                while breakpoints.get(bp).is_some_and(|&b| b <= t) {
                    bp += 1;
                }
                sys.rhs(t, &self.x, &mut self.k[0]);
                stats.rhs_evals += 1;
                if !all_finite(&self.k[0]) {
                    return Ok(outcome(OdeStatus::NonFinite { t }, n_out, t, stats));
                }
                h = self.start_step(sys, t, &mut stats);
                facold = 1e-4;
                last_rejected = false;
                continue;
            }
            self.k.swap(0, 6); // FSAL
            let fac =
                (fac11 / facold.powf(s.beta) / s.safety).clamp(1.0 / s.fac_max, 1.0 / s.fac_min);
            facold = err.max(1e-4);
            let mut h_new = hh / fac;
            if last_rejected {
                h_new = h_new.min(hh);
            }
            last_rejected = false;
            h = h_new;
        }
    }

    /// One trial step of size `hh` from `(t, x)` with `k[0] = f(t, x)`: writes the 5th-order
    /// solution to `x_new`, `k[6] = f(t_full, x_new)`, and returns the scaled error norm
    /// (non-finite if any value was).
    fn trial_step<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, hh: f64, t_full: f64) -> f64 {
        let Self {
            x,
            x_new,
            y,
            k,
            settings,
            ..
        } = self;
        let [k1, k2, k3, k4, k5, k6, k7] = k;
        let n = x.len();
        for i in 0..n {
            y[i] = x[i] + hh * A21 * k1[i];
        }
        sys.rhs(t + C2 * hh, y, k2);
        for i in 0..n {
            y[i] = x[i] + hh * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * hh, y, k3);
        for i in 0..n {
            y[i] = x[i] + hh * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * hh, y, k4);
        for i in 0..n {
            y[i] = x[i] + hh * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * hh, y, k5);
        for i in 0..n {
            y[i] =
                x[i] + hh * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t_full, y, k6);
        for i in 0..n {
            x_new[i] =
                x[i] + hh * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
        }
        sys.rhs(t_full, x_new, k7);
        let mut sum = 0.0;
        for i in 0..n {
            let e =
                hh * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sk = settings.atol + settings.rtol * x[i].abs().max(x_new[i].abs());
            sum += (e / sk) * (e / sk);
            if !(x_new[i].is_finite() && k7[i].is_finite()) {
                return f64::NAN;
            }
        }
        (sum / n as f64).sqrt()
    }

    /// Initial step size at `(t, x)` with `k[0] = f(t, x)`: `h_init` if set, else Hairer's
    /// heuristic (one extra rhs evaluation).
    fn start_step<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64, stats: &mut OdeStats) -> f64 {
        let s = self.settings;
        if let Some(h) = s.h_init {
            return h.min(s.h_max);
        }
        let n = self.dim;
        let (x, f0) = (&self.x, &self.k[0]);
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..n {
            let sk = s.atol + s.rtol * x[i].abs();
            dnf += (f0[i] / sk).powi(2);
            dny += (x[i] / sk).powi(2);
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
            self.y[i] = x[i] + h * f0[i];
        }
        sys.rhs(t + h, &self.y, &mut self.k[1]);
        stats.rhs_evals += 1;
        let mut der2 = 0.0;
        for i in 0..n {
            let sk = s.atol + s.rtol * self.x[i].abs();
            der2 += ((self.k[1][i] - self.k[0][i]) / sk).powi(2);
        }
        let der2 = (der2 / n as f64).sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if !der12.is_finite() {
            h * 1e-3
        } else if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        (100.0 * h).min(h1).min(s.h_max)
    }

    /// Continuous-extension coefficients of the step just taken (needs `x`, `x_new`, `k`).
    fn prepare_dense(&mut self, hh: f64) {
        let Self { x, x_new, k, r, .. } = self;
        let [r2, r3, r4, r5] = r;
        for i in 0..x.len() {
            let ydiff = x_new[i] - x[i];
            let bspl = hh * k[0][i] - ydiff;
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - hh * k[6][i] - bspl;
            r5[i] = hh
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
    }

    /// Dense output at time `tq` in `[t, t_new]` into `self.dense`.
    fn dense_at(&mut self, tq: f64, t: f64, hh: f64, t_new: f64) {
        if tq >= t_new {
            self.dense.copy_from_slice(&self.x_new);
            return;
        }
        let theta = ((tq - t) / hh).clamp(0.0, 1.0);
        let theta1 = 1.0 - theta;
        let Self { x, r, dense, .. } = self;
        for i in 0..x.len() {
            dense[i] = x[i]
                + theta * (r[0][i] + theta1 * (r[1][i] + theta * (r[2][i] + theta1 * r[3][i])));
        }
    }

    /// Locates the earliest event crossing in the accepted step `[t, t_new]` (events with
    /// `g_old > 0` and `g_new <= 0`) by the Illinois method on the dense output. Returns the
    /// event index and the crossing time: the left end of the final bracket is still alive, the
    /// returned time is its right end, where `g <= 0`, within `event_tol` of the crossing.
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
            // Only brackets that start before the best crossing found so far can beat it.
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

/// The stop-event convention: an event is violated unless `g > 0` (NaN counts as violated).
/// The start of a run, the same for every integrator: the rows at `t0` get `x0`, then a stop
/// event already violated at `t0` ends the run there, and so does an empty output grid or one
/// that ends at `t0`. `Ok((n_out, t_end))`: the rows written and the run's end; `Err`: the
/// outcome of a run that ended at `t0`. `g` holds the events' values at `t0` afterwards.
pub(super) fn start_run<E: StopEvents + ?Sized>(
    t0: f64,
    x0: &[f64],
    t_out: &[f64],
    out: &mut [f64],
    events: &E,
    g: &mut [f64],
) -> Result<(usize, f64), OdeOutcome> {
    let n = x0.len();
    let mut n_out = 0;
    let ended = |status, n_out| OdeOutcome {
        status,
        n_out,
        t_end: t0,
        stats: OdeStats::default(),
    };
    while n_out < t_out.len() && t_out[n_out] <= t0 {
        out[n_out * n..(n_out + 1) * n].copy_from_slice(x0);
        n_out += 1;
    }
    if !g.is_empty() {
        events.eval(t0, x0, g);
        if let Some(index) = g.iter().position(|&v| violated(v)) {
            return Err(ended(OdeStatus::Event { index, t: t0 }, n_out));
        }
    }
    match t_out.last() {
        Some(&t_end) if t_end > t0 => Ok((n_out, t_end)),
        _ => Err(ended(OdeStatus::Completed, n_out)),
    }
}

pub(super) fn violated(g: f64) -> bool {
    g.is_nan() || g <= 0.0
}

pub(super) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Shared input checks of the integrators: lengths, finiteness, sorted grids.
pub(super) fn check_inputs(
    n: usize,
    sys_dim: usize,
    t0: f64,
    x0: &[f64],
    t_out: &[f64],
    out: &[f64],
    breakpoints: &[f64],
) -> Result<(), OdeError> {
    let mismatch = |what, expected, got| {
        Err(OdeError::DimensionMismatch {
            what,
            expected,
            got,
        })
    };
    if sys_dim != n {
        return mismatch("system dimension", n, sys_dim);
    }
    if x0.len() != n {
        return mismatch("x0", n, x0.len());
    }
    if out.len() < t_out.len() * n {
        return mismatch("out (t_out.len() * dim)", t_out.len() * n, out.len());
    }
    if !t0.is_finite() {
        return Err(OdeError::NonFiniteInput { what: "t0" });
    }
    if !all_finite(x0) {
        return Err(OdeError::NonFiniteInput { what: "x0" });
    }
    check_grid("t_out", t_out, Some(t0))?;
    check_grid("breakpoints", breakpoints, None)
}

fn check_grid(what: &'static str, grid: &[f64], t0: Option<f64>) -> Result<(), OdeError> {
    if !all_finite(grid) {
        return Err(OdeError::NonFiniteInput { what });
    }
    if let (Some(t0), Some(&first)) = (t0, grid.first())
        && first < t0
    {
        return Err(OdeError::UnsortedGrid { what, index: 0 });
    }
    match grid.windows(2).position(|w| w[1] < w[0]) {
        Some(i) => Err(OdeError::UnsortedGrid { what, index: i + 1 }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::{FnSystem, NoEvents};

    #[test]
    fn settings_validation_rejects_bad_fields() {
        let d = Dopri5Settings::default();
        assert!(d.validate().is_ok());
        for bad in [
            Dopri5Settings { rtol: 0.0, ..d },
            Dopri5Settings {
                rtol: f64::NAN,
                ..d
            },
            Dopri5Settings { atol: -1.0, ..d },
            Dopri5Settings {
                h_init: Some(0.0),
                ..d
            },
            Dopri5Settings { h_max: 0.0, ..d },
            Dopri5Settings { max_steps: 0, ..d },
            Dopri5Settings { safety: 1.5, ..d },
            Dopri5Settings { fac_min: 0.0, ..d },
            Dopri5Settings { fac_max: 0.5, ..d },
            Dopri5Settings { beta: 0.5, ..d },
            Dopri5Settings {
                event_tol: 0.0,
                ..d
            },
        ] {
            assert!(
                matches!(bad.validate(), Err(OdeError::InvalidSetting { .. })),
                "{bad:?}"
            );
            assert!(Dopri5::new(2, bad).is_err());
        }
        assert_eq!(Dopri5::new(0, d).unwrap_err(), OdeError::ZeroDimension);
    }

    #[test]
    fn tableau_rows_sum_to_nodes() {
        let rows = [
            (A21, C2),
            (A31 + A32, C3),
            (A41 + A42 + A43, C4),
            (A51 + A52 + A53 + A54, C5),
            (A61 + A62 + A63 + A64 + A65, 1.0),
            (A71 + A73 + A74 + A75 + A76, 1.0),
        ];
        for (sum, c) in rows {
            assert!((sum - c).abs() < 1e-14, "{sum} vs {c}");
        }
        assert!((E1 + E3 + E4 + E5 + E6 + E7).abs() < 1e-15);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let sys = FnSystem::new(2, |_t: f64, x: &[f64], dx: &mut [f64]| {
            dx[0] = x[1];
            dx[1] = -x[0];
        });
        let mut s = Dopri5::new(2, Dopri5Settings::default()).unwrap();
        let mut out = [0.0; 4];
        let ok_x = [1.0, 0.0];
        let t = [0.5, 1.0];
        let e = |r: Result<OdeOutcome, OdeError>| r.unwrap_err();
        assert!(matches!(
            e(s.integrate(&sys, 0.0, &[1.0], &t, &mut out, &NoEvents, &[])),
            OdeError::DimensionMismatch { what: "x0", .. }
        ));
        assert!(matches!(
            e(s.integrate(&sys, 0.0, &ok_x, &t, &mut out[..3], &NoEvents, &[])),
            OdeError::DimensionMismatch { .. }
        ));
        assert!(matches!(
            e(s.integrate(&sys, 0.0, &ok_x, &[1.0, 0.5], &mut out, &NoEvents, &[])),
            OdeError::UnsortedGrid {
                what: "t_out",
                index: 1
            }
        ));
        assert!(matches!(
            e(s.integrate(&sys, 0.7, &ok_x, &t, &mut out, &NoEvents, &[])),
            OdeError::UnsortedGrid {
                what: "t_out",
                index: 0
            }
        ));
        assert!(matches!(
            e(s.integrate(&sys, 0.0, &[f64::NAN, 0.0], &t, &mut out, &NoEvents, &[])),
            OdeError::NonFiniteInput { what: "x0" }
        ));
        assert!(matches!(
            e(s.integrate(&sys, 0.0, &ok_x, &t, &mut out, &NoEvents, &[0.6, 0.2])),
            OdeError::UnsortedGrid {
                what: "breakpoints",
                ..
            }
        ));
        let sys3 = FnSystem::new(3, |_t: f64, _x: &[f64], _dx: &mut [f64]| {});
        assert!(matches!(
            e(s.integrate(&sys3, 0.0, &ok_x, &t, &mut out, &NoEvents, &[])),
            OdeError::DimensionMismatch {
                what: "system dimension",
                ..
            }
        ));
        // An empty grid is a no-op.
        let r = s
            .integrate(&sys, 0.0, &ok_x, &[], &mut out, &NoEvents, &[])
            .unwrap();
        assert_eq!((r.status, r.n_out), (OdeStatus::Completed, 0));
    }

    #[test]
    fn max_steps_is_a_status() {
        let sys = FnSystem::new(1, |_t: f64, x: &[f64], dx: &mut [f64]| dx[0] = -x[0]);
        let set = Dopri5Settings::default()
            .with_max_steps(3)
            .with_tolerances(1e-10, 1e-12);
        let mut s = Dopri5::new(1, set).unwrap();
        let mut out = [0.0; 1];
        let r = s
            .integrate(&sys, 0.0, &[1.0], &[10.0], &mut out, &NoEvents, &[])
            .unwrap();
        assert!(
            matches!(r.status, OdeStatus::MaxSteps { .. }),
            "{:?}",
            r.status
        );
        assert_eq!(r.n_out, 0);
        assert!(!r.status.is_success());
    }
}
