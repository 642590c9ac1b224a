//! Classical stability margins of a single loop `L = k (sI - A)^{-1} b` under negative
//! feedback (`u = -y`), continuous-time (`s = jw`) or sampled (`L(z)`, `z = e^{jwh}`, for the
//! zero-order-hold discretisation `(A, b)` of period `h`).
//!
//! - **Gain margins**: the loop with gain `kappa` in it, `1 + kappa L = 0`, loses stability where
//!   the Nyquist plot of `L` crosses the negative real axis at `-1/kappa`. The upward margin is
//!   the smallest such `kappa > 1`, the downward margin the largest `kappa < 1` (an open loop that
//!   is unstable needs a gain above some `kappa < 1`); either is unbounded when there is none.
//! - **Phase margin**: at every gain crossover `|L(jw_c)| = 1`, the phase change that takes
//!   `L(jw_c)` onto `-1`, `180 deg + arg L(jw_c)` wrapped to its distance from `-1` either way (a
//!   loop whose open loop is unstable can cross where a phase *lead* destabilises it); the worst
//!   (smallest) is reported, unbounded without a crossover.
//! - **Delay margin**: the smallest `lag_c / w_c` over the crossovers, `lag_c` the phase lag in
//!   `[0, 360)` degrees that reaches `-1`: the extra input delay the loop tolerates.
//!
//! The frequency response is evaluated on a logarithmic grid spanning the loop's dynamics, with
//! `A` reduced once to upper Hessenberg form so that each frequency costs one `O(n^2)` solve;
//! crossings found on the grid are refined by Brent's method. The margins are those of the nominal
//! closed loop, which must be stable (else they are undefined).
//!
//! **The range searched** ([`frequency_range`]): from a thousandth (`10^-decades`) of the
//! slowest mode of the open or the closed loop to a thousand times the fastest (continuous) or
//! to the Nyquist frequency `pi / h` (sampled), a mode's rate being `|s|` (sampled: `|ln z| / h`),
//! plus `w = 0`. An open-loop mode slower than a thousandth of the closed loop's slowest, or
//! than `sqrt(eps)` times the fastest mode, acts as an integrator: a joint without stiffness
//! (whose double zero eigenvalue round-off splits into `+-1e-8`), or one whose gravity load
//! nearly vanishes at the pose (`+-7e-4` rad/s under a closed loop at 8 rad/s). It sets no
//! bound of the range, and the open loop's `L(0)` is then no crossing: it is infinite, or a
//! number (`-1e8` to `-1e26`, gain factors of `1e-8` to `1e-26`) that only round-off or a
//! mode a thousand times slower than the loop makes. A margin with no crossing in the range is
//! unbounded (`"inf"`).

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::eigen::{EigenError, eigenvalues};

/// A margin: finite, unbounded (any amount is tolerated), or undefined (the nominal loop is
/// unstable, or the margin does not apply).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Margin {
    /// A finite value.
    Finite(f64),
    /// No finite limit.
    Unbounded,
    /// Not defined.
    Undefined,
}

impl Margin {
    /// The value, if finite.
    pub fn finite(self) -> Option<f64> {
        match self {
            Margin::Finite(v) => Some(v),
            _ => None,
        }
    }

    /// The value with an unbounded margin as `+inf` (`None` when undefined).
    pub fn value(self) -> Option<f64> {
        match self {
            Margin::Finite(v) => Some(v),
            Margin::Unbounded => Some(f64::INFINITY),
            Margin::Undefined => None,
        }
    }

    /// The smaller of two margins (undefined wins, unbounded loses).
    pub fn min(self, other: Margin) -> Margin {
        match (self.value(), other.value()) {
            (Some(a), Some(b)) => {
                let m = a.min(b);
                if m.is_finite() {
                    Margin::Finite(m)
                } else {
                    Margin::Unbounded
                }
            }
            _ => Margin::Undefined,
        }
    }
}

/// The margins of one loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopMargins {
    /// Largest factor the loop gain may grow by (> 1), linear.
    pub gain_up: Margin,
    /// Smallest factor the loop gain may shrink to (< 1), linear (unbounded: down to 0).
    pub gain_down: Margin,
    /// Worst phase margin (degrees).
    pub phase_deg: Margin,
    /// Delay margin (s).
    pub delay_s: Margin,
    /// The gain-crossover frequency of the worst phase margin (rad/s).
    pub gain_crossover: Option<f64>,
}

impl LoopMargins {
    /// All undefined (an unstable nominal loop).
    pub fn undefined() -> Self {
        LoopMargins {
            gain_up: Margin::Undefined,
            gain_down: Margin::Undefined,
            phase_deg: Margin::Undefined,
            delay_s: Margin::Undefined,
            gain_crossover: None,
        }
    }

