//! Variable projection for separable least squares (Golub and Pereyra 1973; Kaufman 1975).
//!
//! The problem is `min over (theta, c) of 1/2 sum_i w_i (y_i - sum_l Phi_il(theta) c_l)^2` with
//! few nonlinear parameters `theta` (`p`) and few linear ones `c` (`k`). For fixed `theta` the
//! best `c` solves the weighted normal equations `A c = b`, `A = Phi^T W Phi`, `b = Phi^T W y`,
//! and the reduced cost is `1/2 (y^T W y - b^T c)`. With `u_j = (dPhi/dtheta_j) c` the exact
//! gradient of the reduced cost is `g_j = -u_j^T W r` (`r = y - Phi c`), and Kaufman's
//! Gauss-Newton matrix is `H_jk = u_j^T W u_k - (Phi^T W u_j)^T A^{-1} (Phi^T W u_k)`.
//! Everything is an inner product of the caller's columns, so an evaluation costs
//! `k (k + 3) / 2` weighted dot products and a linearisation `p (p + 1) / 2 + p (k + 1)` more.
//!
//! [`VarPro`] implements [`GaussNewtonModel`], so [`super::LevenbergMarquardt`] (with bounds on
//! `theta`) drives it. Rank-deficient `A` (dependent columns, such as a basis function that has
//! underflowed to zero) is handled by dropping dependent columns (their coefficient is 0).
#![allow(clippy::needless_range_loop)] // index loops mirror the formulas in these kernels

use std::borrow::Cow;

use super::LsqError;
use super::lanes::Lanes;
use super::lm::GaussNewtonModel;

/// The columns of a separable model `y ~ Phi(theta) c`.
pub trait SeparableModel {
    /// Number of nonlinear parameters `p`.
    fn n_nonlinear(&self) -> usize;
    /// Number of linear parameters (columns of `Phi`) `k`.
    fn n_linear(&self) -> usize;
    /// Number of rows `m`.
    fn n_rows(&self) -> usize;
    /// Fills `Phi(theta)` column-major into `phi` (`phi[l * m + i]`, length `k m`).
    /// Returns `false` if the columns cannot be evaluated at `theta`.
    fn columns(&mut self, theta: &[f64], phi: &mut [f64]) -> bool;
    /// Fills the derivatives `dPhi_l / dtheta_j` into `dphi` (`dphi[(j * k + l) * m + i]`,
    /// length `p k m`), given `phi` as filled by [`Self::columns`] at the same `theta`.
    fn derivatives(&mut self, theta: &[f64], phi: &[f64], dphi: &mut [f64]);
    /// Fills the combinations `u_j = sum_l c_l dPhi_l / dtheta_j` directly (`u[j * m + i]`,
    /// length `p m`), given `phi` at `theta` and the coefficients `c`, and returns `true`; or
    /// returns `false` (the default) and the driver forms them from [`Self::derivatives`].
    /// A model that fills them must give the very numbers of that sum, taken from `0.0` in the
    /// order `l = 0, 1, ...` ([`combine`]), so that the result does not depend on the route.
    /// It saves writing and reading the `p k m` derivative rows.
    fn combined_derivatives(
        &mut self,
        _theta: &[f64],
        _phi: &[f64],
        _c: &[f64],
        _u: &mut [f64],
    ) -> bool {
        false
    }
}

/// `sum_l c_l d_l` from `0.0` in the order `l = 0, 1, ...`: the combination of derivative
/// rows that [`VarPro`] forms, for [`SeparableModel::combined_derivatives`].
#[inline(always)]
pub fn combine<const K: usize>(c: [f64; K], d: [f64; K]) -> f64 {
    let mut s = 0.0;
    for l in 0..K {
        s += c[l] * d[l];
    }
    s
}

