//! Star (repeated real eigenvalue `l` with two eigenvectors): `qhat = a e^{l t}`, `theta = (l)`,
//! `l <= 0` (stable) or `l >= 0` (unstable).

use num_complex::Complex64;
use solvers::lsq::combine;

use super::basis::{Grid, exp_series};
use super::family::{Family, Hints, Scales, Template, Variant, rate_box, rate_candidates, signed};

/// The star template.
#[derive(Debug, Clone, Copy)]
pub struct Star;

/// Fills an exponential column `e^{l t}` (then `l e^{l t}`).
pub(crate) fn exp_column(l: f64, grid: &Grid, col: &mut [f64]) {
    let n = grid.len();
    exp_series(l, grid, &mut col[..n]);
    for i in 0..n {
        col[n + i] = l * col[i];
    }
}

/// Fills the `l` derivative `t e^{l t}` (then `(1 + l t) e^{l t}`) of an exponential column.
pub(crate) fn exp_derivative(l: f64, grid: &Grid, col: &[f64], dcol: &mut [f64]) {
    let n = grid.len();
    for (i, &t) in grid.t.iter().enumerate() {
        let e = col[i];
        dcol[i] = t * e;
        dcol[n + i] = e + l * t * e;
    }
}

/// The rows `(t e, e + l t e)` of [`exp_derivative`] at time `t` for the column value `e`.
#[inline(always)]
pub(crate) fn exp_derivative_rows(l: f64, t: f64, e: f64) -> (f64, f64) {
    (t * e, e + l * t * e)
}

/// The position rows of [`exp_derivative`]: `t e^{l t}`.
pub(crate) fn exp_position_derivative(grid: &Grid, col: &[f64], dcol: &mut [f64]) {
    for ((d, &e), &t) in dcol.iter_mut().zip(col).zip(&grid.t) {
        *d = t * e;
    }
}

/// Starts for a one-rate family: the rate candidates with the variant's sign.
pub(crate) fn rate_starts(s: &Scales, h: &Hints, v: Variant) -> Vec<Vec<f64>> {
    let (lo, hi) = rate_box(s, v);
    rate_candidates(s, h, v, 12)
        .into_iter()
        .map(|r| vec![signed(v, r).clamp(lo, hi)])
        .collect()
}

impl Template for Star {
    fn family(&self) -> Family {
        Family::Star
    }
    fn n_nonlinear(&self) -> usize {
        1
    }
    fn n_linear(&self) -> usize {
        1
    }
    fn variants(&self) -> &'static [Variant] {
        &[Variant::Stable, Variant::Unstable]
    }
    fn bounds(&self, s: &Scales, v: Variant) -> (Vec<f64>, Vec<f64>) {
        let (lo, hi) = rate_box(s, v);
        (vec![lo], vec![hi])
    }
    fn starts(&self, s: &Scales, h: &Hints, v: Variant) -> Vec<Vec<f64>> {
        rate_starts(s, h, v)
    }
    fn columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        exp_column(theta[0], grid, phi);
    }
    fn derivatives(&self, theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        exp_derivative(theta[0], grid, phi, dphi);
    }
    fn position_columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        exp_series(theta[0], grid, &mut phi[..grid.len()]);
    }
    fn position_derivatives(&self, _theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        exp_position_derivative(grid, phi, dphi);
    }
    fn combined(&self, theta: &[f64], grid: &Grid, phi: &[f64], c: &[f64], u: &mut [f64]) -> bool {
        let (l, n, cc) = (theta[0], grid.len(), [c[0]]);
        for (i, &t) in grid.t.iter().enumerate() {
            let (d, dd) = exp_derivative_rows(l, t, phi[i]);
            u[i] = combine(cc, [d]);
            u[n + i] = combine(cc, [dd]);
        }
        true
    }
    fn position_combined(
        &self,
        _theta: &[f64],
        grid: &Grid,
        phi: &[f64],
        c: &[f64],
        u: &mut [f64],
    ) -> bool {
        for ((o, &e), &t) in u.iter_mut().zip(phi).zip(&grid.t) {
            *o = combine([c[0]], [t * e]);
        }
        true
    }
    fn params(&self, theta: &[f64], c: &[f64]) -> Vec<(&'static str, f64)> {
        vec![("l", theta[0]), ("a", c[0])]
    }
    fn eigenvalues(&self, theta: &[f64]) -> [Complex64; 2] {
        [Complex64::new(theta[0], 0.0); 2]
    }
}
