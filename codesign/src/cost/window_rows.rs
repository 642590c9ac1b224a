//! A trial's output intervals in blocks, for the window cost and its gradient.
//!
//! The intervals without a pulse edge inside (all of them but a few) share one propagator and
//! one cost matrix, so their sum `sum_k xi_k^T Q xi_k` is the Frobenius product `<Q, S>` of `Q`
//! with the Gram matrix `S = sum_k xi_k xi_k^T` of their augmented states. `S` is accumulated
//! [`BLOCK`] rows at a time as one matrix product (`X X^T` of the block's states side by side),
//! which for a large augmented state runs as a cache-blocked `gemm` and for a small one replaces
//! two quadratic forms per row by one symmetric update. The same holds for the gradient's terms
//! (`sum_k xi_k^T dQ xi_k = <dQ, S>`, `sum_k dxi_k^T Q xi_k = <Q, sum_k dxi_k xi_k^T>`), and the
//! forcing `dPhi xi_k` of the sensitivity recursion is one product per block too. Small
//! augmented states (up to `SMALL`) take plain loops instead of `gemm`, which pays only past
//! them.

use nalgebra::DMatrix;

use super::WindowModel;
use super::window::has_interior_edge;
use crate::sim::Disturbance;

/// Rows per block.
pub(super) const BLOCK: usize = 32;

/// A stretch of a trial's output intervals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Run {
    /// Intervals `start..start + len`, none with a pulse edge inside, at most [`BLOCK`].
    Full {
        /// First interval.
        start: usize,
        /// How many.
        len: usize,
    },
    /// Interval `k`, with a pulse edge inside (split there).
    Split(usize),
}

/// The stretches of the `rows - 1` output intervals of a trial under `d`, in order.
pub(super) fn runs(model: &WindowModel, d: &Disturbance, rows: usize) -> Vec<Run> {
    let dt = model.dt();
    let mut out = Vec::new();
    let mut start = None::<usize>;
    let intervals = rows.saturating_sub(1);
    for k in 0..=intervals {
        let split = k < intervals && has_interior_edge(d, k as f64 * dt, dt);
        let full_here = k < intervals && !split;
        if let Some(s) = start
            && (!full_here || k - s == BLOCK)
        {
            out.push(Run::Full {
                start: s,
                len: k - s,
            });
            start = None;
        }
        if full_here && start.is_none() {
            start = Some(k);
        }
        if split {
            out.push(Run::Split(k));
        }
    }
    out
}

/// The augmented states of up to [`BLOCK`] consecutive intervals, as columns (`x`) and as rows
/// (`xt`).
#[derive(Debug, Clone)]
pub(super) struct Block {
    /// `p x BLOCK`: column `j` is the state of the block's interval `j`.
    pub x: DMatrix<f64>,
    /// `BLOCK x p`: its transpose (empty for a small state: the plain loops read `x`).
    pub xt: DMatrix<f64>,
    /// Intervals held.
    pub len: usize,
}

impl Block {
    /// An empty block for augmented states of size `p`.
    pub fn new(p: usize) -> Self {
        Block {
            x: DMatrix::zeros(p, BLOCK),
            // read by `gemm` only
            xt: DMatrix::zeros(if p > SMALL { BLOCK } else { 0 }, p),
            len: 0,
        }
    }

    /// Fills the block with the states of intervals `start..start + len` of a trial (`x`, `u`
    /// row-major), the pulse forces at each interval's midpoint.
    pub fn fill(
        &mut self,
        model: &WindowModel,
        x: &[f64],
        u: &[f64],
        d: &Disturbance,
        start: usize,
        len: usize,
    ) {
        let p = model.dim();
        let dt = model.dt();
        self.len = len;
        let cols = self.x.as_mut_slice();
        for j in 0..len {
            let k = start + j;
            let col = &mut cols[j * p..(j + 1) * p];
            model.fill_xi(col, x, u, k, d, k as f64 * dt + 0.5 * dt);
        }
        if p > SMALL {
            for j in 0..len {
                for i in 0..p {
                    self.xt[(j, i)] = self.x[(i, j)];
                }
            }
        }
    }

    /// `s += X X^T` over the block's intervals.
    pub fn add_gram(&self, s: &mut DMatrix<f64>) {
        self.add_outer(s, &self.x);
    }

    /// `c += A X^T` over the block's intervals (`a`: `p x BLOCK`, its first columns those of
    /// the block's intervals).
    pub fn add_outer(&self, c: &mut DMatrix<f64>, a: &DMatrix<f64>) {
        let (p, l) = (self.x.nrows(), self.len);
        if p > SMALL {
            c.gemm(1.0, &a.columns(0, l), &self.xt.rows(0, l), 1.0);
            return;
        }
        let (xs, avs, cs) = (self.x.as_slice(), a.as_slice(), c.as_mut_slice());
        let (xs, avs) = (&xs[..p * l], &avs[..p * l]);
        fixed!(p, outer_fixed(cs, avs, xs), outer_dyn(p, cs, avs, xs));
    }