/// Fused normal equations `A = Phi^T W Phi`, `b = Phi^T W y` for `K` columns: one pass over
/// the rows, two rows per step, the even rows into one set of accumulators and the odd rows
/// into another ([`Lanes`]: independent chains, summed at the end).
fn gram_fused<const K: usize>(
    phi: &[f64],
    m: usize,
    w: &[f64],
    wy: &[f64],
) -> ([[f64; K]; K], [f64; K]) {
    let cols: [&[f64]; K] = std::array::from_fn(|l| &phi[l * m..(l + 1) * m]);
    let mut a = [[Lanes::zero(); K]; K];
    let mut b = [Lanes::zero(); K];
    let (w, wy) = (&w[..m], &wy[..m]);
    for s in 0..m / 2 {
        let i = 2 * s;
        let v: [Lanes; K] = std::array::from_fn(|l| Lanes::load(cols[l], i));
        let (wi, yi) = (Lanes::load(w, i), Lanes::load(wy, i));
        for p in 0..K {
            b[p].add_mul(yi, v[p]);
            let wv = wi.mul(v[p]);
            for q in p..K {
                a[p][q].add_mul(wv, v[q]);
            }
        }
    }
    let mut a0 = [[0.0; K]; K];
    let mut b0 = [0.0; K];
    for p in 0..K {
        b0[p] = b[p].lo();
        for q in p..K {
            a0[p][q] = a[p][q].lo();
        }
    }
    if m % 2 == 1 {
        // The last row joins the even chain.
        let i = m - 1;
        for p in 0..K {
            let vp = cols[p][i];
            b0[p] += wy[i] * vp;
            let wv = w[i] * vp;
            for q in p..K {
                a0[p][q] += wv * cols[q][i];
            }
        }
    }
    for p in 0..K {
        b0[p] += b[p].hi();
        for q in p..K {
            a0[p][q] += a[p][q].hi();
            a0[q][p] = a0[p][q];
        }
    }
    (a0, b0)
}

/// Fused linearisation sums for `K` columns and `P` nonlinear parameters: with
/// `u_j = sum_l c_l dPhi_l/dtheta_j` (rows `i, i + 1` from `u_pair(i)`, a single row from
/// `u_one(i)`), returns `V[a][j] = phi_a^T W u_j`, `uy[j] = u_j^T W y` and
/// `UU[j][l] = u_j^T W u_l`, in one pass over the rows (even and odd rows in two chains, as
/// [`gram_fused`]).
#[allow(clippy::type_complexity)]
#[inline(always)]
fn linearise_rows<const K: usize, const P: usize>(
    phi: &[f64],
    m: usize,
    w: &[f64],
    wy: &[f64],
    u_pair: impl Fn(usize) -> [Lanes; P],
    u_one: impl Fn(usize) -> [f64; P],
) -> ([[f64; P]; K], [f64; P], [[f64; P]; P]) {
    let cols: [&[f64]; K] = std::array::from_fn(|l| &phi[l * m..(l + 1) * m]);
    let mut av = [[Lanes::zero(); P]; K];
    let mut auy = [Lanes::zero(); P];
    let mut auu = [[Lanes::zero(); P]; P];
    let (w, wy) = (&w[..m], &wy[..m]);
    for s in 0..m / 2 {
        let i = 2 * s;
        let x: [Lanes; K] = std::array::from_fn(|a| Lanes::load(cols[a], i));
        let u = u_pair(i);
        let (wi, yi) = (Lanes::load(w, i), Lanes::load(wy, i));
        for j in 0..P {
            auy[j].add_mul(yi, u[j]);
            let wu = wi.mul(u[j]);
            for a in 0..K {
                av[a][j].add_mul(wu, x[a]);
            }
            for l in j..P {
                auu[j][l].add_mul(wu, u[l]);
            }
        }
    }
    let mut v = [[0.0; P]; K];
    let mut uy = [0.0; P];
    let mut uu = [[0.0; P]; P];
    for j in 0..P {
        uy[j] = auy[j].lo();
        for a in 0..K {
            v[a][j] = av[a][j].lo();
        }
        for l in j..P {
            uu[j][l] = auu[j][l].lo();
        }
    }
    if m % 2 == 1 {
        // The last row joins the even chain.
        let i = m - 1;
        let u = u_one(i);
        let (wi, yi) = (w[i], wy[i]);
        for j in 0..P {
            uy[j] += yi * u[j];
            let wu = wi * u[j];
            for a in 0..K {
                v[a][j] += wu * cols[a][i];
            }
            for l in j..P {
                uu[j][l] += wu * u[l];
            }
        }
    }
    for j in 0..P {
        uy[j] += auy[j].hi();
        for a in 0..K {
            v[a][j] += av[a][j].hi();
        }
        for l in j..P {
            uu[j][l] += auu[j][l].hi();
            uu[l][j] = uu[j][l];
        }
    }
    (v, uy, uu)
}