    /// The symmetric gain margin in dB: the smaller of `20 log10(gain_up)` and
    /// `-20 log10(gain_down)` (how far the gain may move either way).
    pub fn gain_db(&self) -> Margin {
        let up = match self.gain_up {
            Margin::Finite(k) => Margin::Finite(20.0 * k.log10()),
            m => m,
        };
        let down = match self.gain_down {
            Margin::Finite(k) if k > 0.0 => Margin::Finite(-20.0 * k.log10()),
            Margin::Finite(_) => Margin::Unbounded,
            m => m,
        };
        up.min(down)
    }
}

/// Settings of [`loop_margins`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarginSettings {
    /// Frequencies of the grid (default 600).
    pub points: usize,
    /// Decades below the slowest and above the fastest mode covered (default 3).
    pub decades: f64,
    /// Resolution of each crossing's refinement: that of this many bisections of its grid
    /// interval (default 40).
    pub refine: usize,
}

impl Default for MarginSettings {
    fn default() -> Self {
        MarginSettings {
            points: 600,
            decades: 3.0,
            refine: 40,
        }
    }
}

/// Errors of [`loop_margins`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MarginError {
    /// Shapes do not agree.
    #[error("margins: {0}")]
    Shape(String),
    /// A non-finite entry.
    #[error("margins: the loop has a non-finite entry")]
    NonFinite,
    /// The eigenvalues of the open or the closed loop could not be computed.
    #[error("margins: {0}")]
    Eigen(#[from] EigenError),
}

/// `L(s) = k (sI - A)^{-1} b` evaluated cheaply: `A` in Hessenberg form `H = Q^T A Q`, so
/// `L = (kQ) (sI - H)^{-1} (Q^T b)`.
struct Response {
    n: usize,
    /// `H`, row-major.
    h: Vec<f64>,
    qb: Vec<f64>,
    kq: Vec<f64>,
}

/// [`Response::at`]'s working set, one per thread evaluating: the working row of the
/// elimination and the running sums of the transposed solve, real and imaginary parts apart
/// (so that the row loops vectorise), four vectors of length `n`.
struct Scratch {
    w_re: Vec<f64>,
    w_im: Vec<f64>,
    acc_re: Vec<f64>,
    acc_im: Vec<f64>,
}

impl Response {
    fn new(a: &DMatrix<f64>, b: &[f64], k: &[f64]) -> Self {
        let n = a.nrows();
        let hess = a.clone().hessenberg();
        let q = hess.q();
        let h = hess.h();
        let qb = q.transpose() * DVector::from_column_slice(b);
        let kq = q.transpose() * DVector::from_column_slice(k);
        Response {
            n,
            h: h.transpose().as_slice().to_vec(),
            qb: qb.as_slice().to_vec(),
            kq: kq.as_slice().to_vec(),
        }
    }

    /// A scratch for [`Response::at`].
    fn scratch(&self) -> Scratch {
        let n = self.n;
        Scratch {
            w_re: vec![0.0; n],
            w_im: vec![0.0; n],
            acc_re: vec![0.0; n],
            acc_im: vec![0.0; n],
        }
    }

