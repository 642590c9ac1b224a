//! Node (distinct real eigenvalues of one sign): `qhat = a e^{l1 t} + b e^{l2 t}`, `l1 > l2`.
//!
//! Parametrised so that the box keeps the class: stable `theta = (l1, g)` with `l2 = l1 - g`,
//! `l1 in [-decay_max, 0]`; unstable `theta = (l2, g)` with `l1 = l2 + g`, `l2 in
//! [0, growth_max]`; in both `g >= delta`, which keeps the node apart from the improper node
//! (its `l1 -> l2` limit).

use num_complex::Complex64;
use solvers::lsq::combine;

use super::basis::{Grid, exp_series};
use super::family::{Family, Hints, Scales, Template, Variant, rate_box, rate_candidates, signed};
use super::star::{exp_column, exp_derivative, exp_derivative_rows, exp_position_derivative};

/// The node template.
#[derive(Debug, Clone, Copy)]
pub struct Node;

/// `(l1, l2)` from `theta` for a variant (`l1 > l2`).
fn rates(theta: &[f64], v: Variant) -> (f64, f64) {
    match v {
        Variant::Stable => (theta[0], theta[0] - theta[1]),
        Variant::Unstable => (theta[0] + theta[1], theta[0]),
    }
}

/// The variant a `theta` belongs to (stable when the anchor rate is negative or zero and the
/// other rate lies below it).
fn variant_of(theta: &[f64]) -> Variant {
    if theta[0] <= 0.0 {
        Variant::Stable
    } else {
        Variant::Unstable
    }
}

