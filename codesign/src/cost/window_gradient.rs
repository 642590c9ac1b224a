//! The exact derivative of a linear loop's window cost ([`super::WindowModel`]) along parameter
//! directions: discrete-time forward sensitivity of the exact recursion.
//!
//! With `xi_{k+1} = Phi xi_k` and `J = sum_k xi_k^T Qd xi_k` over the output intervals (split at
//! pulse edges), a direction `(dM, dW)` of the generator and weight gives
//! `dxi_{k+1} = Phi dxi_k + dPhi xi_k` and `dJ = sum_k 2 xi_k^T Qd dxi_k + xi_k^T dQd xi_k`, with
//! `dPhi`, `dQd` exact from [`solvers::ode::interval_cost_derivatives`]. The trial's samples
//! give `xi_k`; `dxi_0 = 0` (the initial state does not depend on the parameters). A sampled
//! loop's held input is reset at every sample: `du_k = -dK (y_k - x*) - K dx_k` on the channels
//! not saturated, `y_k` the measured state.

use nalgebra::{DMatrix, DVector};
use solvers::ode::{OdeError, interval_cost_derivatives};

use super::WindowModel;
use super::window_rows::{BLOCK, Block, Run, frobenius, gemv, runs};
use crate::sim::Disturbance;

/// One parameter direction of the augmented generator and the two weights.
#[derive(Debug, Clone)]
pub struct WindowDirection {
    /// `dM`.
    pub dm: DMatrix<f64>,
    /// `dW_s` (state part).
    pub dws: DMatrix<f64>,
    /// `dW_u` (input part).
    pub dwu: DMatrix<f64>,
}

/// A sampled loop's input update, for the held input's sensitivity.
#[derive(Debug, Clone, Copy)]
pub struct HeldInput<'a> {
    /// Output steps per sample.
    pub ratio: usize,
    /// `K`.
    pub k: &'a DMatrix<f64>,
    /// `dK` per direction.
    pub dk: &'a [DMatrix<f64>],
    /// `x*` of the controller.
    pub x_ref: &'a [f64],
    /// `u*` of the controller.
    pub u_ref: &'a [f64],
    /// Input limits.
    pub saturation: Option<&'a [f64]>,
    /// The measured states at the output rows (row-major, like the trial's `x`).
    pub y: &'a [f64],
}

/// Derivatives of one trial's window cost and end state.
#[derive(Debug, Clone)]
pub struct WindowGradient {
    /// `dJ_window` (state plus input parts) per direction.
    pub dj: Vec<f64>,
    /// `dx(T)` per direction.
    pub dx_end: Vec<DVector<f64>>,
}

/// The matrices of one piece length and their derivatives.
struct PieceDerivative {
    phi: DMatrix<f64>,
    q: DMatrix<f64>,
    dphi: Vec<DMatrix<f64>>,
    dq: Vec<DMatrix<f64>>,
}

impl WindowModel {
    fn piece_derivative(
        &self,
        dirs: &[WindowDirection],
        h: f64,
    ) -> Result<PieceDerivative, OdeError> {
        // the interval cost is linear in the weight: one Van Loan block for W_s + W_u
        let (ws, wu) = self.weights();
        let dw: Vec<_> = dirs
            .iter()
            .map(|d| (d.dm.clone(), &d.dws + &d.dwu))
            .collect();
        let (b, db) = interval_cost_derivatives(self.generator(), &(ws + wu), &dw, h)?;
        Ok(PieceDerivative {
            phi: b.phi,
            q: b.q,
            dphi: db.iter().map(|d| d.dphi.clone()).collect(),
            dq: db.into_iter().map(|d| d.dq).collect(),
        })
    }