    /// `out = M X` over the block's intervals (`m`: `p x p`; `out`: `p x BLOCK`).
    pub fn times(&self, m: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        let (p, l) = (self.x.nrows(), self.len);
        if p > SMALL {
            out.columns_mut(0, l)
                .gemm(1.0, m, &self.x.columns(0, l), 0.0);
            return;
        }
        let xs = &self.x.as_slice()[..p * l];
        let os = &mut out.as_mut_slice()[..p * l];
        for (o, v) in os.chunks_exact_mut(p).zip(xs.chunks_exact(p)) {
            gemv(o, m, v);
        }
    }
}

/// Calls `$f::<P>($args)` for the augmented state's size `P` up to 8 (loops of a size known at
/// compile time unroll and vectorise), `$g` otherwise.
macro_rules! fixed {
    ($p:expr, $f:ident($($a:expr),*), $g:expr) => {
        match $p {
            1 => $f::<1>($($a),*),
            2 => $f::<2>($($a),*),
            3 => $f::<3>($($a),*),
            4 => $f::<4>($($a),*),
            5 => $f::<5>($($a),*),
            6 => $f::<6>($($a),*),
            7 => $f::<7>($($a),*),
            8 => $f::<8>($($a),*),
            _ => $g,
        }
    };
}
use fixed;

/// `C += sum_j a_j x_j^T` over the columns `a_j`, `x_j` of `a`, `x` (`C` is `P x P`).
fn outer_fixed<const P: usize>(c: &mut [f64], a: &[f64], x: &[f64]) {
    for (aj, xj) in a.chunks_exact(P).zip(x.chunks_exact(P)) {
        let aj: &[f64; P] = aj.try_into().expect("P entries");
        for (cc, &w) in c.chunks_exact_mut(P).zip(xj) {
            let cc: &mut [f64; P] = cc.try_into().expect("P entries");
            for r in 0..P {
                cc[r] += w * aj[r];
            }
        }
    }
}

/// [`outer_fixed`] for any size `p`.
fn outer_dyn(p: usize, c: &mut [f64], a: &[f64], x: &[f64]) {
    for (aj, xj) in a.chunks_exact(p).zip(x.chunks_exact(p)) {
        for (cc, &w) in c.chunks_exact_mut(p).zip(xj) {
            if w != 0.0 {
                for (ci, ai) in cc.iter_mut().zip(aj) {
                    *ci += w * ai;
                }
            }
        }
    }
}

/// `y = A v` (`A` is `P x P`, column-major).
fn gemv_fixed<const P: usize>(y: &mut [f64], a: &[f64], v: &[f64]) {
    let y: &mut [f64; P] = y.try_into().expect("P entries");
    *y = [0.0; P];
    for (col, &w) in a.chunks_exact(P).zip(v) {
        let col: &[f64; P] = col.try_into().expect("P entries");
        for r in 0..P {
            y[r] += w * col[r];
        }
    }
}

/// [`gemv_fixed`] for any size `p`, skipping the zero entries of `v`.
fn gemv_dyn(p: usize, y: &mut [f64], a: &[f64], v: &[f64]) {
    y.fill(0.0);
    for (col, &w) in a.chunks_exact(p.max(1)).zip(v) {
        if w != 0.0 {
            for (yi, ai) in y.iter_mut().zip(col) {
                *yi += w * ai;
            }
        }
    }
}

/// Augmented states up to this size take the plain loops; larger ones the blocked `gemm`.
const SMALL: usize = 24;

/// `y = A v` (`A` square, column-major).
pub(super) fn gemv(y: &mut [f64], a: &DMatrix<f64>, v: &[f64]) {
    let p = y.len();
    let a = a.as_slice();
    fixed!(p, gemv_fixed(y, a, v), gemv_dyn(p, y, a, v));
}

/// `<A, B> = sum_ij A_ij B_ij`.
pub(super) fn frobenius(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .map(|(x, y)| x * y)
        .sum()
}

/// Test fixtures: a window model of `n` states (`n / 2` DoFs, one input) with a pulse at
/// DoF 0 whose edges fall inside intervals, and a trial's worth of made-up samples (the cost
/// and its gradient are defined for any samples).
#[cfg(test)]
pub(super) mod fixture {
    use nalgebra::DMatrix;

    use super::super::{LinearLoop, Weights, WindowModel};
    use crate::sim::{Disturbance, Pulse};

