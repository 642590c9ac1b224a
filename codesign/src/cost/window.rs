//! The exact window cost of a linear loop: the quadratic integral over every output interval by
//! Van Loan's identity ([`solvers::ode::interval_cost`]), any output step, continuous or sampled
//! (zero-order hold) feedback, pulses as piecewise-constant inputs.
//!
//! Between two output samples the loop is autonomous in the augmented state
//! `xi = [x; 1; tau]` (continuous feedback `u = u* - K (x - x*)`) or `xi = [x; u_held; 1; tau]`
//! (sampled feedback, the input held over the interval), `xi' = M xi`, and the running cost is
//! `xi^T W xi` with the weights, the reference `x*` and (continuous) the gain folded into `W`:
//! `[e; u] = T xi`, `W = T^T diag(Gamma, gamma) T`. So the interval's cost is
//! `xi_k^T Qd xi_k` exactly. An interval with a pulse edge strictly inside is split there (the
//! state at the edge from `e^{M s} xi_k`), as the exact path's propagation is
//! (`crate::sim`), so the cost is that of the exact solution for any edge position.
//!
//! The model is built once per candidate loop next to its tail ([`super::Tail`]) and applied to
//! cached trials: the trials do not depend on the cost's weights.

use nalgebra::{DMatrix, DVector};
use solvers::ode::{OdeError, expm, interval_costs};

use super::window_rows::{Block, Run, frobenius, runs};
use crate::sim::Disturbance;

/// The loop matrices a window model is built from: `x' = A x + B u + c0 + E tau` with
/// `u = u* - K (x - x*)` (continuous) or held (sampled).
#[derive(Debug, Clone, Copy)]
pub struct LinearLoop<'a> {
    /// `A` (components and matrix adaptation folded in).
    pub a: &'a DMatrix<f64>,
    /// `B`.
    pub b: &'a DMatrix<f64>,
    /// `E`: the generalised-force columns of the DoFs `pushed` lists.
    pub e: &'a DMatrix<f64>,
    /// The DoFs of `E`'s columns, sorted ([`crate::sim::LoopSpec::pushed`]).
    pub pushed: &'a [usize],
    /// `c0`.
    pub c0: &'a [f64],
    /// `K`.
    pub k: &'a DMatrix<f64>,
    /// `x*` of the controller.
    pub x_ref: &'a [f64],
    /// `u*` of the controller.
    pub u_ref: &'a [f64],
    /// Whether the input is held between samples.
    pub sampled: bool,
}

/// The cost weights a window model folds in.
#[derive(Debug, Clone, Copy)]
pub struct Weights<'a> {
    /// Gamma.
    pub gamma_x: &'a DMatrix<f64>,
    /// gamma.
    pub gamma_u: &'a DMatrix<f64>,
    /// The cost's reference `x*`.
    pub reference: &'a [f64],
}

/// One interval's propagator and cost matrices (state part, input part).
#[derive(Debug, Clone)]
struct Interval {
    phi: DMatrix<f64>,
    qs: DMatrix<f64>,
    qu: DMatrix<f64>,
}

/// The exact window cost of one linear loop (see the module docs).
#[derive(Debug, Clone)]
pub struct WindowModel {
    /// The generator `M` of `xi`.
    m: DMatrix<f64>,
    /// State-part weight.
    ws: DMatrix<f64>,
    /// Input-part weight.
    wu: DMatrix<f64>,
    /// The output interval's matrices.
    full: Interval,
    /// The DoFs of the `tau` block.
    pushed: Vec<usize>,
    n: usize,
    nu: usize,
    nd: usize,
    sampled: bool,
    dt: f64,
}

/// The window cost of one trial, exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowCost {
    /// `int e^T Gamma e dt`.
    pub state: f64,
    /// `int u^T gamma u dt`.
    pub input: f64,
}