/// [`linearise_rows`] with `u_j` formed from the derivative rows `dphi` ([`combine`]).
#[allow(clippy::type_complexity)]
fn linearise_fused<const K: usize, const P: usize>(
    phi: &[f64],
    dphi: &[f64],
    c: &[f64],
    m: usize,
    w: &[f64],
    wy: &[f64],
) -> ([[f64; P]; K], [f64; P], [[f64; P]; P]) {
    let d: [[&[f64]; K]; P] = std::array::from_fn(|j| {
        std::array::from_fn(|l| &dphi[(j * K + l) * m..(j * K + l + 1) * m])
    });
    let cc: [f64; K] = std::array::from_fn(|l| c[l]);
    linearise_rows::<K, P>(
        phi,
        m,
        w,
        wy,
        |i| {
            std::array::from_fn(|j| {
                // combine() lane by lane: from 0.0, in the order l = 0, 1, ...
                let mut s = Lanes::zero();
                for l in 0..K {
                    s.add_mul(Lanes::splat(cc[l]), Lanes::load(d[j][l], i));
                }
                s
            })
        },
        |i| std::array::from_fn(|j| combine(cc, std::array::from_fn(|l| d[j][l][i]))),
    )
}

/// [`linearise_rows`] with `u_j` given (`u[j * m + i]`).
#[allow(clippy::type_complexity)]
fn linearise_combined<const K: usize, const P: usize>(
    phi: &[f64],
    u: &[f64],
    m: usize,
    w: &[f64],
    wy: &[f64],
) -> ([[f64; P]; K], [f64; P], [[f64; P]; P]) {
    let uj: [&[f64]; P] = std::array::from_fn(|j| &u[j * m..(j + 1) * m]);
    linearise_rows::<K, P>(
        phi,
        m,
        w,
        wy,
        |i| std::array::from_fn(|j| Lanes::load(uj[j], i)),
        |i| std::array::from_fn(|j| uj[j][i]),
    )
}

/// Weighted sum `sum_i w_i a_i b_i`, four lanes.
#[inline]
fn wdot(w: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let n = w.len().min(a.len()).min(b.len());
    let (w, a, b) = (&w[..n], &a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        let i = 4 * c;
        s[0] += w[i] * a[i] * b[i];
        s[1] += w[i + 1] * a[i + 1] * b[i + 1];
        s[2] += w[i + 2] * a[i + 2] * b[i + 2];
        s[3] += w[i + 3] * a[i + 3] * b[i + 3];
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for i in 4 * chunks..n {
        t += w[i] * a[i] * b[i];
    }
    t
}

/// Sum `sum_i a_i b_i`, four lanes.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        let i = 4 * c;
        s[0] += a[i] * b[i];
        s[1] += a[i + 1] * b[i + 1];
        s[2] += a[i + 2] * b[i + 2];
        s[3] += a[i + 3] * b[i + 3];
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for i in 4 * chunks..n {
        t += a[i] * b[i];
    }
    t
}

/// Solves `A x = b` for a small symmetric positive semi-definite `A` (row-major `n x n`) by a
/// Jacobi-scaled Cholesky factorisation that drops pivots below `1e-12` of their scaled
/// diagonal: dependent columns get coefficient 0. `a` is overwritten. Returns the rank used.
pub fn solve_linear_spd(a: &mut [f64], n: usize, b: &mut [f64]) -> usize {
    let mut scale = [0.0f64; 8];
    let mut keep = [false; 8];
    assert!(n <= 8, "solve_linear_spd is for small systems (n <= 8)");
    factor_scaled(a, n, &mut scale[..n], &mut keep[..n]);
    solve_factored(a, n, &scale[..n], &keep[..n], b);
    keep[..n].iter().filter(|k| **k).count()
}

fn factor_scaled(a: &mut [f64], n: usize, scale: &mut [f64], keep: &mut [bool]) {
    for i in 0..n {
        let d = a[i * n + i];
        scale[i] = if d > 0.0 && d.is_finite() {
            1.0 / d.sqrt()
        } else {
            0.0
        };
    }
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] *= scale[i] * scale[j];
        }
    }
    for j in 0..n {
        keep[j] = false;
        if scale[j] == 0.0 {
            continue;
        }
        let mut d = a[j * n + j];
        for k in 0..j {
            if keep[k] {
                d -= a[j * n + k] * a[j * n + k];
            }
        }
        if d.is_nan() || d <= 1e-12 {
            continue;
        }
        keep[j] = true;
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                if keep[k] {
                    v -= a[i * n + k] * a[j * n + k];
                }
            }
            a[i * n + j] = v / d;
        }
    }
}

