//! Improper node (repeated real eigenvalue `l`, one eigenvector): `qhat = (a + b t) e^{l t}`,
//! `theta = (l)`, `l <= 0` (stable) or `l >= 0` (unstable).

use num_complex::Complex64;
use solvers::lsq::combine;

use super::basis::{Grid, exp_series};
use super::family::{Family, Hints, Scales, Template, Variant, rate_box};
use super::star::rate_starts;

/// The improper-node template.
#[derive(Debug, Clone, Copy)]
pub struct Improper;

impl Template for Improper {
    fn family(&self) -> Family {
        Family::Improper
    }
    fn n_nonlinear(&self) -> usize {
        1
    }
    fn n_linear(&self) -> usize {
        2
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
        let l = theta[0];
        let n = grid.len();
        let m = 2 * n;
        let (p1, p2) = phi.split_at_mut(m);
        exp_series(l, grid, &mut p1[..n]);
        for (i, &t) in grid.t.iter().enumerate() {
            let e = p1[i];
            p1[n + i] = l * e;
            p2[i] = t * e;
            p2[n + i] = (1.0 + l * t) * e;
        }
    }
    fn derivatives(&self, theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        let l = theta[0];
        let n = grid.len();
        let m = 2 * n;
        let (d1, d2) = dphi.split_at_mut(m);
        for (i, &t) in grid.t.iter().enumerate() {
            let e = phi[i];
            d1[i] = t * e;
            d1[n + i] = (1.0 + l * t) * e;
            d2[i] = t * t * e;
            d2[n + i] = (2.0 * t + l * t * t) * e;
        }
    }
    fn position_columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        let n = grid.len();
        let (p1, p2) = phi.split_at_mut(n);
        exp_series(theta[0], grid, p1);
        for ((b, &e), &t) in p2[..n].iter_mut().zip(&*p1).zip(&grid.t) {
            *b = t * e;
        }
    }
    fn position_derivatives(&self, _theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        let n = grid.len();
        let (d1, d2) = dphi.split_at_mut(n);
        for (i, &t) in grid.t.iter().enumerate() {
            let e = phi[i];
            d1[i] = t * e;
            d2[i] = t * t * e;
        }
    }
    fn combined(&self, theta: &[f64], grid: &Grid, phi: &[f64], c: &[f64], u: &mut [f64]) -> bool {
        let (l, n, cc) = (theta[0], grid.len(), [c[0], c[1]]);
        for (i, &t) in grid.t.iter().enumerate() {
            let e = phi[i];
            u[i] = combine(cc, [t * e, t * t * e]);
            u[n + i] = combine(cc, [(1.0 + l * t) * e, (2.0 * t + l * t * t) * e]);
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
        let cc = [c[0], c[1]];
        for (i, &t) in grid.t.iter().enumerate() {
            let e = phi[i];
            u[i] = combine(cc, [t * e, t * t * e]);
        }
        true
    }
    fn params(&self, theta: &[f64], c: &[f64]) -> Vec<(&'static str, f64)> {
        vec![("l", theta[0]), ("a", c[0]), ("b", c[1])]
    }
    fn eigenvalues(&self, theta: &[f64]) -> [Complex64; 2] {
        [Complex64::new(theta[0], 0.0); 2]
    }
}
