//! The stability of a closed loop `x' = A x + B u`, `u = -K x`: continuous feedback, or
//! sampled-data feedback with period `h` and a zero-order hold, whose loop is
//! `x_{k+1} = (Ad - Bd K) x_k` on the exact discretisation `(Ad, Bd)` of `(A, B)`.
//!
//! One definition serves the study's stability checks, boundaries and margins: the spectral
//! abscissa of `A - B K`, or for a sampled loop its continuous equivalent
//! `ln(max |eig(Ad - Bd K)|) / h` (negative exactly when the sampled loop is stable).

use nalgebra::DMatrix;
use num_complex::Complex64;
use solvers::eigen::EigenError;
use solvers::ode::OdeError;

/// A sampled loop: the discretised plant and its closed-loop matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledLoop {
    /// `Ad = e^{A h}`.
    pub ad: DMatrix<f64>,
    /// `Bd = int_0^h e^{A s} ds B`.
    pub bd: DMatrix<f64>,
    /// `Phi = Ad - Bd K`.
    pub phi: DMatrix<f64>,
    /// The sample period `h` (s).
    pub period: f64,
}

/// A closed loop's stability.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopStability {
    /// The spectral abscissa (continuous-equivalent for a sampled loop).
    pub spectral_abscissa: f64,
    /// The sampled loop, for sampled-data feedback.
    pub sampled: Option<SampledLoop>,
    /// The eigenvalues of the closed-loop matrix (`A - B K`, or `Phi` for a sampled loop),
    /// computed once here and shared with the margins ([`super::margins::margins_given`]).
    pub eigenvalues: Result<Vec<Complex64>, EigenError>,
}

/// The stability of `(A, B)` under `u = -K x`, continuous (`period = None`) or sampled with a
/// zero-order hold; an error where the discretisation fails.
pub fn loop_stability(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    period: Option<f64>,
) -> Result<LoopStability, OdeError> {
    let Some(h) = period else {
        let eigenvalues = solvers::eigen::eigenvalues(&(a - b * k));
        // as `solvers::eigen::spectral_abscissa`, `+inf` where the eigenvalues fail
        let sa = eigenvalues.as_ref().map_or(f64::INFINITY, |ev| {
            ev.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max)
        });
        return Ok(LoopStability {
            spectral_abscissa: sa,
            sampled: None,
            eigenvalues,
        });
    };
    let (ad, bd) = solvers::ode::zoh(a, b, h)?;
    let phi = &ad - &bd * k;
    let eigenvalues = solvers::eigen::eigenvalues(&phi);
    // as `solvers::eigen::spectral_radius`, `+inf` where the eigenvalues fail
    let rho = eigenvalues.as_ref().map_or(f64::INFINITY, |ev| {
        ev.iter().map(|e| e.norm()).fold(0.0, f64::max)
    });
    Ok(LoopStability {
        spectral_abscissa: rho.ln() / h,
        eigenvalues,
        sampled: Some(SampledLoop {
            ad,
            bd,
            phi,
            period: h,
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn continuous_and_sampled_abscissae_of_a_scalar_loop() {
        // x' = a x + u, u = -k x: continuous pole a - k; sampled pole
        // e^{a h} - (e^{a h} - 1) k / a, and the abscissa is ln|pole| / h
        let (a, k, h) = (0.5, 2.0, 0.1);
        let m = |v: f64| DMatrix::from_element(1, 1, v);
        let c = loop_stability(&m(a), &m(1.0), &m(k), None).unwrap();
        assert!((c.spectral_abscissa - (a - k)).abs() < 1e-14);
        assert!(c.sampled.is_none());
        let s = loop_stability(&m(a), &m(1.0), &m(k), Some(h)).unwrap();
        let pole = (a * h).exp() - ((a * h).exp() - 1.0) * k / a;
        assert!((s.spectral_abscissa - pole.abs().ln() / h).abs() < 1e-12);
        let sl = s.sampled.unwrap();
        assert!((sl.phi[(0, 0)] - pole).abs() < 1e-14 && sl.period == h);
        // a slow sample rate destabilises what continuous feedback stabilises
        let slow = loop_stability(&m(a), &m(1.0), &m(k), Some(1.5)).unwrap();
        assert!(slow.spectral_abscissa > 0.0);
    }
}
