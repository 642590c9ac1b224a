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
//! - `W` is the system's analytic Jacobian where it has one ([`OdeSystem::jacobian`]), else the
//!   forward-difference Jacobian `df/dx` (one right-hand side per state), taken at a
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
    /// The method. Default [`RosenbrockMethod::Ros34pw2`].
    pub method: RosenbrockMethod,
}

/// Which Rosenbrock method [`Rosenbrock`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RosenbrockMethod {
    /// ROS34PW2 (Rang and Angermann 2005): 4 stages, order 3(2), a W-method (its order holds
    /// for any `W`, so a lagged Jacobian is fine), cubic Hermite dense output.
    #[default]
    Ros34pw2,
    /// Rodas5P (Steinebach 2023): 8 stages, order 5(4), stiffly accurate, L-stable, with its
    /// own 4th-order dense output. Not a W-method: its order needs the exact Jacobian and the
    /// time derivative `df/dt` (both by forward differences at each Jacobian update), so keep
    /// [`RosenbrockSettings::jacobian_age`] at 1 unless measured otherwise.
    Rodas5p,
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
            method: RosenbrockMethod::Ros34pw2,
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

/// Most stages of a supported method (Rodas5P's).
const MAX_STAGES: usize = 8;

/// Rodas5P's `gamma` (Steinebach 2023, in the transformed form of Hairer-Wanner IV.7).
const RODAS5P_GAMMA: f64 = 0.211_937_563_194_290_14;
/// Rodas5P's `a_ij` (transformed, rows 2-6; rows 7 and 8 add the previous stage).
const RODAS5P_A: [[f64; 5]; 5] = [
    [3.0, 0.0, 0.0, 0.0, 0.0],
    [
        2.849_394_379_747_939,
        0.458_422_422_044_639_23,
        0.0,
        0.0,
        0.0,
    ],
    [
        -6.954_028_509_809_101,
        2.489_845_061_869_568,
        -10.358_996_098_473_584,
        0.0,
        0.0,
    ],
    [
        2.802_998_627_562_896_4,
        0.507_246_473_622_820_6,
        -0.398_831_254_177_052_4,
        -0.047_211_872_304_046_41,
        0.0,
    ],
    [
        -7.502_846_399_306_121,
        2.561_846_144_803_919,
        -11.627_539_656_261_098,
        -0.182_687_676_599_422_56,
        0.030_198_172_008_377_946,
    ],
];
/// Rodas5P's `C_ij` (transformed, rows 2-8).
const RODAS5P_C: [[f64; 7]; 7] = [
    [-14.155_112_264_123_755, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        -17.972_960_358_859_52,
        -2.859_693_295_451_294,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        147.121_502_757_117_16,
        -1.412_214_027_182_13,
        71.689_402_513_023_58,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        165.435_170_248_716_76,
        -0.459_282_345_649_112_6,
        42.909_383_369_586_03,
        -5.961_986_721_573_306,
        0.0,
        0.0,
        0.0,
    ],
    [
        24.854_864_614_690_072,
        -3.000_922_700_283_218_6,
        47.493_111_002_076_8,
        5.581_419_782_155_812_5,
        -0.661_069_182_524_947_1,
        0.0,
        0.0,
    ],
    [
        30.912_732_140_285_99,
        -3.120_824_334_993_797_4,
        77.799_546_460_708_92,
        34.286_460_282_947_83,
        -19.097_331_116_725_623,
        -28.087_943_162_872_662,
        0.0,
    ],
    [
        37.802_771_233_905_63,
        -3.257_196_902_907_227_6,
        112.269_188_494_963_27,
        66.934_723_124_404_7,
        -40.066_189_370_910_02,
        -54.667_802_628_779_68,
        -9.488_616_523_096_27,
    ],
];
/// Rodas5P's stage times `c_2 .. c_5` (stages 6-8 are at the step's end).
const RODAS5P_T: [f64; 4] = [
    0.635_812_689_582_870_4,
    0.409_579_839_339_753_5,
    0.976_930_672_506_071_6,
    0.428_840_360_955_866_4,
];
/// Rodas5P's `gamma_i = sum_j gamma_ij`, the weights of `h df/dt` in stages 1-5.
const RODAS5P_D: [f64; 5] = [
    0.211_937_563_194_290_14,
    -0.423_875_126_388_580_27,
    -0.338_462_712_623_592_4,
    1.804_645_287_288_273_4,
    2.325_825_639_765_069,
];
/// Rodas5P's dense output: three combinations of the stages (`h_ij`, rows 2-4 of the
/// published table), see [`Rosenbrock::dense_at`].
const RODAS5P_H: [[f64; 8]; 3] = [
    [
        25.948_786_856_663_858,
        -2.557_972_484_584_623_5,
        10.433_815_404_888_879,
        -2.367_925_102_268_520_4,
        0.524_948_541_321_073,
        1.124_108_831_045_040_4,
        0.427_287_619_443_187_4,
        -0.172_022_210_701_554_93,
    ],
    [
        -9.915_688_506_951_71,
        -0.968_994_459_411_515_4,
        3.043_803_724_297_845_3,
        -24.495_224_566_215_796,
        20.176_138_334_709_044,
        15.980_663_614_246_51,
        -6.789_040_303_419_874,
        -6.710_236_069_923_372,
    ],
    [
        11.419_903_575_922_262,
        2.887_964_514_613_699_4,
        72.921_379_959_960_29,
        80.125_118_346_226_43,
        -52.072_871_366_152_654,
        -59.789_936_252_667_29,
        -0.155_826_842_827_519_13,
        4.883_087_185_713_722,
    ],
];

