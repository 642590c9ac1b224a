//! Centre (imaginary eigenvalues `+- i w`): `qhat = a cos wt + b sin wt`, `theta = (w)`,
//! `w >= w_min`. It has one variant (marginally stable).

use num_complex::Complex64;

use super::basis::Grid;
use super::family::{Family, Hints, Scales, Template, Variant};
use super::spiral::{
    frequency_candidates, oscillation_columns, oscillation_combined, oscillation_derivatives,
    oscillation_position_columns, oscillation_position_combined, oscillation_position_derivatives,
};

/// The centre template.
#[derive(Debug, Clone, Copy)]
pub struct Centre;

impl Template for Centre {
    fn family(&self) -> Family {
        Family::Centre
    }
    fn n_nonlinear(&self) -> usize {
        1
    }
    fn n_linear(&self) -> usize {
        2
    }
    fn variants(&self) -> &'static [Variant] {
        &[Variant::Stable]
    }
    fn bounds(&self, s: &Scales, _v: Variant) -> (Vec<f64>, Vec<f64>) {
        (vec![s.w_min], vec![s.w_max])
    }
    fn starts(&self, s: &Scales, h: &Hints, _v: Variant) -> Vec<Vec<f64>> {
        frequency_candidates(s, h, 12)
            .into_iter()
            .map(|w| vec![w])
            .collect()
    }
    fn columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        oscillation_columns(0.0, theta[0], grid, phi);
    }
    fn derivatives(&self, _theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        oscillation_derivatives(false, grid, phi, dphi);
    }
    fn position_columns(&self, theta: &[f64], grid: &Grid, phi: &mut [f64]) {
        oscillation_position_columns(0.0, theta[0], grid, phi);
    }
    fn position_derivatives(&self, _theta: &[f64], grid: &Grid, phi: &[f64], dphi: &mut [f64]) {
        oscillation_position_derivatives(false, grid, phi, dphi);
    }
    fn combined(&self, _theta: &[f64], grid: &Grid, phi: &[f64], c: &[f64], u: &mut [f64]) -> bool {
        oscillation_combined(false, grid, phi, c, u);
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
        oscillation_position_combined(false, grid, phi, c, u);
        true
    }
    fn params(&self, theta: &[f64], c: &[f64]) -> Vec<(&'static str, f64)> {
        vec![("w", theta[0]), ("a", c[0]), ("b", c[1])]
    }
    fn eigenvalues(&self, theta: &[f64]) -> [Complex64; 2] {
        [
            Complex64::new(0.0, theta[0]),
            Complex64::new(0.0, -theta[0]),
        ]
    }
}