impl WindowModel {
    /// The model of `lp` with the weights `w` at output step `dt`.
    pub fn new(lp: &LinearLoop<'_>, w: &Weights<'_>, dt: f64) -> Result<Self, OdeError> {
        let (m, t) = generator(lp, w.reference);
        let n = lp.a.nrows();
        let nu = lp.b.ncols();
        let mut gs = DMatrix::zeros(n + nu, n + nu);
        gs.view_mut((0, 0), (n, n)).copy_from(w.gamma_x);
        let mut gu = DMatrix::zeros(n + nu, n + nu);
        gu.view_mut((n, n), (nu, nu)).copy_from(w.gamma_u);
        let ws = t.transpose() * gs * &t;
        let wu = t.transpose() * gu * &t;
        let mut model = WindowModel {
            full: Interval {
                phi: DMatrix::zeros(0, 0),
                qs: DMatrix::zeros(0, 0),
                qu: DMatrix::zeros(0, 0),
            },
            m,
            ws,
            wu,
            n,
            nu,
            nd: lp.e.ncols(),
            pushed: lp.pushed.to_vec(),
            sampled: lp.sampled,
            dt,
        };
        model.full = model.interval(dt)?;
        Ok(model)
    }

    /// The generator `M` of the augmented state.
    pub fn generator(&self) -> &DMatrix<f64> {
        &self.m
    }

    /// The state-part and input-part weights `(W_s, W_u)` of the augmented state.
    pub fn weights(&self) -> (&DMatrix<f64>, &DMatrix<f64>) {
        (&self.ws, &self.wu)
    }

    /// Size of the augmented state.
    pub fn dim(&self) -> usize {
        self.m.nrows()
    }

    /// Whether the input is held (sampled feedback).
    pub fn sampled(&self) -> bool {
        self.sampled
    }