/// A method's coefficients in the transformed variables (module docs).
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    /// Number of stages.
    s: usize,
    /// The diagonal `gamma`.
    gamma: f64,
    /// `A Gamma^-1`, strictly lower triangular.
    a: [[f64; MAX_STAGES]; MAX_STAGES],
    /// `-(Gamma^-1)` below the diagonal.
    c: [[f64; MAX_STAGES]; MAX_STAGES],
    /// Weights of `h df/dt` per stage (all zero for a W-method, which needs no `df/dt`).
    d: [f64; MAX_STAGES],
    /// `b Gamma^-1`.
    m: [f64; MAX_STAGES],
    /// `(b - b_hat) Gamma^-1`.
    e: [f64; MAX_STAGES],
    /// Stage times `sum_j alpha_ij` (`>= 1`: the step's end).
    t: [f64; MAX_STAGES],
    /// The step-size exponent `1 / (q + 1)`, `q` the embedded order.
    expo: f64,
    /// Rodas5P's dense-output combinations, `None`: the cubic Hermite interpolant.
    dense: Option<[[f64; MAX_STAGES]; 3]>,
}

impl Coefficients {
    fn of(method: RosenbrockMethod) -> Self {
        match method {
            RosenbrockMethod::Ros34pw2 => Self::ros34pw2(),
            RosenbrockMethod::Rodas5p => Self::rodas5p(),
        }
    }

    fn empty(s: usize, gamma: f64, expo: f64) -> Self {
        Coefficients {
            s,
            gamma,
            a: [[0.0; MAX_STAGES]; MAX_STAGES],
            c: [[0.0; MAX_STAGES]; MAX_STAGES],
            d: [0.0; MAX_STAGES],
            m: [0.0; MAX_STAGES],
            e: [0.0; MAX_STAGES],
            t: [0.0; MAX_STAGES],
            expo,
            dense: None,
        }
    }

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
        let mut co = Coefficients::empty(4, GAMMA, 1.0 / 3.0);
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

