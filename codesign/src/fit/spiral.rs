//! Spiral (complex eigenvalues `chi +- i w`, `chi != 0`): `qhat = e^{chi t}(a cos wt + b sin wt)`.
//!
//! `theta = (chi, w)`; the stable variant keeps `chi` in `[-decay_max, 0]`, the unstable one in
//! `[0, growth_max]`, and `w >= w_min` keeps the spiral apart from the improper node (its
//! `w -> 0` limit). With `chi = 0` on the box edge it degenerates into the centre; the decision
//! rule charges it one more parameter for that.

use num_complex::Complex64;
use solvers::lsq::combine;

use super::basis::{Grid, cexp_series};
use super::family::{Family, Hints, Scales, Template, Variant, rate_box, signed};

/// The spiral template.
#[derive(Debug, Clone, Copy)]
pub struct Spiral;

/// Fills the oscillation columns `e^{chi t} cos wt`, `e^{chi t} sin wt` and their time
/// derivatives.
pub(crate) fn oscillation_columns(chi: f64, w: f64, grid: &Grid, phi: &mut [f64]) {
    let n = grid.len();
    let m = 2 * n;
    let (p1, p2) = phi.split_at_mut(m);
    cexp_series(chi, w, grid, &mut p1[..n], &mut p2[..n]);
    for i in 0..n {
        let (a, b) = (p1[i], p2[i]);
        p1[n + i] = chi * a - w * b;
        p2[n + i] = chi * b + w * a;
    }
}

/// Fills the derivative columns of the oscillation columns `phi` with respect to `chi` (when
/// `with_chi`, first) and `w`.
pub(crate) fn oscillation_derivatives(with_chi: bool, grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
    let n = grid.len();
    let m = 2 * n;
    let (p1, p2) = phi.split_at(m);
    let (dchi, dw) = if with_chi {
        dphi.split_at_mut(2 * m)
    } else {
        dphi.split_at_mut(0)
    };
    let (dw1, dw2) = dw.split_at_mut(m);
    for (i, &t) in grid.t.iter().enumerate() {
        let (a, b, ad, bd) = (p1[i], p2[i], p1[n + i], p2[n + i]);
        // d/dw of (a, b) is t (-b, a); of (ad, bd) it is (-b - t bd, a + t ad).
        dw1[i] = -t * b;
        dw1[n + i] = -b - t * bd;
        dw2[i] = t * a;
        dw2[n + i] = a + t * ad;
    }
    if with_chi {
        let (dc1, dc2) = dchi.split_at_mut(m);
        for (i, &t) in grid.t.iter().enumerate() {
            let (a, b, ad, bd) = (p1[i], p2[i], p1[n + i], p2[n + i]);
            // d/dchi of (a, b) is t (a, b); of (ad, bd) it is (a + t ad, b + t bd).
            dc1[i] = t * a;
            dc1[n + i] = a + t * ad;
            dc2[i] = t * b;
            dc2[n + i] = b + t * bd;
        }
    }
}

/// [`oscillation_derivatives`] combined with the amplitudes `c` ([`combine`]): the rows of
/// `u_chi` (when `with_chi`, first) and `u_w`.
pub(crate) fn oscillation_combined(
    with_chi: bool,
    grid: &Grid,
    phi: &[f64],
    c: &[f64],
    u: &mut [f64],
) {
    let n = grid.len();
    let m = 2 * n;
    let (p1, p2) = phi.split_at(m);
    let cc = [c[0], c[1]];
    let (uchi, uw) = if with_chi {
        u.split_at_mut(m)
    } else {
        u.split_at_mut(0)
    };
    for (i, &t) in grid.t.iter().enumerate() {
        let (a, b, ad, bd) = (p1[i], p2[i], p1[n + i], p2[n + i]);
        uw[i] = combine(cc, [-t * b, t * a]);
        uw[n + i] = combine(cc, [-b - t * bd, a + t * ad]);
    }
    if with_chi {
        for (i, &t) in grid.t.iter().enumerate() {
            let (a, b, ad, bd) = (p1[i], p2[i], p1[n + i], p2[n + i]);
            uchi[i] = combine(cc, [t * a, t * b]);
            uchi[n + i] = combine(cc, [a + t * ad, b + t * bd]);
        }
    }
}