fn solve_factored(l: &[f64], n: usize, scale: &[f64], keep: &[bool], b: &mut [f64]) {
    for i in 0..n {
        b[i] *= scale[i];
    }
    for i in 0..n {
        if !keep[i] {
            b[i] = 0.0;
            continue;
        }
        let mut v = b[i];
        for k in 0..i {
            if keep[k] {
                v -= l[i * n + k] * b[k];
            }
        }
        b[i] = v / l[i * n + i];
    }
    for i in (0..n).rev() {
        if !keep[i] {
            continue;
        }
        let mut v = b[i];
        for k in i + 1..n {
            if keep[k] {
                v -= l[k * n + i] * b[k];
            }
        }
        b[i] = v / l[i * n + i];
    }
    for i in 0..n {
        b[i] *= scale[i];
    }
}

/// The data of a separable problem, `y` and the row weights `w`, with what every evaluation
/// reuses (`W y`, `y^T W y`): built and checked once, shared by the models of several
/// templates fitted to the same rows ([`VarPro::with_data`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SeparableData {
    y: Vec<f64>,
    w: Vec<f64>,
    wy: Vec<f64>,
    yty: f64,
}

impl SeparableData {
    /// The data `y` with weights `w` (one non-negative finite weight per row, `y` finite).
    pub fn new(y: Vec<f64>, w: Vec<f64>) -> Result<Self, LsqError> {
        if w.len() != y.len() {
            return Err(LsqError::Dimension {
                what: "weights",
                expected: y.len(),
                found: w.len(),
            });
        }
        if w.iter().any(|v| !v.is_finite() || *v < 0.0) || y.iter().any(|v| !v.is_finite()) {
            return Err(LsqError::Setting {
                name: "data",
                reason: "y must be finite and weights finite and non-negative",
            });
        }
        let wy: Vec<f64> = y.iter().zip(&w).map(|(y, w)| y * w).collect();
        let yty = dot(&wy, &y);
        Ok(Self { y, w, wy, yty })
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// The data `y`.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The row weights `w`.
    pub fn w(&self) -> &[f64] {
        &self.w
    }

    /// `y^T W y`.
    pub fn yty(&self) -> f64 {
        self.yty
    }
}

/// Variable-projection model over a [`SeparableModel`], for [`super::LevenbergMarquardt`]; the
/// data are owned ([`VarPro::new`]) or borrowed ([`VarPro::with_data`]).
#[derive(Debug, Clone)]
pub struct VarPro<'d, M> {
    model: M,
    data: Cow<'d, SeparableData>,
    floor: f64,
    phi: Vec<f64>,
    dphi: Vec<f64>,
    u: Vec<f64>,
    // Factor of A (row-major k x k), its scaling and kept pivots.
    factor: Vec<f64>,
    scale: Vec<f64>,
    keep: Vec<bool>,
    c: Vec<f64>,
    theta: Vec<f64>,
    cost: f64,
}

/// The row-sized work vectors of a [`VarPro`] (the columns and the derivative rows), to be
/// handed from one model to the next ([`VarPro::with_buffers`], [`VarPro::into_buffers`]) so
/// that fits in a row do not allocate and zero-fill them each time. Their contents never
/// matter: every evaluation overwrites what it reads.
#[derive(Debug, Clone, Default)]
pub struct Buffers {
    phi: Vec<f64>,
    dphi: Vec<f64>,
    u: Vec<f64>,
}

impl<'d, M: SeparableModel> VarPro<'d, M> {
    /// Wraps `model` with data `y` and weights `w` (one non-negative finite weight per row).
    pub fn new(model: M, y: Vec<f64>, w: Vec<f64>) -> Result<Self, LsqError> {
        if y.len() != model.n_rows() {
            return Err(LsqError::Dimension {
                what: "y",
                expected: model.n_rows(),
                found: y.len(),
            });
        }
        Self::wrap(model, Cow::Owned(SeparableData::new(y, w)?))
    }