    /// The derivative of the window cost of a trial (`x`, `u` row-major, `rows` rows) under
    /// disturbance `d` along `dirs`; `held` for a sampled loop.
    pub fn cost_gradient(
        &self,
        x: &[f64],
        u: &[f64],
        rows: usize,
        d: &Disturbance,
        dirs: &[WindowDirection],
        held: Option<HeldInput<'_>>,
    ) -> Result<WindowGradient, OdeError> {
        let np = dirs.len();
        let n = x.len() / rows.max(1);
        let full = self.piece_derivative(dirs, self.dt())?;
        let dim = self.dim();
        let mut dxi: Vec<DVector<f64>> = vec![DVector::zeros(dim); np];
        let mut dj = vec![0.0; np];
        let mut s = Scratch::new(dim, n, held.map_or(0, |h| h.k.nrows()));
        // the intervals without a pulse edge inside in blocks (`window_rows`): their Gram
        // matrix, each direction's forcing `dPhi xi_k` as one product and the cross Gram
        // matrix `sum_k dxi_k xi_k^T`; each interval with an edge inside, piece by piece
        let mut gram = DMatrix::zeros(dim, dim);
        let mut cross = vec![DMatrix::zeros(dim, dim); np];
        let mut block = Block::new(dim);
        let mut forcing = vec![DMatrix::zeros(dim, BLOCK); np];
        let mut before = vec![DMatrix::zeros(dim, BLOCK); np];
        for run in runs(self, d, rows) {
            match run {
                Run::Full { start, len } => {
                    block.fill(self, x, u, d, start, len);
                    for (f, dphi) in forcing.iter_mut().zip(&full.dphi) {
                        block.times(dphi, f);
                    }
                    for j in 0..len {
                        if let Some(h) = &held
                            && (start + j) % h.ratio == 0
                        {
                            reset_held(h, start + j, n, &mut dxi, &mut s);
                        }
                        let col = j * dim..(j + 1) * dim;
                        for i in 0..np {
                            let d = dxi[i].as_mut_slice();
                            before[i].as_mut_slice()[col.clone()].copy_from_slice(d);
                            let phi_d = s.phi_dxi.as_mut_slice();
                            gemv(phi_d, &full.phi, d);
                            let f = &forcing[i].as_slice()[col.clone()];
                            for ((v, a), b) in d.iter_mut().zip(&*phi_d).zip(f) {
                                *v = a + b;
                            }
                        }
                    }
                    block.add_gram(&mut gram);
                    for (c, b) in cross.iter_mut().zip(&before) {
                        block.add_outer(c, b);
                    }
                }
                Run::Split(k) => {
                    if let Some(h) = &held
                        && k % h.ratio == 0
                    {
                        reset_held(h, k, n, &mut dxi, &mut s);
                    }
                    let pieces = self.pieces(d, k);
                    let (t0, h0) = pieces[0];
                    let mut xi = self.xi(x, u, k, d, t0 + 0.5 * h0);
                    for &(t, h) in &pieces {
                        self.set_forces_at(&mut xi, d, t + 0.5 * h);
                        let pd = self.piece_derivative(dirs, h)?;
                        step(&pd, &xi, &mut dxi, &mut dj, &mut s);
                        xi = &pd.phi * xi;
                    }
                }
            }
        }
        for i in 0..np {
            dj[i] += frobenius(&full.dq[i], &gram) + 2.0 * frobenius(&full.q, &cross[i]);
        }
        Ok(WindowGradient {
            dj,
            dx_end: dxi.iter().map(|v| v.rows(0, n).into_owned()).collect(),
        })
    }
}

/// Work vectors of [`WindowModel::cost_gradient`], allocated once per trial.
struct Scratch {
    /// `Q xi`.
    qxi: DVector<f64>,
    /// `dQ_i xi`.
    dqxi: DVector<f64>,
    /// `Phi dxi_i`.
    phi_dxi: DVector<f64>,
    /// `dPhi_i xi`.
    dphi_xi: DVector<f64>,
    /// `y - x*` (held input).
    e: DVector<f64>,
    /// `K e`, then `u* - K e` (held input).
    v: DVector<f64>,
    /// `dK_i e` (held input).
    dke: DVector<f64>,
    /// `K dx_i` (held input).
    kdx: DVector<f64>,
}

impl Scratch {
    fn new(dim: usize, n: usize, m: usize) -> Self {
        Scratch {
            qxi: DVector::zeros(dim),
            dqxi: DVector::zeros(dim),
            phi_dxi: DVector::zeros(dim),
            dphi_xi: DVector::zeros(dim),
            e: DVector::zeros(n),
            v: DVector::zeros(m),
            dke: DVector::zeros(m),
            kdx: DVector::zeros(m),
        }
    }
}

/// One piece: accumulates `2 xi^T Q dxi + xi^T dQ xi` and advances `dxi`, without allocating
/// (the products are those of `&A * x`: `gemv` with `beta = 0`, the same numbers).
fn step(
    pd: &PieceDerivative,
    xi: &DVector<f64>,
    dxi: &mut [DVector<f64>],
    dj: &mut [f64],
    s: &mut Scratch,
) {
    s.qxi.gemv(1.0, &pd.q, xi, 0.0);
    for i in 0..dxi.len() {
        s.dqxi.gemv(1.0, &pd.dq[i], xi, 0.0);
        dj[i] += 2.0 * s.qxi.dot(&dxi[i]) + xi.dot(&s.dqxi);
        s.phi_dxi.gemv(1.0, &pd.phi, &dxi[i], 0.0);
        s.dphi_xi.gemv(1.0, &pd.dphi[i], xi, 0.0);
        for ((d, a), b) in dxi[i].iter_mut().zip(&s.phi_dxi).zip(&s.dphi_xi) {
            *d = a + b;
        }
    }
}