impl Template for Node {
    fn family(&self) -> Family {
        Family::Node
    }
    fn n_nonlinear(&self) -> usize {
        2
    }
    fn n_linear(&self) -> usize {
        2
    }
    fn variants(&self) -> &'static [Variant] {
        &[Variant::Stable, Variant::Unstable]
    }
    fn bounds(&self, s: &Scales, v: Variant) -> (Vec<f64>, Vec<f64>) {
        let (lo, hi) = rate_box(s, v);
        let gmax = match v {
            Variant::Stable => s.decay_max,
            Variant::Unstable => s.growth_max,
        };
        // The unstable anchor must stay strictly positive so the variant can be told from theta.
        let lo = if v == Variant::Unstable {
            lo.max(f64::MIN_POSITIVE)
        } else {
            lo
        };
        (vec![lo, s.delta], vec![hi, gmax.max(s.delta)])
    }
    fn starts(&self, s: &Scales, h: &Hints, v: Variant) -> Vec<Vec<f64>> {
        let (lo, hi) = self.bounds(s, v);
        let mut out = Vec::new();
        for r in rate_candidates(s, h, v, 6) {
            for ratio in [0.0, 1.0, 4.0] {
                let g = (ratio * r).max(s.delta);
                out.push(vec![
                    signed(v, r).clamp(lo[0], hi[0]),
                    g.clamp(lo[1], hi[1]),
                ]);
            }
        }
        if let Some(ev) = h.eigenvalues
            && ev[0].im == 0.0
            && ev[1].im == 0.0
        {
            let (a, b) = (ev[0].re.max(ev[1].re), ev[0].re.min(ev[1].re));
            let anchor = if v == Variant::Stable { a } else { b };
            let g = (a - b).max(s.delta);
            out.push(vec![anchor.clamp(lo[0], hi[0]), g.clamp(lo[1], hi[1])]);
        }
        out
    }
    fn columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        let (l1, l2) = rates(theta, variant_of(theta));
        let m = 2 * grid.len();
        let (p1, p2) = phi.split_at_mut(m);
        exp_column(l1, grid, p1);
        exp_column(l2, grid, &mut p2[..m]);
    }
    fn derivatives(&self, theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        let v = variant_of(theta);
        let (l1, l2) = rates(theta, v);
        let m = 2 * grid.len();
        let (p1, p2) = phi.split_at(m);
        // dphi columns: (j=0, l=0), (j=0, l=1), (j=1, l=0), (j=1, l=1).
        let (d00, rest) = dphi.split_at_mut(m);
        let (d01, rest) = rest.split_at_mut(m);
        let (d10, d11) = rest.split_at_mut(m);
        exp_derivative(l1, grid, p1, d00);
        exp_derivative(l2, grid, p2, d01);
        // Both rates move with theta[0]; the gap moves l2 down (stable) or l1 up (unstable).
        match v {
            Variant::Stable => {
                d10.fill(0.0);
                for (a, b) in d11[..m].iter_mut().zip(&d01[..m]) {
                    *a = -b;
                }
            }
            Variant::Unstable => {
                d10[..m].copy_from_slice(&d00[..m]);
                d11[..m].fill(0.0);
            }
        }
    }
    fn position_columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        let (l1, l2) = rates(theta, variant_of(theta));
        let n = grid.len();
        let (p1, p2) = phi.split_at_mut(n);
        exp_series(l1, grid, p1);
        exp_series(l2, grid, &mut p2[..n]);
    }
    fn position_derivatives(&self, theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        let n = grid.len();
        let (p1, p2) = phi.split_at(n);
        let (d00, rest) = dphi.split_at_mut(n);
        let (d01, rest) = rest.split_at_mut(n);
        let (d10, d11) = rest.split_at_mut(n);
        exp_position_derivative(grid, p1, d00);
        exp_position_derivative(grid, &p2[..n], d01);
        match variant_of(theta) {
            Variant::Stable => {
                d10.fill(0.0);
                for (a, b) in d11[..n].iter_mut().zip(&d01[..n]) {
                    *a = -b;
                }
            }
            Variant::Unstable => {
                d10.copy_from_slice(d00);
                d11[..n].fill(0.0);
            }
        }
    }
    fn combined(&self, theta: &[f64], grid: &Grid, phi: &[f64], c: &[f64], u: &mut [f64]) -> bool {
        let v = variant_of(theta);
        let (l1, l2) = rates(theta, v);
        let n = grid.len();
        let m = 2 * n;
        let cc = [c[0], c[1]];
        let (p1, p2) = phi.split_at(m);
        let (u0, u1) = u.split_at_mut(m);
        for (i, &t) in grid.t.iter().enumerate() {
            let (a, ad) = exp_derivative_rows(l1, t, p1[i]);
            let (b, bd) = exp_derivative_rows(l2, t, p2[i]);
            u0[i] = combine(cc, [a, b]);
            u0[n + i] = combine(cc, [ad, bd]);
            // The derivative columns of theta[1] (see `derivatives`).
            let (x, xd) = match v {
                Variant::Stable => ([0.0, -b], [0.0, -bd]),
                Variant::Unstable => ([a, 0.0], [ad, 0.0]),
            };
            u1[i] = combine(cc, x);
            u1[n + i] = combine(cc, xd);
        }
        true
    }
    fn position_combined(
        &self,
        theta: &[f64],
        grid: &Grid,
        phi: &[f64],
        c: &[f64],
        u: &mut [f64],
    ) -> bool {
        let v = variant_of(theta);
        let n = grid.len();
        let cc = [c[0], c[1]];
        let (p1, p2) = phi.split_at(n);
        let (u0, u1) = u.split_at_mut(n);
        for (i, &t) in grid.t.iter().enumerate() {
            let (a, b) = (t * p1[i], t * p2[i]);
            u0[i] = combine(cc, [a, b]);
            u1[i] = match v {
                Variant::Stable => combine(cc, [0.0, -b]),
                Variant::Unstable => combine(cc, [a, 0.0]),
            };
        }
        true
    }
    fn params(&self, theta: &[f64], c: &[f64]) -> Vec<(&'static str, f64)> {
        let (l1, l2) = rates(theta, variant_of(theta));
        vec![("l1", l1), ("l2", l2), ("a", c[0]), ("b", c[1])]
    }
    fn eigenvalues(&self, theta: &[f64]) -> [Complex64; 2] {
        let (l1, l2) = rates(theta, variant_of(theta));
        [Complex64::new(l1, 0.0), Complex64::new(l2, 0.0)]
    }
}