    /// Wraps `model` with shared data (checked when they were built).
    pub fn with_data(model: M, data: &'d SeparableData) -> Result<Self, LsqError> {
        Self::wrap(model, Cow::Borrowed(data))
    }

    /// [`Self::with_data`] on the work vectors `buffers` (of any earlier model).
    pub fn with_buffers(
        model: M,
        data: &'d SeparableData,
        buffers: Buffers,
    ) -> Result<Self, LsqError> {
        Self::wrap_in(model, Cow::Borrowed(data), buffers)
    }

    /// The work vectors, for the next model.
    pub fn into_buffers(self) -> Buffers {
        Buffers {
            phi: self.phi,
            dphi: self.dphi,
            u: self.u,
        }
    }

    fn wrap(model: M, data: Cow<'d, SeparableData>) -> Result<Self, LsqError> {
        Self::wrap_in(model, data, Buffers::default())
    }

    fn wrap_in(model: M, data: Cow<'d, SeparableData>, buffers: Buffers) -> Result<Self, LsqError> {
        let m = model.n_rows();
        let k = model.n_linear();
        let p = model.n_nonlinear();
        if data.len() != m {
            return Err(LsqError::Dimension {
                what: "y",
                expected: m,
                found: data.len(),
            });
        }
        if k == 0 || k > 8 || p == 0 || p > 8 {
            return Err(LsqError::Setting {
                name: "model",
                reason: "needs 1 to 8 linear and 1 to 8 nonlinear parameters",
            });
        }
        let yty = data.yty;
        let Buffers { mut phi, dphi, u } = buffers;
        phi.resize(k * m, 0.0);
        Ok(Self {
            model,
            data,
            floor: 1e-16 * 0.5 * yty,
            phi,
            dphi,
            u,
            factor: vec![0.0; k * k],
            scale: vec![0.0; k],
            keep: vec![false; k],
            c: vec![0.0; k],
            theta: Vec::with_capacity(p),
            cost: f64::INFINITY,
        })
    }

    /// Sets the zero-residual floor to `rel * 1/2 y^T W y` (default `rel = 1e-16`, the round-off level of the normal-equation cost).
    pub fn with_relative_floor(mut self, rel: f64) -> Self {
        self.floor = rel.max(0.0) * 0.5 * self.data.yty;
        self
    }

    /// The wrapped model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// `1/2 y^T W y`, the cost of the zero model.
    pub fn data_cost(&self) -> f64 {
        0.5 * self.data.yty
    }

    /// Linear coefficients `c` at the current point.
    pub fn linear(&self) -> &[f64] {
        &self.c
    }

    /// Cost at the current point as computed from the normal equations.
    pub fn current_cost(&self) -> f64 {
        self.cost
    }

    /// Cost `1/2 sum w (y - Phi c)^2` at the current point computed from the residuals
    /// themselves (no cancellation, unlike the normal-equation form used while iterating).
    pub fn direct_cost(&self) -> f64 {
        let (y, w) = (&self.data.y, &self.data.w);
        let m = y.len();
        let k = self.c.len();
        let mut s = 0.0;
        for i in 0..m {
            let mut r = y[i];
            for l in 0..k {
                r -= self.phi[l * m + i] * self.c[l];
            }
            s += w[i] * r * r;
        }
        0.5 * s
    }
}