    /// `L(s)` by Gaussian elimination on the Hessenberg matrix `M = sI - H` (partial pivoting
    /// between adjacent rows), without allocating, in one pass over the rows of `H`: row `c + 1`
    /// of `M` is untouched until step `c`, so only the working row is kept; each finished row
    /// `U_c` of the triangular factor enters the transposed solve `U^T z = kQ` at once
    /// (`acc_j = sum_{i<j} z_i U_ij`), and `L = z . r` with `r` the eliminated right-hand side.
    /// The working set is two complex vectors of length `n`, held as real and imaginary parts
    /// (the `O(n)` row updates, the whole cost at large `n`, are then plain vectorisable loops;
    /// the arithmetic is that of `Complex64`'s, term for term).
    fn at(&self, s: Complex64, scratch: &mut Scratch) -> Complex64 {
        let n = self.n;
        let zero = Complex64::new(0.0, 0.0);
        let inf = Complex64::new(f64::INFINITY, 0.0);
        let Scratch {
            w_re,
            w_im,
            acc_re,
            acc_im,
        } = scratch;
        for ((wr, wi), hj) in w_re.iter_mut().zip(w_im.iter_mut()).zip(&self.h[..n]) {
            *wr = -hj;
            *wi = 0.0;
        }
        w_re[0] += s.re;
        w_im[0] += s.im;
        acc_re.fill(0.0);
        acc_im.fill(0.0);
        let get = |re: &[f64], im: &[f64], j: usize| Complex64::new(re[j], im[j]);
        // the working row's right-hand side, and L accumulated row by row
        let mut rw = Complex64::new(self.qb[0], 0.0);
        let mut l = zero;
        for c in 0..n {
            let wc = get(w_re, w_im, c);
            let accc = get(acc_re, acc_im, c);
            if c + 1 == n {
                if wc.norm_sqr() == 0.0 {
                    return inf;
                }
                l += (self.kq[c] - accc) / wc * rw;
                break;
            }
            // row c + 1 of M: -H[c + 1][j] for j >= c, plus s on the diagonal
            let row = &self.h[(c + 1) * n..(c + 2) * n];
            let below = Complex64::new(-row[c], 0.0);
            let diag = s - row[c + 1];
            let r_below = Complex64::new(self.qb[c + 1], 0.0);
            let w1 = get(w_re, w_im, c + 1);
            let acc1 = get(acc_re, acc_im, c + 1);
            let tail = c + 2..n;
            if below.norm_sqr() > wc.norm_sqr() {
                // the row below is the pivot row U_c; the working row is eliminated by it
                let piv = below;
                let f = wc / piv;
                let z = (self.kq[c] - accc) / piv;
                l += z * r_below;
                let (a1, w1) = (acc1 + z * diag, w1 - f * diag);
                (acc_re[c + 1], acc_im[c + 1], w_re[c + 1], w_im[c + 1]) =
                    (a1.re, a1.im, w1.re, w1.im);
                // p = -H[c + 1][j], real
                eliminate_by_row_below(
                    &row[tail.clone()],
                    (z, f),
                    (&mut acc_re[tail.clone()], &mut acc_im[tail.clone()]),
                    (&mut w_re[tail.clone()], &mut w_im[tail]),
                );
                rw -= f * r_below;
            } else {
                // the working row is the pivot row U_c; it eliminates the row below
                let piv = wc;
                if piv.norm_sqr() == 0.0 {
                    return inf;
                }
                let f = below / piv;
                let z = (self.kq[c] - accc) / piv;
                l += z * rw;
                let (a1, w1) = (acc1 + z * w1, diag - f * w1);
                (acc_re[c + 1], acc_im[c + 1], w_re[c + 1], w_im[c + 1]) =
                    (a1.re, a1.im, w1.re, w1.im);
                eliminate_row_below(
                    &row[tail.clone()],
                    (z, f),
                    (&mut acc_re[tail.clone()], &mut acc_im[tail.clone()]),
                    (&mut w_re[tail.clone()], &mut w_im[tail]),
                );
                rw = r_below - f * rw;
            }
        }
        l
    }
}

/// The tail of [`Response::at`]'s step when the row below pivots: with `p_j = -row_j` (real),
/// `acc_j += z p_j` and `w_j -= f p_j`.
fn eliminate_by_row_below(
    row: &[f64],
    (z, f): (Complex64, Complex64),
    (acc_re, acc_im): (&mut [f64], &mut [f64]),
    (w_re, w_im): (&mut [f64], &mut [f64]),
) {
    let it = row
        .iter()
        .zip(acc_re.iter_mut().zip(acc_im.iter_mut()))
        .zip(w_re.iter_mut().zip(w_im.iter_mut()));
    for ((r, (ar, ai)), (wr, wi)) in it {
        let p = -r;
        *ar += z.re * p;
        *ai += z.im * p;
        *wr -= f.re * p;
        *wi -= f.im * p;
    }
}

/// The tail of [`Response::at`]'s step when the working row pivots: with `p_j = w_j`,
/// `acc_j += z p_j` and `w_j = -row_j - f p_j`.
fn eliminate_row_below(
    row: &[f64],
    (z, f): (Complex64, Complex64),
    (acc_re, acc_im): (&mut [f64], &mut [f64]),
    (w_re, w_im): (&mut [f64], &mut [f64]),
) {
    let it = row
        .iter()
        .zip(acc_re.iter_mut().zip(acc_im.iter_mut()))
        .zip(w_re.iter_mut().zip(w_im.iter_mut()));
    for ((r, (ar, ai)), (wr, wi)) in it {
        let (pr, pi) = (*wr, *wi);
        *ar += z.re * pr - z.im * pi;
        *ai += z.re * pi + z.im * pr;
        *wr = -r - (f.re * pr - f.im * pi);
        *wi = 0.0 - (f.re * pi + f.im * pr);
    }
}

/// A mode's continuous-time rate: `|s|`, or `|ln z| / h` for a sampled loop.
fn rate(ev: Complex64, period: Option<f64>) -> f64 {
    match period {
        None => ev.norm(),
        Some(h) => (ev.ln() / h).norm(),
    }
}

/// The loop's modes as [`frequency_range`] sees them.
struct Modes {
    /// Rates of the open loop's eigenvalues.
    open: Vec<f64>,
    /// Rates of the closed loop's eigenvalues.
    closed: Vec<f64>,
    /// Open-loop rates at or below this act as integrators: the larger of `sqrt(eps)` times
    /// the fastest rate (round-off) and `10^-decades` times the closed loop's slowest.
    zero: f64,
}