/// The position rows of [`oscillation_combined`], given the position columns `phi`.
pub(crate) fn oscillation_position_combined(
    with_chi: bool,
    grid: &Grid,
    phi: &[f64],
    c: &[f64],
    u: &mut [f64],
) {
    let n = grid.len();
    let (p1, p2) = phi.split_at(n);
    let cc = [c[0], c[1]];
    let (uchi, uw) = if with_chi {
        u.split_at_mut(n)
    } else {
        u.split_at_mut(0)
    };
    for (i, &t) in grid.t.iter().enumerate() {
        uw[i] = combine(cc, [-t * p2[i], t * p1[i]]);
    }
    if with_chi {
        for (i, &t) in grid.t.iter().enumerate() {
            uchi[i] = combine(cc, [t * p1[i], t * p2[i]]);
        }
    }
}

/// The position rows of [`oscillation_columns`]: `e^{chi t} cos wt`, `e^{chi t} sin wt`.
pub(crate) fn oscillation_position_columns(chi: f64, w: f64, grid: &Grid, phi: &mut [f64]) {
    let n = grid.len();
    let (p1, p2) = phi.split_at_mut(n);
    cexp_series(chi, w, grid, p1, &mut p2[..n]);
}

/// The position rows of [`oscillation_derivatives`], given the position columns `phi`.
pub(crate) fn oscillation_position_derivatives(
    with_chi: bool,
    grid: &Grid,
    phi: &[f64],
    dphi: &mut [f64],
) {
    let n = grid.len();
    let (p1, p2) = phi.split_at(n);
    let (dchi, dw) = if with_chi {
        dphi.split_at_mut(2 * n)
    } else {
        dphi.split_at_mut(0)
    };
    let (dw1, dw2) = dw.split_at_mut(n);
    for (i, &t) in grid.t.iter().enumerate() {
        dw1[i] = -t * p2[i];
        dw2[i] = t * p1[i];
    }
    if with_chi {
        let (dc1, dc2) = dchi.split_at_mut(n);
        for (i, &t) in grid.t.iter().enumerate() {
            dc1[i] = t * p1[i];
            dc2[i] = t * p2[i];
        }
    }
}

/// Candidate frequencies: a log grid over `[w_min, w_hi]` plus the hints.
pub(crate) fn frequency_candidates(s: &Scales, h: &Hints, n: usize) -> Vec<f64> {
    let guess = h.w_crossings.unwrap_or(4.0 * s.w_min);
    let hi = s.w_max.min((3.0 * guess).max(40.0 * s.w_min));
    let mut ws = Scales::log_grid(s.w_min, hi, n);
    if let Some(w) = h.w_crossings {
        ws.push(w.clamp(s.w_min, s.w_max));
    }
    if let Some(ev) = h.eigenvalues {
        let w = ev[0].im.abs();
        if w > 0.0 && w.is_finite() {
            ws.push(w.clamp(s.w_min, s.w_max));
        }
    }
    ws
}

impl Template for Spiral {
    fn family(&self) -> Family {
        Family::Spiral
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
        (vec![lo, s.w_min], vec![hi, s.w_max])
    }
    fn starts(&self, s: &Scales, h: &Hints, v: Variant) -> Vec<Vec<f64>> {
        let ws = frequency_candidates(s, h, 6);
        let mut rates: Vec<f64> = [0.05, 1.0, 5.0].iter().map(|r| r / s.span).collect();
        if let Some(ev) = h.eigenvalues
            && ev[0].im != 0.0
            && ev[0].re != 0.0
            && (ev[0].re < 0.0) == (v == Variant::Stable)
        {
            rates.push(ev[0].re.abs());
        }
        let (lo, hi) = rate_box(s, v);
        let mut out = Vec::new();
        for &w in &ws {
            for &r in &rates {
                out.push(vec![signed(v, r).clamp(lo, hi), w]);
            }
        }
        out
    }
    fn columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        oscillation_columns(theta[0], theta[1], grid, phi);
    }
    fn derivatives(&self, _theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        oscillation_derivatives(true, grid, phi, dphi);
    }
    fn position_columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        oscillation_position_columns(theta[0], theta[1], grid, phi);
    }
    fn position_derivatives(&self, _theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        oscillation_position_derivatives(true, grid, phi, dphi);
    }
    fn combined(&self, _theta: &[f64], grid: &Grid, phi: &[f64], c: &[f64], u: &mut [f64]) -> bool {
        oscillation_combined(true, grid, phi, c, u);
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
        oscillation_position_combined(true, grid, phi, c, u);
        true
    }
    fn params(&self, theta: &[f64], c: &[f64]) -> Vec<(&'static str, f64)> {
        vec![("chi", theta[0]), ("w", theta[1]), ("a", c[0]), ("b", c[1])]
    }
    fn eigenvalues(&self, theta: &[f64]) -> [Complex64; 2] {
        [
            Complex64::new(theta[0], theta[1]),
            Complex64::new(theta[0], -theta[1]),
        ]
    }
}
