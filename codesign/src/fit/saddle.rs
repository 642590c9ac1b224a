//! Saddle (real eigenvalues of opposite signs): `qhat = a e^{l1 t} + b e^{l2 t}`,
//! `theta = (l1, l2)` with `l1 in [-decay_max, -delta/2]` and `l2 in [delta/2, growth_max]`, so
//! the signs stay opposite and `|l1 - l2| >= delta`. One variant (a saddle is never stable).

use num_complex::Complex64;
use solvers::lsq::combine;

use super::basis::{Grid, exp_series};
use super::family::{Family, Hints, Scales, Template, Variant, rate_candidates};
use super::star::{exp_column, exp_derivative, exp_derivative_rows, exp_position_derivative};

/// The saddle template.
#[derive(Debug, Clone, Copy)]
pub struct Saddle;

impl Template for Saddle {
    fn family(&self) -> Family {
        Family::Saddle
    }
    fn n_nonlinear(&self) -> usize {
        2
    }
    fn n_linear(&self) -> usize {
        2
    }
    fn variants(&self) -> &'static [Variant] {
        &[Variant::Stable]
    }
    fn bounds(&self, s: &Scales, _v: Variant) -> (Vec<f64>, Vec<f64>) {
        let d = 0.5 * s.delta;
        (vec![-s.decay_max, d], vec![-d, s.growth_max.max(d)])
    }
    fn starts(&self, s: &Scales, h: &Hints, _v: Variant) -> Vec<Vec<f64>> {
        let (lo, hi) = self.bounds(s, Variant::Stable);
        let decays = rate_candidates(s, h, Variant::Stable, 5);
        let mut growths = Scales::log_grid(0.5 * s.delta, s.growth_max, 3);
        if let Some(ev) = h.eigenvalues {
            growths.extend(
                ev.iter()
                    .filter(|e| e.im == 0.0 && e.re > 0.0)
                    .map(|e| e.re),
            );
        }
        let mut out = Vec::new();
        for &d in &decays {
            for &g in &growths {
                out.push(vec![(-d).clamp(lo[0], hi[0]), g.clamp(lo[1], hi[1])]);
            }
        }
        out
    }
    fn columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        let m = 2 * grid.len();
        let (p1, p2) = phi.split_at_mut(m);
        exp_column(theta[0], grid, p1);
        exp_column(theta[1], grid, &mut p2[..m]);
    }
    fn derivatives(&self, theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        let m = 2 * grid.len();
        let (p1, p2) = phi.split_at(m);
        let (d00, rest) = dphi.split_at_mut(m);
        let (d01, rest) = rest.split_at_mut(m);
        let (d10, d11) = rest.split_at_mut(m);
        exp_derivative(theta[0], grid, p1, d00);
        exp_derivative(theta[1], grid, p2, d11);
        d01[..m].fill(0.0);
        d10[..m].fill(0.0);
    }
    fn position_columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        let n = grid.len();
        let (p1, p2) = phi.split_at_mut(n);
        exp_series(theta[0], grid, p1);
        exp_series(theta[1], grid, &mut p2[..n]);
    }
    fn position_derivatives(&self, _theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        let n = grid.len();
        let (p1, p2) = phi.split_at(n);
        let (d00, rest) = dphi.split_at_mut(n);
        let (d01, rest) = rest.split_at_mut(n);
        let (d10, d11) = rest.split_at_mut(n);
        exp_position_derivative(grid, p1, d00);
        exp_position_derivative(grid, &p2[..n], &mut d11[..n]);
        d01.fill(0.0);
        d10.fill(0.0);
    }
    fn combined(&self, theta: &[f64], grid: &Grid, phi: &[f64], c: &[f64], u: &mut [f64]) -> bool {
        let n = grid.len();
        let m = 2 * n;
        let cc = [c[0], c[1]];
        let (p1, p2) = phi.split_at(m);
        let (u0, u1) = u.split_at_mut(m);
        for (i, &t) in grid.t.iter().enumerate() {
            let (a, ad) = exp_derivative_rows(theta[0], t, p1[i]);
            let (b, bd) = exp_derivative_rows(theta[1], t, p2[i]);
            u0[i] = combine(cc, [a, 0.0]);
            u0[n + i] = combine(cc, [ad, 0.0]);
            u1[i] = combine(cc, [0.0, b]);
            u1[n + i] = combine(cc, [0.0, bd]);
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
        let n = grid.len();
        let cc = [c[0], c[1]];
        let (p1, p2) = phi.split_at(n);
        let (u0, u1) = u.split_at_mut(n);
        for (i, &t) in grid.t.iter().enumerate() {
            u0[i] = combine(cc, [t * p1[i], 0.0]);
            u1[i] = combine(cc, [0.0, t * p2[i]]);
        }
        true
    }
    fn params(&self, theta: &[f64], c: &[f64]) -> Vec<(&'static str, f64)> {
        vec![("l1", theta[0]), ("l2", theta[1]), ("a", c[0]), ("b", c[1])]
    }
    fn eigenvalues(&self, theta: &[f64]) -> [Complex64; 2] {
        [Complex64::new(theta[0], 0.0), Complex64::new(theta[1], 0.0)]
    }
}