    /// Rodas5P: stages 7 and 8 start from the previous stage's point plus its increment, the
    /// solution adds the last; the error estimate is the last increment.
    fn rodas5p() -> Self {
        let mut co = Coefficients::empty(8, RODAS5P_GAMMA, 1.0 / 5.0);
        for (i, row) in RODAS5P_A.iter().enumerate() {
            co.a[i + 1][..5].copy_from_slice(row);
        }
        for i in 6..8 {
            co.a[i][..5].copy_from_slice(&RODAS5P_A[4]);
            for j in 5..i {
                co.a[i][j] = 1.0;
            }
        }
        co.m[..5].copy_from_slice(&RODAS5P_A[4]);
        co.m[5..8].fill(1.0);
        co.e[7] = 1.0;
        for (i, row) in RODAS5P_C.iter().enumerate() {
            co.c[i + 1][..7].copy_from_slice(row);
        }
        co.t[1..5].copy_from_slice(&RODAS5P_T);
        co.t[5..8].fill(1.0);
        co.d[..5].copy_from_slice(&RODAS5P_D);
        co.dense = Some(RODAS5P_H);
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
    /// The stages' increments (as many as the method has stages).
    u: Vec<Vec<f64>>,
    /// `df/dt` at the Jacobian's point (methods that use it).
    dfdt: Vec<f64>,
    /// Rodas5P's dense-output vectors of the last accepted step.
    kd: [Vec<f64>; 3],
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
        let co = Coefficients::of(settings.method);
        Ok(Self {
            settings,
            co,
            dim,
            x: v(),
            x_new: v(),
            f0: v(),
            f1: v(),
            y: v(),
            rhs: v(),
            u: (0..co.s).map(|_| v()).collect(),
            dfdt: v(),
            kd: [v(), v(), v()],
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
                self.jacobian(sys, t, t_stop, &mut stats);
                jac_age = Some(0);
            }
            let trial = self.trial_step(sys, t, hh, t_full);
            stats.rhs_evals += self.co.s - 1;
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
            let fac = (s.safety * err.max(1e-10).powf(-self.co.expo)).clamp(s.fac_min, s.fac_max);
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
            self.prepare_dense();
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

    /// `W = df/dx` at `(t, x)` (`f0 = f(t, x)`), into `jac`: the system's own
    /// ([`OdeSystem::jacobian`]) where it has one, else by forward differences, with the
    /// columns of the system's trailing quadrature states ([`OdeSystem::quadratures`]) zero. For a method that uses it, also `df/dt` by a forward difference in time (backward
    /// where the next stop point `t_stop`, a breakpoint, is within the difference).
    fn jacobian<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        t_stop: f64,
        stats: &mut OdeStats,
    ) {
        let n = self.dim;
        let coupled = n - sys.quadratures().min(n);
        let needs_dfdt = self.co.d.iter().any(|&d| d != 0.0);
        let Self {
            x,
            f0,
            y,
            rhs,
            jac,
            dfdt,
            ..
        } = self;
        let analytic = sys.jacobian(t, x, f0, jac);
        y.copy_from_slice(x);
        for j in 0..n {
            if analytic {
                break;
            }
            if j >= coupled {
                for i in 0..n {
                    jac[i * n + j] = 0.0;
                }
                continue;
            }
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
        if !analytic {
            stats.rhs_evals += coupled;
        }
        if needs_dfdt {
            let delta = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
            let mut tt = t + delta;
            if tt >= t_stop {
                tt = t - delta;
            }
            let delta = tt - t;
            sys.rhs(tt, x, rhs);
            for i in 0..n {
                dfdt[i] = (rhs[i] - f0[i]) / delta;
            }
            stats.rhs_evals += 1;
        }
    }

    /// LU factorisation with partial pivoting of `I / (h gamma) - W` into `lu`, `piv`; `false`
    /// if it is singular or not finite.
    fn factor(&mut self, hh: f64) -> bool {
        let n = self.dim;
        let Self { jac, lu, piv, .. } = self;
        let d = 1.0 / (hh * self.co.gamma);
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
            dfdt,
            lu,
            piv,
            settings,
            ..
        } = self;
        for i in 0..co.s {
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
            if co.d[i] != 0.0 {
                let dh = co.d[i] * hh;
                for k in 0..n {
                    ui[k] += dh * dfdt[k];
                }
            }
            Self::solve(lu, piv, ui);
        }
        let mut sum = 0.0;
        for k in 0..n {
            let (mut dx, mut e) = (0.0, 0.0);
            for j in 0..co.s {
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
            (0.01 / der12).powf(self.co.expo)
        };
        (100.0 * h).min(h1).min(s.h_max)
    }

    /// Rodas5P's dense-output vectors `kd_r = sum_j h_rj u_j` of the accepted step (nothing
    /// for the Hermite interpolant).
    fn prepare_dense(&mut self) {
        let Some(h) = self.co.dense else {
            return;
        };
        let Self { kd, u, .. } = self;
        for (r, kr) in kd.iter_mut().enumerate() {
            for k in 0..kr.len() {
                let mut s = 0.0;
                for (j, uj) in u.iter().enumerate() {
                    s += h[r][j] * uj[k];
                }
                kr[k] = s;
            }
        }
    }

    /// The dense output of the step `[t, t_new]` at `tq`, into `dense`: the cubic Hermite
    /// interpolant of `(x, f(x))` at both ends, or Rodas5P's
    /// `(1 - th) x + th (x_new + (1 - th) (kd_1 + th (kd_2 + th kd_3)))`.
    fn dense_at(&mut self, tq: f64, t: f64, hh: f64, t_new: f64) {
        if tq >= t_new {
            self.dense.copy_from_slice(&self.x_new);
            return;
        }
        let th = ((tq - t) / hh).clamp(0.0, 1.0);
        if self.co.dense.is_some() {
            let th1 = 1.0 - th;
            let Self {
                x,
                x_new,
                kd,
                dense,
                ..
            } = self;
            for i in 0..x.len() {
                dense[i] = th1 * x[i]
                    + th * (x_new[i] + th1 * (kd[0][i] + th * (kd[1][i] + th * kd[2][i])));
            }
            return;
        }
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

    /// The largest `|a_i - b_i|`.
    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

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

    /// Rodas5P with the exact Jacobian and `df/dt`: the local error falls as `h^6`, the
    /// embedded estimate as `h^5`; its dense output at mid-step as `h^5` (fourth order).
    #[test]
    fn rodas5p_local_errors_have_orders_five_and_four() {
        let sys = FnSystem::new(2, test_rhs);
        let settings = RosenbrockSettings {
            method: RosenbrockMethod::Rodas5p,
            ..Default::default()
        };
        let (t, x0) = (0.3, [0.7, -0.4]);
        let mut prev: Option<(f64, f64, f64)> = None;
        for h in [0.08, 0.04, 0.02] {
            let mut r = Rosenbrock::new(2, settings).unwrap();
            r.x.copy_from_slice(&x0);
            sys.rhs(t, &x0, &mut r.f0);
            let (x1, x2) = (x0[0], x0[1]);
            r.jac
                .copy_from_slice(&[-3.0 * x1 * x1, 0.0, -2.0 * x1 * x2, -(1.0 + x1 * x1)]);
            r.dfdt.copy_from_slice(&[-t.sin(), 2.0 * (2.0 * t).cos()]);
            assert!(matches!(r.trial_step(&sys, t, h, t + h), Trial::Error(_)));
            r.prepare_dense();
            let e = (r.u[7][0].powi(2) + r.u[7][1].powi(2)).sqrt();
            let rf = reference(h);
            let err = ((r.x_new[0] - rf[0]).powi(2) + (r.x_new[1] - rf[1]).powi(2)).sqrt();
            r.dense_at(t + 0.5 * h, t, h, t + h);
            let rm = reference(0.5 * h);
            let em = ((r.dense[0] - rm[0]).powi(2) + (r.dense[1] - rm[1]).powi(2)).sqrt();
            if let Some((pe, pest, pm)) = prev {
                let (p, q, d) = ((pe / err).log2(), (pest / e).log2(), (pm / em).log2());
                assert!((5.4..6.8).contains(&p), "local order {p} ({err:e})");
                assert!((4.4..5.8).contains(&q), "estimate order {q}");
                assert!((4.4..6.8).contains(&d), "dense order {d} ({em:e})");
            }
            prev = Some((err, e, em));
        }
    }

    /// Rodas5P on a whole run: the Prothero-Robinson problem in a few dozen steps, and a smooth
    /// problem at rtol 1e-8 within the tolerance's scale of a tight Dormand-Prince reference,
    /// on the output grid (its dense output), in fewer steps than ROS34PW2.
    #[test]
    fn rodas5p_runs_stiff_and_smooth_problems() {
        let rodas = RosenbrockSettings {
            method: RosenbrockMethod::Rodas5p,
            jacobian_age: 1,
            ..Default::default()
        };
        let lambda = -1e6;
        let stiff = FnSystem::new(1, move |t: f64, x: &[f64], dx: &mut [f64]| {
            dx[0] = lambda * (x[0] - t.sin()) + t.cos();
        });
        let grid: Vec<f64> = (0..=40).map(|i| i as f64 * 0.1).collect();
        let mut out = vec![0.0; grid.len()];
        // steps of at most 0.1 s: the error control alone lets them grow to ~0.5 s here (the
        // step ends are exact to 1e-9, the fourth-order dense output between them to 4e-3)
        let pr = RosenbrockSettings {
            h_max: 0.1,
            ..rodas
        };
        let mut r = Rosenbrock::new(1, pr.with_tolerances(1e-6, 1e-9)).unwrap();
        let o = r
            .integrate(&stiff, 0.0, &[0.0], &grid, &mut out, &NoEvents, &[])
            .unwrap();
        assert_eq!(o.status, OdeStatus::Completed);
        assert!(o.stats.steps < 100, "{:?}", o.stats);
        let worst = grid
            .iter()
            .zip(&out)
            .map(|(t, x)| (x - t.sin()).abs())
            .fold(0.0, f64::max);
        println!("Prothero-Robinson: {:?}, worst {worst:e}", o.stats);
        assert!(worst < 1e-6, "worst {worst}");
        let sys = FnSystem::new(2, test_rhs);
        let grid: Vec<f64> = (0..=50).map(|i| i as f64 * 0.1).collect();
        let mut reference = vec![0.0; 2 * grid.len()];
        let tight = Dopri5Settings::default().with_tolerances(1e-12, 1e-14);
        let x0 = [0.7, -0.4];
        Dopri5::new(2, tight)
            .unwrap()
            .integrate(&sys, 0.0, &x0, &grid, &mut reference, &NoEvents, &[])
            .unwrap();
        let mut steps = [0; 2];
        for (k, s) in [rodas, RosenbrockSettings::default()]
            .into_iter()
            .enumerate()
        {
            let mut out = vec![0.0; 2 * grid.len()];
            let mut r = Rosenbrock::new(2, s.with_tolerances(1e-8, 1e-10)).unwrap();
            let o = r
                .integrate(&sys, 0.0, &x0, &grid, &mut out, &NoEvents, &[])
                .unwrap();
            assert_eq!(o.status, OdeStatus::Completed);
            let worst = max_abs_diff(&out, &reference);
            assert!(worst < 1e-6 && worst > 0.0, "{k}: worst {worst}");
            steps[k] = o.stats.steps;
        }
        assert!(
            steps[0] * 2 < steps[1],
            "Rodas5P {} vs ROS34PW2 {}",
            steps[0],
            steps[1]
        );
    }

    /// Trailing quadrature states get zero Jacobian columns without evaluations.
    #[test]
    fn quadrature_columns_cost_nothing() {
        struct Quad;
        impl OdeSystem for Quad {
            fn dim(&self) -> usize {
                2
            }
            fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
                dx[0] = -x[0];
                dx[1] = x[0] * x[0];
            }
            fn quadratures(&self) -> usize {
                1
            }
        }
        let mut r = Rosenbrock::new(2, RosenbrockSettings::default()).unwrap();
        r.x.copy_from_slice(&[2.0, 5.0]);
        Quad.rhs(0.0, &[2.0, 5.0], &mut r.f0);
        let mut stats = OdeStats::default();
        r.jacobian(&Quad, 0.0, 1.0, &mut stats);
        assert_eq!(stats.rhs_evals, 1);
        assert_eq!(r.jac[1], 0.0);
        assert_eq!(r.jac[3], 0.0);
        assert!((r.jac[0] + 1.0).abs() < 1e-7 && (r.jac[2] - 4.0).abs() < 1e-6);
        // the full integral of x^2 = 4 e^-2t over [0, 1]: 2 (1 - e^-2)
        let s = RosenbrockSettings {
            method: RosenbrockMethod::Rodas5p,
            jacobian_age: 1,
            ..Default::default()
        };
        let mut r = Rosenbrock::new(2, s.with_tolerances(1e-10, 1e-12)).unwrap();
        let mut out = [0.0; 2];
        r.integrate(&Quad, 0.0, &[2.0, 0.0], &[1.0], &mut out, &NoEvents, &[])
            .unwrap();
        let exact = 2.0 * (1.0 - (-2.0f64).exp());
        assert!((out[1] - exact).abs() < 1e-8, "{} vs {exact}", out[1]);
    }

    /// A system's own Jacobian replaces the difference columns: Van der Pol (mu = 1000) on
    /// Rodas5P with the exact Jacobian takes no right-hand side per column, and ends where the
    /// finite-difference run ends, to the tolerance's scale.
    #[test]
    fn a_systems_jacobian_replaces_the_difference_columns() {
        struct Vdp(bool);
        impl OdeSystem for Vdp {
            fn dim(&self) -> usize {
                2
            }
            fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
                dx[0] = x[1];
                dx[1] = 1000.0 * ((1.0 - x[0] * x[0]) * x[1] - x[0]);
            }
            fn jacobian(&self, _t: f64, x: &[f64], _f: &[f64], jac: &mut [f64]) -> bool {
                if self.0 {
                    jac.copy_from_slice(&[
                        0.0,
                        1.0,
                        1000.0 * (-2.0 * x[0] * x[1] - 1.0),
                        1000.0 * (1.0 - x[0] * x[0]),
                    ]);
                }
                self.0
            }
        }
        let s = RosenbrockSettings {
            method: RosenbrockMethod::Rodas5p,
            jacobian_age: 1,
            ..Default::default()
        }
        .with_tolerances(1e-8, 1e-10);
        let run = |sys: &Vdp| {
            let mut r = Rosenbrock::new(2, s).unwrap();
            let mut out = [0.0; 2];
            let o = r
                .integrate(sys, 0.0, &[2.0, 0.0], &[1.0], &mut out, &NoEvents, &[])
                .unwrap();
            assert_eq!(o.status, OdeStatus::Completed);
            (out, o.stats)
        };
        let (exact, se) = run(&Vdp(true));
        let (fd, sf) = run(&Vdp(false));
        // per attempted step at most 7 stages, f(x_new) and df/dt: no columns
        let attempts = se.steps + se.rejected;
        assert!(se.rhs_evals <= 9 * attempts + 4, "{se:?}");
        assert!(se.rhs_evals < sf.rhs_evals, "{se:?} vs {sf:?}");
        assert!(max_abs_diff(&exact, &fd) < 1e-6, "{exact:?} vs {fd:?}");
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
        let worst = max_abs_diff(&out, &reference);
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