    /// The model, the disturbance, `x` and `u` (row-major, `rows` rows), and the loop's `K`.
    pub fn model(
        n: usize,
        sampled: bool,
        rows: usize,
    ) -> (WindowModel, Disturbance, Vec<f64>, Vec<f64>, DMatrix<f64>) {
        let a = DMatrix::from_fn(n, n, |i, j| {
            ((i * 5 + j * 3) % 7) as f64 * 0.1 - 0.3 - if i == j { 1.0 } else { 0.0 }
        });
        let b = DMatrix::from_fn(n, 1, |i, _| 0.5 + 0.1 * i as f64);
        let e = DMatrix::from_fn(n, 1, |i, _| if i == n / 2 { 1.0 } else { 0.0 });
        let k = DMatrix::from_fn(1, n, |_, j| 0.3 + 0.05 * j as f64);
        let c0 = vec![0.01; n];
        let x_ref = vec![0.02; n];
        let u_ref = vec![0.1];
        let lp = LinearLoop {
            a: &a,
            b: &b,
            e: &e,
            pushed: &[0],
            c0: &c0,
            k: &k,
            x_ref: &x_ref,
            u_ref: &u_ref,
            sampled,
        };
        let gx = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 + i as f64 } else { 0.0 });
        let gu = DMatrix::from_element(1, 1, 0.3);
        let reference = vec![0.01; n];
        let w = Weights {
            gamma_x: &gx,
            gamma_u: &gu,
            reference: &reference,
        };
        let dt = 0.01;
        let model = WindowModel::new(&lp, &w, dt).expect("a model");
        let d = Disturbance {
            name: "pulse".into(),
            offset: vec![0.0; n],
            pulses: vec![Pulse {
                dof: 0,
                magnitude: 2.0,
                start: 0.1234,
                duration: 0.3456,
            }],
        };
        let x = (0..rows * n)
            .map(|i| (0.37 * i as f64).sin() * (-0.001 * i as f64).exp())
            .collect();
        let u = (0..rows).map(|i| (0.21 * i as f64).cos()).collect();
        (model, d, x, u, k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_cover_every_interval_once_in_order_splitting_at_pulse_edges() {
        let (model, d, ..) = fixture::model(4, false, 0);
        for rows in [0, 1, 2, 33, 34, 100, 101] {
            let mut next = 0;
            for run in runs(&model, &d, rows) {
                match run {
                    Run::Full { start, len } => {
                        assert_eq!(start, next);
                        assert!((1..=BLOCK).contains(&len));
                        for k in start..start + len {
                            assert!(!has_interior_edge(&d, k as f64 * 0.01, 0.01));
                        }
                        next += len;
                    }
                    Run::Split(k) => {
                        assert_eq!(k, next);
                        assert!(has_interior_edge(&d, k as f64 * 0.01, 0.01));
                        next += 1;
                    }
                }
            }
            assert_eq!(next, rows.saturating_sub(1), "rows {rows}");
        }
        // the pulse's two edges (0.1234 and 0.4690) fall inside intervals 12 and 46
        let splits: Vec<_> = runs(&model, &d, 101)
            .into_iter()
            .filter(|r| matches!(r, Run::Split(_)))
            .collect();
        assert_eq!(splits, vec![Run::Split(12), Run::Split(46)]);
    }

    #[test]
    fn the_kernels_equal_the_plain_products_at_every_size() {
        // sizes of the fixed kernels, the plain loop and `gemm`
        for p in [1, 3, 5, 8, 9, 17, 24, 25, 40] {
            let m = DMatrix::from_fn(p, p, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
            let mut block = Block::new(p);
            block.len = BLOCK - 3;
            for j in 0..BLOCK {
                for i in 0..p {
                    let v = if (i + j) % 5 == 2 {
                        0.0
                    } else {
                        1.0 / (1 + i + 2 * j) as f64
                    };
                    block.x[(i, j)] = v;
                    if p > SMALL {
                        block.xt[(j, i)] = v;
                    }
                }
            }
            let l = block.len;
            let xs = block.x.columns(0, l).into_owned();
            let a = DMatrix::from_fn(p, BLOCK, |i, j| (i as f64 - j as f64) * 0.01);
            let mut c = DMatrix::from_element(p, p, 0.5);
            block.add_outer(&mut c, &a);
            let want = DMatrix::from_element(p, p, 0.5) + a.columns(0, l) * xs.transpose();
            assert!((&c - &want).amax() <= 1e-13 * want.amax(), "outer, p {p}");
            let mut out = DMatrix::zeros(p, BLOCK);
            block.times(&m, &mut out);
            let want = &m * &xs;
            assert!(
                (out.columns(0, l) - &want).amax() <= 1e-13 * want.amax(),
                "times, p {p}"
            );
            let mut y = vec![0.0; p];
            gemv(&mut y, &m, xs.column(1).as_slice());
            let want = &m * xs.column(1);
            let err = y
                .iter()
                .zip(want.iter())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(err <= 1e-13 * want.amax(), "gemv, p {p}");
        }
    }

    #[test]
    fn frobenius_is_the_sum_of_entrywise_products() {
        let a = DMatrix::from_fn(3, 2, |i, j| (i + 2 * j) as f64);
        let b = DMatrix::from_fn(3, 2, |i, j| 1.0 + i as f64 - j as f64);
        let want: f64 = (0..3)
            .flat_map(|i| (0..2).map(move |j| (i, j)))
            .map(|(i, j)| a[(i, j)] * b[(i, j)])
            .sum();
        assert_eq!(frobenius(&a, &b), want);
    }
}