    /// The output step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    fn interval(&self, h: f64) -> Result<Interval, OdeError> {
        // one Van Loan exponential for both weights: they share its diagonal blocks
        let (phi, mut q) = interval_costs(&self.m, &[&self.ws, &self.wu], h)?;
        let qu = q.pop().expect("two weights");
        let qs = q.pop().expect("two weights");
        Ok(Interval { phi, qs, qu })
    }

    /// The augmented state at row `k` of a trial (`x`, `u` row-major) with the pulses at `t`.
    pub fn xi(&self, x: &[f64], u: &[f64], k: usize, d: &Disturbance, t: f64) -> DVector<f64> {
        let (n, m) = (self.n, self.nu);
        let mut xi = DVector::zeros(self.dim());
        for i in 0..n {
            xi[i] = x[k * n + i];
        }
        let mut off = n;
        if self.sampled {
            for j in 0..m {
                xi[n + j] = u[k * m + j];
            }
            off += m;
        }
        xi[off] = 1.0;
        self.set_forces_at(&mut xi, d, t);
        xi
    }

    /// Writes the pulse forces at time `t` into `xi`'s `tau` block.
    pub(super) fn set_forces_at(&self, xi: &mut DVector<f64>, d: &Disturbance, t: f64) {
        let off = self.dim() - self.nd;
        let mut tau = vec![0.0; self.nd];
        d.add_forces_on(t, &self.pushed, &mut tau);
        for j in 0..self.nd {
            xi[off + j] = tau[j];
        }
    }

    /// The pieces of output interval `k` (start, length), split at pulse edges inside it.
    pub fn pieces(&self, d: &Disturbance, k: usize) -> Vec<(f64, f64)> {
        let t0 = k as f64 * self.dt;
        let cuts = crate::sim::interior_edges(d, t0, self.dt);
        let mut b = Vec::with_capacity(cuts.len() + 2);
        b.push(0.0);
        b.extend(cuts);
        b.push(self.dt);
        b.windows(2).map(|w| (t0 + w[0], w[1] - w[0])).collect()
    }

    /// The exact window cost of a trial of `rows` rows under disturbance `d`.
    pub fn cost(
        &self,
        x: &[f64],
        u: &[f64],
        rows: usize,
        d: &Disturbance,
    ) -> Result<WindowCost, OdeError> {
        let mut js = 0.0;
        let mut ju = 0.0;
        // the intervals without a pulse edge inside through their Gram matrix, in blocks
        // (`window_rows`); each interval with one, piece by piece
        let p = self.dim();
        let mut gram = DMatrix::zeros(p, p);
        let mut block = Block::new(p);
        for run in runs(self, d, rows) {
            match run {
                Run::Full { start, len } => {
                    block.fill(self, x, u, d, start, len);
                    block.add_gram(&mut gram);
                }
                Run::Split(k) => {
                    let pieces = self.pieces(d, k);
                    let (t0, h0) = pieces[0];
                    let mut xi = self.xi(x, u, k, d, t0 + 0.5 * h0);
                    for (i, &(t, h)) in pieces.iter().enumerate() {
                        self.set_forces_at(&mut xi, d, t + 0.5 * h);
                        let iv = self.interval(h)?;
                        js += quad(&iv.qs, &xi);
                        ju += quad(&iv.qu, &xi);
                        if i + 1 < pieces.len() {
                            xi = &iv.phi * xi;
                        }
                    }
                }
            }
        }
        js += frobenius(&self.full.qs, &gram);
        ju += frobenius(&self.full.qu, &gram);
        Ok(WindowCost {
            state: js,
            input: ju,
        })
    }

    /// [`WindowModel::xi`] into the slice `v` (of length [`WindowModel::dim`]), without
    /// allocating.
    pub(super) fn fill_xi(
        &self,
        v: &mut [f64],
        x: &[f64],
        u: &[f64],
        k: usize,
        d: &Disturbance,
        t: f64,
    ) {
        let (n, m) = (self.n, self.nu);
        v.fill(0.0);
        v[..n].copy_from_slice(&x[k * n..(k + 1) * n]);
        let mut off = n;
        if self.sampled {
            v[n..n + m].copy_from_slice(&u[k * m..(k + 1) * m]);
            off += m;
        }
        v[off] = 1.0;
        let tau = v.len() - self.nd;
        d.add_forces_on(t, &self.pushed, &mut v[tau..]);
    }

    /// The exact state `x(t_k + s)` inside output interval `k` (`0 <= s <= dt`).
    pub fn state_at(
        &self,
        x: &[f64],
        u: &[f64],
        k: usize,
        d: &Disturbance,
        s: f64,
    ) -> Result<DVector<f64>, OdeError> {
        let pieces = self.pieces(d, k);
        let t0 = k as f64 * self.dt;
        let mut xi = self.xi(x, u, k, d, t0 + 0.5 * pieces[0].1);
        for (i, &(t, h)) in pieces.iter().enumerate() {
            self.set_forces_at(&mut xi, d, t + 0.5 * h);
            let start = t - t0;
            if s <= start + h || i + 1 == pieces.len() {
                xi = expm(&(&self.m * (s - start).max(0.0)))? * xi;
                break;
            }
            xi = expm(&(&self.m * h))? * xi;
        }
        Ok(xi.rows(0, self.n).into_owned())
    }
}

/// `v^T Q v`, column by column (`Q` column-major), skipping the zero entries of `v`.
#[inline]
fn quad(q: &DMatrix<f64>, v: &DVector<f64>) -> f64 {
    let p = v.len();
    let vs = v.as_slice();
    let mut s = 0.0;
    for (col, &vj) in q.as_slice().chunks_exact(p.max(1)).zip(vs) {
        if vj == 0.0 {
            continue;
        }
        s += dot(col, vs) * vj;
    }
    s
}

/// `a . b` in eight interleaved partial sums (they vectorise; a window cost is two such dot
/// products of the augmented state's length per column and row of a trial).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    const L: usize = 8;
    let n = a.len().min(b.len()) / L * L;
    let mut acc = [0.0; L];
    for (x, y) in a[..n].chunks_exact(L).zip(b[..n].chunks_exact(L)) {
        for k in 0..L {
            acc[k] += x[k] * y[k];
        }
    }
    let mut r = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for (x, y) in a[n..].iter().zip(&b[n..]) {
        r += x * y;
    }
    r
}

/// Whether a pulse edge of `d` lies strictly inside `[t0, t0 + h]` (the test of
/// [`crate::sim::interior_edges`], without collecting the edges).
#[inline]
pub(super) fn has_interior_edge(d: &Disturbance, t0: f64, h: f64) -> bool {
    let tol = 1e-9 * h;
    d.pulses.iter().any(|p| {
        [p.start, p.start + p.duration]
            .iter()
            .any(|&t| t - t0 > tol && t - t0 < h - tol)
    })
}