impl<M: SeparableModel> GaussNewtonModel for VarPro<'_, M> {
    fn dim(&self) -> usize {
        self.model.n_nonlinear()
    }

    fn cost(&mut self, theta: &[f64]) -> Option<f64> {
        let m = self.data.y.len();
        let k = self.c.len();
        if !self.model.columns(theta, &mut self.phi) {
            return None;
        }
        self.theta.clear();
        self.theta.extend_from_slice(theta);
        match k {
            1 => {
                let (a, b) = gram_fused::<1>(&self.phi, m, &self.data.w, &self.data.wy);
                self.factor[0] = a[0][0];
                self.c[0] = b[0];
            }
            2 => {
                let (a, b) = gram_fused::<2>(&self.phi, m, &self.data.w, &self.data.wy);
                self.factor
                    .copy_from_slice(&[a[0][0], a[0][1], a[1][0], a[1][1]]);
                self.c.copy_from_slice(&b);
            }
            _ => {
                for a in 0..k {
                    let pa = &self.phi[a * m..(a + 1) * m];
                    self.c[a] = dot(&self.data.wy, pa);
                    for b in a..k {
                        let v = wdot(&self.data.w, pa, &self.phi[b * m..(b + 1) * m]);
                        self.factor[a * k + b] = v;
                        self.factor[b * k + a] = v;
                    }
                }
            }
        }
        let btc0: Vec<f64> = self.c.clone();
        factor_scaled(&mut self.factor, k, &mut self.scale, &mut self.keep);
        solve_factored(&self.factor, k, &self.scale, &self.keep, &mut self.c);
        let btc: f64 = btc0.iter().zip(&self.c).map(|(b, c)| b * c).sum();
        let f = (0.5 * (self.data.yty - btc)).max(0.0);
        if !f.is_finite() || self.c.iter().any(|c| !c.is_finite()) {
            return None;
        }
        self.cost = f;
        Some(f)
    }

    fn linearise(&mut self, grad: &mut [f64], gn: &mut [f64]) {
        let m = self.data.y.len();
        let k = self.c.len();
        let p = self.model.n_nonlinear();
        let theta = std::mem::take(&mut self.theta);
        self.u.resize(p * m, 0.0);
        let combined = self
            .model
            .combined_derivatives(&theta, &self.phi, &self.c, &mut self.u);
        if !combined {
            self.dphi.resize(p * k * m, 0.0);
            self.model.derivatives(&theta, &self.phi, &mut self.dphi);
        }
        self.theta = theta;
        // V[a][j] = phi_a^T W u_j (row-major k x p), uy[j] = u_j^T W y, uu = U^T W U (p x p).
        let mut v = [0.0; 64];
        let mut uy = [0.0; 8];
        let mut uu = [0.0; 64];
        macro_rules! fused {
            ($k:literal, $p:literal) => {{
                let (w, wy) = (&self.data.w, &self.data.wy);
                let (vv, yy, qq) = if combined {
                    linearise_combined::<$k, $p>(&self.phi, &self.u, m, w, wy)
                } else {
                    linearise_fused::<$k, $p>(&self.phi, &self.dphi, &self.c, m, w, wy)
                };
                for a in 0..$k {
                    for j in 0..$p {
                        v[a * p + j] = vv[a][j];
                    }
                }
                for j in 0..$p {
                    uy[j] = yy[j];
                    for l in 0..$p {
                        uu[j * p + l] = qq[j][l];
                    }
                }
            }};
        }
        match (k, p) {
            (1, 1) => fused!(1, 1),
            (2, 1) => fused!(2, 1),
            (1, 2) => fused!(1, 2),
            (2, 2) => fused!(2, 2),
            _ => {
                if !combined {
                    for j in 0..p {
                        let u = &mut self.u[j * m..(j + 1) * m];
                        u.fill(0.0);
                        for l in 0..k {
                            let cl = self.c[l];
                            let d = &self.dphi[(j * k + l) * m..(j * k + l + 1) * m];
                            for (ui, di) in u.iter_mut().zip(d) {
                                *ui += cl * di;
                            }
                        }
                    }
                }
                for j in 0..p {
                    let uj = &self.u[j * m..(j + 1) * m];
                    for a in 0..k {
                        v[a * p + j] = wdot(&self.data.w, &self.phi[a * m..(a + 1) * m], uj);
                    }
                    uy[j] = dot(&self.data.wy, uj);
                    for l in j..p {
                        let x = wdot(&self.data.w, uj, &self.u[l * m..(l + 1) * m]);
                        uu[j * p + l] = x;
                        uu[l * p + j] = x;
                    }
                }
            }
        }
        let mut col = [0.0; 8];
        let mut ainv_v = [0.0; 64];
        for j in 0..p {
            let vc: f64 = (0..k).map(|a| v[a * p + j] * self.c[a]).sum();
            grad[j] = -(uy[j] - vc);
            for a in 0..k {
                col[a] = v[a * p + j];
            }
            solve_factored(&self.factor, k, &self.scale, &self.keep, &mut col[..k]);
            for a in 0..k {
                ainv_v[a * p + j] = col[a];
            }
        }
        for j in 0..p {
            for l in j..p {
                let corr: f64 = (0..k).map(|a| v[a * p + j] * ainv_v[a * p + l]).sum();
                let h = uu[j * p + l] - corr;
                let h = if j == l { h.max(0.0) } else { h };
                gn[j * p + l] = h;
                gn[l * p + j] = h;
            }
        }
    }

    fn cost_floor(&self) -> f64 {
        self.floor
    }
}