/// The held input's sensitivity at sample row `k`: `du = -dK (y - x*) - K dx`, zero on the
/// saturated channels.
fn reset_held(h: &HeldInput<'_>, k: usize, n: usize, dxi: &mut [DVector<f64>], s: &mut Scratch) {
    let m = h.k.nrows();
    let y = &h.y[k * n..(k + 1) * n];
    for ((e, y), r) in s.e.iter_mut().zip(y).zip(h.x_ref) {
        *e = y - r;
    }
    s.v.gemv(1.0, h.k, &s.e, 0.0);
    for (v, r) in s.v.iter_mut().zip(h.u_ref) {
        *v = r - *v;
    }
    for (i, dx) in dxi.iter_mut().enumerate() {
        s.dke.gemv(1.0, &h.dk[i], &s.e, 0.0);
        s.kdx.gemv(1.0, h.k, &dx.rows(0, n), 0.0);
        for j in 0..m {
            let saturated = h.saturation.is_some_and(|lim| s.v[j].abs() > lim[j]);
            dx[n + j] = if saturated { 0.0 } else { -s.dke[j] - s.kdx[j] };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cost::window_rows::fixture;

    /// The gradient row by row ([`step`] for every interval: the blocked route's reference).
    fn gradient_by_rows(
        m: &WindowModel,
        (x, u, rows): (&[f64], &[f64], usize),
        d: &Disturbance,
        dirs: &[WindowDirection],
        held: Option<HeldInput<'_>>,
    ) -> Vec<f64> {
        let n = x.len() / rows;
        let dim = m.dim();
        let mut dxi = vec![DVector::zeros(dim); dirs.len()];
        let mut dj = vec![0.0; dirs.len()];
        let mut s = Scratch::new(dim, n, held.map_or(0, |h| h.k.nrows()));
        for k in 0..rows - 1 {
            if let Some(h) = &held
                && k % h.ratio == 0
            {
                reset_held(h, k, n, &mut dxi, &mut s);
            }
            let pieces = m.pieces(d, k);
            let (t0, h0) = pieces[0];
            let mut xi = m.xi(x, u, k, d, t0 + 0.5 * h0);
            for &(t, h) in &pieces {
                m.set_forces_at(&mut xi, d, t + 0.5 * h);
                let pd = m.piece_derivative(dirs, h).unwrap();
                step(&pd, &xi, &mut dxi, &mut dj, &mut s);
                xi = &pd.phi * xi;
            }
        }
        dj
    }

    #[test]
    fn the_blocked_gradient_equals_the_gradient_row_by_row() {
        // augmented sizes 4, 8 (fixed kernels), 12, 23 (plain loop), 32 (gemm); the sampled
        // case resets the held input every third row, inside and across blocks
        for (n, sampled) in [(2, false), (6, true), (10, false), (20, true), (30, false)] {
            let rows = 101;
            let (m, d, x, u, k) = fixture::model(n, sampled, rows);
            let p = m.dim();
            let dirs: Vec<WindowDirection> = (0..2)
                .map(|r| WindowDirection {
                    dm: DMatrix::from_fn(p, p, |i, j| {
                        if i < n {
                            0.01 * ((i + 2 * j + r) % 5) as f64
                        } else {
                            0.0
                        }
                    }),
                    dws: DMatrix::from_fn(p, p, |i, j| 0.001 * (i + j + r) as f64),
                    dwu: DMatrix::from_fn(p, p, |i, j| if i == j { 0.002 } else { 0.0 }),
                })
                .collect();
            let dk: Vec<DMatrix<f64>> = (0..2)
                .map(|r| DMatrix::from_fn(1, n, |_, j| 0.01 * (j + r) as f64))
                .collect();
            let (x_ref, u_ref) = (vec![0.02; n], vec![0.1]);
            let held = sampled.then(|| HeldInput {
                ratio: 3,
                k: &k,
                dk: &dk,
                x_ref: &x_ref,
                u_ref: &u_ref,
                saturation: None,
                y: &x,
            });
            let g = m.cost_gradient(&x, &u, rows, &d, &dirs, held).unwrap();
            let want = gradient_by_rows(&m, (&x, &u, rows), &d, &dirs, held);
            for (a, b) in g.dj.iter().zip(&want) {
                assert!(
                    (a - b).abs() <= 1e-11 * b.abs().max(1e-300),
                    "n {n}: {a} vs {b}"
                );
            }
        }
    }
}