impl Modes {
    /// From the eigenvalues of the open and the closed loop.
    fn new(open: &[Complex64], closed: &[Complex64], period: Option<f64>, decades: f64) -> Self {
        let rates = |eigs: &[Complex64]| -> Vec<f64> {
            eigs.iter()
                .map(|&e| rate(e, period))
                .filter(|r| r.is_finite())
                .collect()
        };
        let (open, closed) = (rates(open), rates(closed));
        let fastest = open.iter().chain(&closed).fold(0.0f64, |m, &r| m.max(r));
        let slowest_closed = closed.iter().fold(f64::INFINITY, |m, &r| m.min(r));
        let zero = (f64::EPSILON.sqrt() * fastest).max(if slowest_closed.is_finite() {
            slowest_closed * 10f64.powf(-decades)
        } else {
            0.0
        });
        Modes { open, closed, zero }
    }

    /// Whether the open loop has a mode that acts as an integrator: `L(0)` is then infinite
    /// (or a number only round-off or a mode slower than anything the loop does makes).
    fn open_loop_integrates(&self) -> bool {
        self.open.iter().any(|&r| r <= self.zero)
    }
}

/// The frequency range `(w_lo, w_hi)` searched for crossings (rad/s): `10^-decades` times the
/// slowest mode of the open or closed loop that is not a numerical zero, to `10^decades` times
/// the fastest (continuous) or `pi / h` (sampled; see the [module docs](self)).
pub fn frequency_range(
    a: &DMatrix<f64>,
    b: &[f64],
    k: &[f64],
    period: Option<f64>,
    decades: f64,
) -> (f64, f64) {
    let closed = a - DVector::from_column_slice(b) * DVector::from_column_slice(k).transpose();
    // the loop's modes (none where an eigenvalue problem fails: the range is then empty)
    let open = eigenvalues(a).unwrap_or_default();
    let closed = eigenvalues(&closed).unwrap_or_default();
    band(
        &Modes::new(&open, &closed, period, decades),
        period,
        decades,
    )
}

fn band(modes: &Modes, period: Option<f64>, decades: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi: f64 = 0.0;
    let open = modes.open.iter().filter(|&&r| r > modes.zero);
    for &r in open.chain(&modes.closed) {
        if r > 0.0 {
            lo = lo.min(r);
            hi = hi.max(r);
        }
    }
    if !lo.is_finite() {
        lo = 1.0;
        hi = 1.0;
    }
    let scale = 10f64.powf(decades);
    let w_lo = lo / scale;
    let w_hi = match period {
        None => hi * scale,
        Some(h) => std::f64::consts::PI / h,
    };
    (w_lo, w_hi.max(w_lo * 10.0))
}