#[cfg(test)]
mod tests {
    use super::super::lm::{LevenbergMarquardt, LmSettings};
    use super::*;

    /// y = c0 exp(-k0 t) + c1 exp(-k1 t), theta = (k0, k1).
    struct TwoExp {
        t: Vec<f64>,
    }
    impl SeparableModel for TwoExp {
        fn n_nonlinear(&self) -> usize {
            2
        }
        fn n_linear(&self) -> usize {
            2
        }
        fn n_rows(&self) -> usize {
            self.t.len()
        }
        fn columns(&mut self, th: &[f64], phi: &mut [f64]) -> bool {
            let m = self.t.len();
            for (i, &t) in self.t.iter().enumerate() {
                phi[i] = (-th[0] * t).exp();
                phi[m + i] = (-th[1] * t).exp();
            }
            true
        }
        fn derivatives(&mut self, _th: &[f64], phi: &[f64], dphi: &mut [f64]) {
            let m = self.t.len();
            dphi.fill(0.0);
            for (i, &t) in self.t.iter().enumerate() {
                dphi[i] = -t * phi[i]; // d phi0 / d k0
                dphi[3 * m + i] = -t * phi[m + i]; // d phi1 / d k1
            }
        }
    }

    fn data(t: &[f64]) -> Vec<f64> {
        t.iter()
            .map(|&t| 2.0 * (-0.5 * t).exp() - 1.5 * (-3.0 * t).exp())
            .collect()
    }

    #[test]
    fn recovers_two_exponentials_exactly() {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let y = data(&t);
        let w = vec![1.0; t.len()];
        let mut vp = VarPro::new(TwoExp { t }, y, w).unwrap();
        let lm = LevenbergMarquardt::new(LmSettings::default()).unwrap();
        let out = lm
            .minimise(&mut vp, &[0.2, 5.0], &[0.0, 0.0], &[10.0, 10.0])
            .unwrap();
        assert!(out.status.is_converged(), "{out:?}");
        assert!(
            (out.x[0] - 0.5).abs() < 1e-6 && (out.x[1] - 3.0).abs() < 1e-6,
            "{out:?}"
        );
        let c = vp.linear();
        assert!(
            (c[0] - 2.0).abs() < 1e-6 && (c[1] + 1.5).abs() < 1e-6,
            "{c:?}"
        );
        assert!(vp.direct_cost() < 1e-12);
        assert!(out.evaluations < 40, "{out:?}");
    }