/// The generator `M` of `xi` and the map `T` with `[e; u] = T xi` (see the module docs).
pub fn generator(lp: &LinearLoop<'_>, reference: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = lp.a.nrows();
    let nu = lp.b.ncols();
    let nd = lp.e.ncols();
    let xr = DVector::from_column_slice(lp.x_ref);
    let ur = DVector::from_column_slice(lp.u_ref);
    let hold = if lp.sampled { nu } else { 0 };
    let p = n + hold + 1 + nd;
    let one = n + hold;
    let mut m = DMatrix::zeros(p, p);
    let mut t = DMatrix::zeros(n + nu, p);
    t.view_mut((0, 0), (n, n)).fill_with_identity();
    for i in 0..n {
        t[(i, one)] = -reference[i];
        m[(i, one)] = lp.c0[i];
    }
    if lp.sampled {
        m.view_mut((0, 0), (n, n)).copy_from(lp.a);
        m.view_mut((0, n), (n, nu)).copy_from(lp.b);
        t.view_mut((n, n), (nu, nu)).fill_with_identity();
    } else {
        // u = (u* + K x*) - K x
        m.view_mut((0, 0), (n, n)).copy_from(&(lp.a - lp.b * lp.k));
        let u_off = &ur + lp.k * &xr;
        let bu = lp.b * &u_off;
        for i in 0..n {
            m[(i, one)] += bu[i];
        }
        t.view_mut((n, 0), (nu, n)).copy_from(&(-lp.k));
        for j in 0..nu {
            t[(n + j, one)] = u_off[j];
        }
    }
    m.view_mut((0, one + 1), (n, nd)).copy_from(lp.e);
    (m, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_matches_the_plain_double_sum() {
        // lengths below, at and past the eight partial sums, with zero entries skipped
        for p in [1, 5, 8, 13, 40] {
            let q = DMatrix::from_fn(p, p, |i, j| {
                ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * j as f64
            });
            let v = DVector::from_fn(p, |i, _| {
                if i % 4 == 1 {
                    0.0
                } else {
                    1.0 / (i + 1) as f64
                }
            });
            let mut want = 0.0;
            for i in 0..p {
                for j in 0..p {
                    want += v[i] * q[(i, j)] * v[j];
                }
            }
            let got = quad(&q, &v);
            assert!(
                (got - want).abs() <= 1e-13 * want.abs().max(1.0),
                "p {p}: {got} vs {want}"
            );
        }
    }

    /// The cost row by row, each interval's two quadratic forms (the Gram-matrix route's
    /// reference).
    fn cost_by_rows(m: &WindowModel, x: &[f64], u: &[f64], rows: usize, d: &Disturbance) -> f64 {
        let mut j = 0.0;
        for k in 0..rows - 1 {
            let pieces = m.pieces(d, k);
            let (t0, h0) = pieces[0];
            let mut xi = m.xi(x, u, k, d, t0 + 0.5 * h0);
            for &(t, h) in &pieces {
                m.set_forces_at(&mut xi, d, t + 0.5 * h);
                let iv = m.interval(h).unwrap();
                j += quad(&iv.qs, &xi) + quad(&iv.qu, &xi);
                xi = &iv.phi * xi;
            }
        }
        j
    }

    #[test]
    fn the_gram_matrix_cost_equals_the_cost_row_by_row() {
        // augmented sizes 4, 8 (fixed kernels), 12, 24 (plain loop), 32 (gemm)
        for (n, sampled) in [(2, false), (6, false), (10, false), (20, true), (30, false)] {
            let rows = 101;
            let (m, d, x, u, _) = super::super::window_rows::fixture::model(n, sampled, rows);
            let c = m.cost(&x, &u, rows, &d).unwrap();
            let want = cost_by_rows(&m, &x, &u, rows, &d);
            let got = c.state + c.input;
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "n {n}: {got} vs {want}"
            );
        }
    }
}