/// Refines a root of `f` between `a` and `b > a > 0` (where it changes sign: `fa = f(a)` and
/// `fb = f(b)` are known, the grid's values) in `t = ln w` by
/// Brent's method (R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 4:
/// inverse quadratic interpolation and secant steps, safeguarded by bisection) to the
/// resolution `steps` bisections of `[ln a, ln b]` would reach: the same root as bisection to
/// that resolution in about a quarter of the evaluations of `f` (the frequency response, the
/// margins' cost on large loops). A non-finite value of `f` counts as a large one of its sign
/// (NaN as positive).
fn refine_root(
    f: &dyn Fn(f64) -> f64,
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
    steps: usize,
) -> f64 {
    let finite = |v: f64| {
        if v.is_nan() {
            f64::MAX
        } else {
            v.clamp(-f64::MAX, f64::MAX)
        }
    };
    let g = |t: f64| finite(f(t.exp()));
    let (mut a, mut b) = (a.ln(), b.ln());
    let tol = (b - a).abs() * 0.5f64.powi(steps.min(1000) as i32);
    let (mut fa, mut fb) = (finite(fa), finite(fb));
    let (mut c, mut fc) = (a, fa);
    let (mut d, mut e) = (b - a, b - a);
    // typically under a dozen evaluations; the cap (bisection alone needs `steps`) bounds
    // pathological cases, the result staying inside the bracket
    for _ in 0..4 * steps + 16 {
        if fb == 0.0 {
            break;
        }
        if (fb > 0.0) == (fc > 0.0) {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 {
            break;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * xm * s, 1.0 - s)
            } else {
                let (qa, r) = (fa / fc, fb / fc);
                (
                    s * (2.0 * xm * qa * (qa - r) - (b - a) * (r - 1.0)),
                    (qa - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = g(b);
    }
    b.exp()
}

/// The stability margins of `L = k (sI - A)^{-1} b` (or its sampled counterpart with period
/// `period`, `A` and `b` then being the discrete-time `Ad` and `bd`).
pub fn loop_margins(
    a: &DMatrix<f64>,
    b: &[f64],
    k: &[f64],
    period: Option<f64>,
    settings: &MarginSettings,
) -> Result<LoopMargins, MarginError> {
    check_loop(a, b, k)?;
    let closed = a - DVector::from_column_slice(b) * DVector::from_column_slice(k).transpose();
    loop_margins_with(a, b, k, period, &eigenvalues(&closed)?, settings)
}

/// [`loop_margins`] given the eigenvalues of the closed loop `A - b k^T`: the loops of a
/// multi-input plant broken one channel at a time (the others closed inside `A`) share that
/// closed loop, so its eigenvalues are computed once for all of them.
pub fn loop_margins_with(
    a: &DMatrix<f64>,
    b: &[f64],
    k: &[f64],
    period: Option<f64>,
    closed_eigenvalues: &[Complex64],
    settings: &MarginSettings,
) -> Result<LoopMargins, MarginError> {
    check_loop(a, b, k)?;
    if !closed_loop_stable(closed_eigenvalues, period) {
        return Ok(LoopMargins::undefined());
    }
    OpenLoop::new(a, b, k)?.margins(period, closed_eigenvalues, settings)
}

/// Whether the closed loop with eigenvalues `ev` is stable (continuous, or sampled with
/// `period`).
fn closed_loop_stable(ev: &[Complex64], period: Option<f64>) -> bool {
    ev.iter().all(|e| match period {
        None => e.re < 0.0,
        Some(_) => e.norm() < 1.0,
    })
}

/// From this size on the open loop's eigenvalues and Hessenberg form are computed side by side,
/// and the frequency grid is evaluated in parallel (each frequency is independent of the
/// others, so the margins do not depend on the thread count).
const PARALLEL_MIN_DIM: usize = 64;

/// The part of a loop's margins that does not depend on its closed loop: the open loop's
/// eigenvalues and its frequency response `L(s) = k (sI - A)^{-1} b` (the Hessenberg form of
/// `A`). Formed side by side with the closed loop's eigenvalues where both are needed
/// ([`loop_margins_with`] is [`OpenLoop::new`], then [`OpenLoop::margins`]).
pub struct OpenLoop {
    open: Vec<Complex64>,
    resp: Response,
}

impl OpenLoop {
    /// The open loop `(A, b, k)` (`A`, `b` the sampled `Ad`, `bd` for a sampled loop).
    pub fn new(a: &DMatrix<f64>, b: &[f64], k: &[f64]) -> Result<Self, MarginError> {
        check_loop(a, b, k)?;
        let (open, resp) = if a.nrows() >= PARALLEL_MIN_DIM {
            rayon::join(|| eigenvalues(a), || Response::new(a, b, k))
        } else {
            (eigenvalues(a), Response::new(a, b, k))
        };
        Ok(OpenLoop { open: open?, resp })
    }

    /// The margins, given the eigenvalues of the closed loop (undefined where it is unstable).
    pub fn margins(
        &self,
        period: Option<f64>,
        closed_eigenvalues: &[Complex64],
        settings: &MarginSettings,
    ) -> Result<LoopMargins, MarginError> {
        if !closed_loop_stable(closed_eigenvalues, period) {
            return Ok(LoopMargins::undefined());
        }
        let resp = &self.resp;
        let s_of = |w: f64| match period {
            None => Complex64::new(0.0, w),
            Some(h) => Complex64::from_polar(1.0, w * h),
        };
        let scratch = std::cell::RefCell::new(resp.scratch());
        let l_s = |s: Complex64| -> Complex64 { resp.at(s, &mut scratch.borrow_mut()) };
        let l_at = |w: f64| -> Complex64 { l_s(s_of(w)) };
        let modes = Modes::new(&self.open, closed_eigenvalues, period, settings.decades);
        let (w_lo, w_hi) = band(&modes, period, settings.decades);
        let np = settings.points.max(16);
        let ws: Vec<f64> = (0..np)
            .map(|i| w_lo * (w_hi / w_lo).powf(i as f64 / (np - 1) as f64))
            .collect();
        let ls: Vec<Complex64> = if resp.n >= PARALLEL_MIN_DIM {
            use rayon::prelude::*;
            ws.par_iter()
                .map_init(|| resp.scratch(), |scr, &w| resp.at(s_of(w), scr))
                .collect()
        } else {
            ws.iter().map(|&w| l_at(w)).collect()
        };
        let dc = !modes.open_loop_integrates();
        let mut critical = critical_gains(&ws, &ls, &l_at, &l_s, period, dc, settings);
        critical.sort_by(f64::total_cmp);
        let gain_up = critical
            .iter()
            .copied()
            .find(|&c| c > 1.0)
            .map_or(Margin::Unbounded, Margin::Finite);
        let gain_down = critical
            .iter()
            .rev()
            .copied()
            .find(|&c| c < 1.0)
            .map_or(Margin::Unbounded, Margin::Finite);
        let (phase_deg, delay_s, gain_crossover) = phase_margins(&ws, &ls, &l_at, settings);
        Ok(LoopMargins {
            gain_up,
            gain_down,
            phase_deg,
            delay_s,
            gain_crossover,
        })
    }
}

/// Shapes and finiteness of a loop `(A, b, k)`.
fn check_loop(a: &DMatrix<f64>, b: &[f64], k: &[f64]) -> Result<(), MarginError> {
    let n = a.nrows();
    if a.ncols() != n || b.len() != n || k.len() != n {
        return Err(MarginError::Shape(format!(
            "A is {}x{}, b has {} entries, k has {}: expected n x n, n, n",
            a.nrows(),
            a.ncols(),
            b.len(),
            k.len()
        )));
    }
    if a.iter().chain(b).chain(k).any(|v| !v.is_finite()) {
        return Err(MarginError::NonFinite);
    }
    Ok(())
}

/// The gains `kappa > 0` at which `1 + kappa L` has a root on the stability boundary: crossings
/// of the negative real axis by the Nyquist plot on the grid, at `w = 0` where `dc` (the open
/// loop has no zero mode, so `L(0)` is finite) and (sampled) at Nyquist too.
fn critical_gains(
    ws: &[f64],
    ls: &[Complex64],
    l_at: &dyn Fn(f64) -> Complex64,
    l_s: &dyn Fn(Complex64) -> Complex64,
    period: Option<f64>,
    dc: bool,
    settings: &MarginSettings,
) -> Vec<f64> {
    let mut out = Vec::new();
    let mut push = |l: Complex64| {
        if l.re < 0.0 && l.re.is_finite() {
            out.push(-1.0 / l.re);
        }
    };
    // w = 0 (s = 0 or z = 1): L is real there
    if dc {
        push(l_s(match period {
            None => Complex64::new(0.0, 0.0),
            Some(_) => Complex64::new(1.0, 0.0),
        }));
    }
    if period.is_some() {
        push(l_s(Complex64::new(-1.0, 0.0)));
    }
    let im = |w: f64| l_at(w).im;
    for i in 1..ws.len() {
        let (a, b) = (ls[i - 1].im, ls[i].im);
        if a.is_finite() && b.is_finite() && (a < 0.0) != (b < 0.0) {
            let w = refine_root(&im, (ws[i - 1], a), (ws[i], b), settings.refine);
            push(l_at(w));
        }
    }
    out
}

/// The worst phase margin, the delay margin and the worst margin's crossover frequency.
fn phase_margins(
    ws: &[f64],
    ls: &[Complex64],
    l_at: &dyn Fn(f64) -> Complex64,
    settings: &MarginSettings,
) -> (Margin, Margin, Option<f64>) {
    let mag = |w: f64| l_at(w).norm() - 1.0;
    let mut worst: Option<(f64, f64)> = None;
    let mut delay = f64::INFINITY;
    for i in 1..ws.len() {
        let (a, b) = (ls[i - 1].norm() - 1.0, ls[i].norm() - 1.0);
        if a.is_finite() && b.is_finite() && (a < 0.0) != (b < 0.0) {
            let w = refine_root(&mag, (ws[i - 1], a), (ws[i], b), settings.refine);
            let l = l_at(w);
            // the phase lag that takes L(jw) = e^{j phi} onto -1: (phi + 180) mod 360, in
            // [0, 360); the phase margin is the distance to -1 either way (lag or lead), the
            // delay margin the lag a delay adds (w tau)
            let lag = (180.0 + l.arg().to_degrees()).rem_euclid(360.0);
            let pm = lag.min(360.0 - lag);
            if worst.is_none_or(|(p, _)| pm < p) {
                worst = Some((pm, w));
            }
            delay = delay.min(lag.to_radians() / w);
        }
    }
    match worst {
        None => (Margin::Unbounded, Margin::Unbounded, None),
        Some((pm, w)) => (Margin::Finite(pm), Margin::Finite(delay), Some(w)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    fn m(a: DMatrix<f64>, b: &[f64], k: &[f64]) -> LoopMargins {
        loop_margins(&a, b, k, None, &MarginSettings::default()).unwrap()
    }

    #[test]
    fn first_order_loop_has_unbounded_gain_margins_and_a_closed_form_phase_margin() {
        // L = K / (s + a): |L| = 1 at w = sqrt(K^2 - a^2); PM = 180 - atan(w / a)
        let (a, kk) = (1.0, 4.0);
        let r = m(dmatrix![-a], &[1.0], &[kk]);
        assert_eq!(r.gain_up, Margin::Unbounded);
        assert_eq!(r.gain_down, Margin::Unbounded);
        let wc: f64 = (kk * kk - a * a).sqrt();
        let pm = 180.0 - (wc / a).atan().to_degrees();
        assert!((r.phase_deg.finite().unwrap() - pm).abs() < 1e-9, "{r:?}");
        assert!((r.gain_crossover.unwrap() - wc).abs() < 1e-9);
        assert!((r.delay_s.finite().unwrap() - pm.to_radians() / wc).abs() < 1e-9);
    }

    #[test]
    fn double_integrator_with_pd_has_the_textbook_margins() {
        // x'' = u, u = -(kp x + kd x'): L = (kd s + kp) / s^2. |L| = 1 at
        // w^4 = kd^2 w^2 + kp^2; PM = atan(kd w / kp); infinite gain margin up, and down to 0.
        let (kp, kd) = (1.0, 1.0);
        let r = m(dmatrix![0.0, 1.0; 0.0, 0.0], &[0.0, 1.0], &[kp, kd]);
        let w2 = (kd * kd + (kd.powi(4) + 4.0 * kp * kp).sqrt()) / 2.0;
        let w = w2.sqrt();
        let pm = (kd * w / kp).atan().to_degrees();
        assert!(
            (r.phase_deg.finite().unwrap() - pm).abs() < 1e-8,
            "{r:?} vs {pm}"
        );
        assert_eq!(r.gain_up, Margin::Unbounded);
        assert_eq!(r.gain_down, Margin::Unbounded);
        assert_eq!(r.gain_db(), Margin::Unbounded);
    }

    #[test]
    fn a_joint_without_stiffness_has_unbounded_gain_margins_not_round_off() {
        // x'' = u under PD, with round-off eps in A's stiffness entry as a linearisation leaves
        // it: the double zero eigenvalue splits into +-1e-8 and L(0) = -kp / eps is a finite
        // number only by round-off (a gain factor of 1e-16: 320 dB). The zero mode sets no
        // bound and L(0) is no crossing: the margins are the exact double integrator's.
        let (kp, kd) = (1.0, 1.0);
        for eps in [0.0, 1e-16, -1e-16, 1e-17] {
            let a = dmatrix![0.0, 1.0; eps, 0.0];
            let r = m(a.clone(), &[0.0, 1.0], &[kp, kd]);
            assert_eq!(r.gain_up, Margin::Unbounded, "{eps}: {r:?}");
            assert_eq!(r.gain_down, Margin::Unbounded, "{eps}: {r:?}");
            let w = ((kd * kd + (kd.powi(4) + 4.0 * kp * kp).sqrt()) / 2.0).sqrt();
            let pm = (kd * w / kp).atan().to_degrees();
            assert!(
                (r.phase_deg.finite().unwrap() - pm).abs() < 1e-7,
                "{eps}: {r:?}"
            );
            // the range: the closed loop's modes (|s| = 1), three decades either way
            let (lo, hi) = frequency_range(&a, &[0.0, 1.0], &[kp, kd], None, 3.0);
            assert!(
                (lo - 1e-3).abs() < 1e-12 && (hi - 1e3).abs() < 1e-6,
                "{lo} {hi}"
            );
        }
        // with the joint coupled to a fast one (rates up to ~100), still no finite margin
        let a = dmatrix![
            0.0, 1.0, 0.0, 0.0;
            1e-15, -1e-14, 50.0, 0.0;
            0.0, 0.0, 0.0, 1.0;
            0.0, 0.0, -1e4, -20.0
        ];
        let r = m(a, &[0.0, 1.0, 0.0, 0.0], &[2.0, 3.0, 0.0, 0.0]);
        assert_eq!(r.gain_down, Margin::Unbounded, "{r:?}");
    }

    #[test]
    fn a_mode_a_thousand_times_slower_than_the_loop_acts_as_an_integrator() {
        // x'' = e x + u (a joint that gravity barely topples) under PD: L = (kd s + kp) /
        // (s^2 - e), L(0) = -kp / e, so the loop is lost below the gain factor e / kp. With e =
        // 0.01 (a mode at 0.1 rad/s) that is a margin of 40 dB; with e = 1e-8 (1e-4 rad/s, a
        // ten-thousandth of the closed loop's 1 rad/s) it would be 160 dB: unbounded.
        let (kp, kd) = (1.0, 1.0);
        let r = m(dmatrix![0.0, 1.0; 0.01, 0.0], &[0.0, 1.0], &[kp, kd]);
        assert!(
            (r.gain_down.finite().unwrap() - 0.01 / kp).abs() < 1e-12,
            "{r:?}"
        );
        assert!((r.gain_db().finite().unwrap() - 40.0).abs() < 1e-9);
        let r = m(dmatrix![0.0, 1.0; 1e-8, 0.0], &[0.0, 1.0], &[kp, kd]);
        assert_eq!(r.gain_down, Margin::Unbounded, "{r:?}");
        assert_eq!(r.gain_db(), Margin::Unbounded);
    }

    #[test]
    fn the_range_spans_the_modes_and_ends_at_nyquist_when_sampled() {
        // modes at 1 (open) and 3 (closed): [1e-3, 3e3]; sampled with h = 0.01: up to pi / h
        let (lo, hi) = frequency_range(&dmatrix![-1.0], &[1.0], &[2.0], None, 3.0);
        assert!(
            (lo - 1e-3).abs() < 1e-15 && (hi - 3e3).abs() < 1e-9,
            "{lo} {hi}"
        );
        let h: f64 = 0.01;
        let (lo, hi) = frequency_range(&dmatrix![(-h).exp()], &[h], &[2.0], Some(h), 3.0);
        assert!((lo - 1e-3).abs() < 1e-9, "{lo}");
        assert!((hi - std::f64::consts::PI / h).abs() < 1e-9, "{hi}");
    }

    #[test]
    fn a_third_order_loop_has_a_finite_upward_gain_margin() {
        // L = K / (s + 1)^3: phase -180 at w = sqrt(3), |L| = K / 8 there, so GM = 8 / K.
        let kk = 2.0;
        // (s+1)^3 = s^3 + 3 s^2 + 3 s + 1 in companion form
        let a = dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -1.0, -3.0, -3.0];
        let r = m(a, &[0.0, 0.0, 1.0], &[kk, 0.0, 0.0]);
        assert!(
            (r.gain_up.finite().unwrap() - 8.0 / kk).abs() < 1e-9,
            "{r:?}"
        );
        assert_eq!(r.gain_down, Margin::Unbounded);
        assert!((r.gain_db().finite().unwrap() - 20.0 * (4.0f64).log10()).abs() < 1e-8);
    }

    #[test]
    fn an_unstable_open_loop_has_a_downward_gain_margin() {
        // x' = x + u, u = -k x with k = 3: stable for gains above 1/3, i.e. down to kappa = 1/3.
        let r = m(dmatrix![1.0], &[1.0], &[3.0]);
        assert!(
            (r.gain_down.finite().unwrap() - 1.0 / 3.0).abs() < 1e-12,
            "{r:?}"
        );
        assert_eq!(r.gain_up, Margin::Unbounded);
        assert!((r.gain_db().finite().unwrap() - 20.0 * 3f64.log10()).abs() < 1e-9);
    }

    #[test]
    fn an_unstable_nominal_loop_has_undefined_margins() {
        let r = m(dmatrix![1.0], &[1.0], &[0.5]);
        assert_eq!(r, LoopMargins::undefined());
        assert!(
            loop_margins(
                &dmatrix![1.0],
                &[1.0, 2.0],
                &[1.0],
                None,
                &MarginSettings::default()
            )
            .is_err()
        );
    }

    #[test]
    fn a_crossover_on_the_lead_side_counts_by_its_distance_to_minus_one() {
        // an unstable open loop (x' = x + u) with u = -3 x: L = 3 / (s - 1), |L| = 1 at
        // w = sqrt(8), arg L = -(180 - atan(w)) -> 180 + arg = atan(w) = 70.53 deg: lag side.
        let r = m(dmatrix![1.0], &[1.0], &[3.0]);
        let w: f64 = 8f64.sqrt();
        assert!(
            (r.phase_deg.finite().unwrap() - w.atan().to_degrees()).abs() < 1e-8,
            "{r:?}"
        );
        assert!((r.delay_s.finite().unwrap() - w.atan() / w).abs() < 1e-8);
    }

    #[test]
    fn sampled_first_order_loop_matches_the_z_domain_closed_form() {
        // x_{k+1} = p x_k + u_k, u = -k x: L(z) = k / (z - p); the loop is lost at kappa k = 1 + p
        // (z = -1): GM up = (1 + p) / k.
        let (p, k, h) = (0.9, 0.5, 0.01);
        let r = loop_margins(
            &dmatrix![p],
            &[1.0],
            &[k],
            Some(h),
            &MarginSettings::default(),
        )
        .unwrap();
        assert!(
            (r.gain_up.finite().unwrap() - (1.0 + p) / k).abs() < 1e-12,
            "{r:?}"
        );
        // and down to kappa k = p - 1 < 0: no positive lower limit
        assert_eq!(r.gain_down, Margin::Unbounded);
    }

    #[test]
    fn a_large_loop_has_the_same_margins_on_one_thread_and_on_several() {
        // a 40-mass chain (80 states) under a PD-like gain on the first mass: past
        // PARALLEL_MIN_DIM the open loop and the frequency grid are computed in parallel
        let m = 40;
        let n = 2 * m;
        let mut a = DMatrix::zeros(n, n);
        for i in 0..m {
            a[(i, m + i)] = 1.0;
            let kk =
                if i == 0 || i == m - 1 { 40.0 } else { 80.0 } + if i == 0 { 40.0 } else { 0.0 };
            a[(m + i, i)] = -kk;
            a[(m + i, m + i)] = -0.2;
            if i + 1 < m {
                a[(m + i, i + 1)] = 40.0;
                a[(m + i + 1, i)] = 40.0;
            }
        }
        let mut b = vec![0.0; n];
        b[m] = 1.0;
        let mut k = vec![0.0; n];
        (k[0], k[m]) = (20.0, 8.0);
        assert!(n >= PARALLEL_MIN_DIM);
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| loop_margins(&a, &b, &k, None, &MarginSettings::default()))
                .unwrap()
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(3));
        assert!(one.phase_deg.finite().is_some(), "{one:?}");
    }
}