    #[test]
    fn gradient_matches_finite_differences_of_reduced_cost() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.07).collect();
        let y: Vec<f64> = data(&t)
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.01 * (i as f64).sin())
            .collect();
        let w: Vec<f64> = (0..t.len()).map(|i| 1.0 + 0.5 * (i % 3) as f64).collect();
        let mut vp = VarPro::new(TwoExp { t }, y, w).unwrap();
        let th = [0.7, 2.2];
        let mut g = [0.0; 2];
        let mut h = [0.0; 4];
        vp.cost(&th).unwrap();
        vp.linearise(&mut g, &mut h);
        for j in 0..2 {
            let e = 1e-6;
            let mut tp = th;
            tp[j] += e;
            let fp = vp.cost(&tp).unwrap();
            tp[j] -= 2.0 * e;
            let fm = vp.cost(&tp).unwrap();
            let fd = (fp - fm) / (2.0 * e);
            assert!(
                (fd - g[j]).abs() < 1e-6 * (1.0 + g[j].abs()),
                "j {j}: fd {fd} vs {}",
                g[j]
            );
        }
        assert!(h[0] > 0.0 && h[3] > 0.0 && h[0] * h[3] >= h[1] * h[2]);
    }

    /// y = c0 + c1 e^{-k t} + c2 t e^{-k t}: three columns, one rate (the generic path).
    struct Three {
        t: Vec<f64>,
    }
    impl SeparableModel for Three {
        fn n_nonlinear(&self) -> usize {
            1
        }
        fn n_linear(&self) -> usize {
            3
        }
        fn n_rows(&self) -> usize {
            self.t.len()
        }
        fn columns(&mut self, th: &[f64], phi: &mut [f64]) -> bool {
            let m = self.t.len();
            for (i, &t) in self.t.iter().enumerate() {
                let e = (-th[0] * t).exp();
                phi[i] = 1.0;
                phi[m + i] = e;
                phi[2 * m + i] = t * e;
            }
            true
        }
        fn derivatives(&mut self, _th: &[f64], phi: &[f64], dphi: &mut [f64]) {
            let m = self.t.len();
            for (i, &t) in self.t.iter().enumerate() {
                dphi[i] = 0.0;
                dphi[m + i] = -t * phi[m + i];
                dphi[2 * m + i] = -t * phi[2 * m + i];
            }
        }
    }

    #[test]
    fn generic_path_gradient_and_fit() {
        let t: Vec<f64> = (0..120).map(|i| i as f64 * 0.05).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 0.3 + (1.0 - 2.0 * t) * (-1.7 * t).exp())
            .collect();
        let w = vec![1.0; t.len()];
        let mut vp = VarPro::new(Three { t }, y.clone(), w).unwrap();
        let (mut g, mut h) = ([0.0], [0.0]);
        let yn: Vec<f64> = y
            .iter()
            .enumerate()
            .map(|(i, v)| v + 0.01 * (i as f64 * 1.3).cos())
            .collect();
        let mut noisy = VarPro::new(
            Three {
                t: vp.model().t.clone(),
            },
            yn,
            vec![1.0; y.len()],
        )
        .unwrap();
        noisy.cost(&[1.2]).unwrap();
        noisy.linearise(&mut g, &mut h);
        let e = 1e-6;
        let fd = (noisy.cost(&[1.2 + e]).unwrap() - noisy.cost(&[1.2 - e]).unwrap()) / (2.0 * e);
        assert!(
            (fd - g[0]).abs() < 1e-6 * (1.0 + g[0].abs()),
            "fd {fd} vs {}",
            g[0]
        );
        assert!(h[0] > 0.0);
        let lm = LevenbergMarquardt::new(LmSettings::default()).unwrap();
        let out = lm.minimise(&mut vp, &[0.5], &[0.0], &[10.0]).unwrap();
        assert!((out.x[0] - 1.7).abs() < 1e-6, "{out:?}");
        let c = vp.linear();
        assert!(
            (c[0] - 0.3).abs() < 1e-6 && (c[1] - 1.0).abs() < 1e-6 && (c[2] + 2.0).abs() < 1e-6
        );
    }

    #[test]
    fn rank_deficient_columns_are_dropped() {
        // Equal rates make both columns identical: the fit still works and c sums correctly.
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|&t| 3.0 * (-t).exp()).collect();
        let w = vec![1.0; t.len()];
        let mut vp = VarPro::new(TwoExp { t }, y, w).unwrap();
        let f = vp.cost(&[1.0, 1.0]).unwrap();
        assert!(f < 1e-20);
        let c = vp.linear();
        assert!((c[0] + c[1] - 3.0).abs() < 1e-10);
    }

    #[test]
    fn spd_solver_with_drop() {
        let mut a = [4.0, 2.0, 2.0, 3.0];
        let mut b = [2.0, 1.0];
        assert_eq!(solve_linear_spd(&mut a, 2, &mut b), 2);
        assert!((4.0 * b[0] + 2.0 * b[1] - 2.0).abs() < 1e-14);
        assert!((2.0 * b[0] + 3.0 * b[1] - 1.0).abs() < 1e-14);
        let mut z = [1.0, 0.0, 0.0, 0.0];
        let mut b = [2.0, 5.0];
        assert_eq!(solve_linear_spd(&mut z, 2, &mut b), 1);
        assert_eq!(b, [2.0, 0.0]);
    }

    #[test]
    fn bad_sizes_are_errors() {
        let t = vec![0.0, 1.0];
        assert!(VarPro::new(TwoExp { t: t.clone() }, vec![1.0], vec![1.0, 1.0]).is_err());
        assert!(VarPro::new(TwoExp { t: t.clone() }, vec![1.0, 2.0], vec![1.0]).is_err());
        assert!(VarPro::new(TwoExp { t }, vec![1.0, f64::NAN], vec![1.0, 1.0]).is_err());
    }
}
