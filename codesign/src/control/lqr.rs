//! LQR design from a plant's linearisation: continuous (CARE) or, for a sampled-data
//! controller, discrete (DARE on the zero-order-hold discretisation).

use nalgebra::DMatrix;
use num_complex::Complex64;
use solvers::riccati::{RiccatiSettings, care, dare};

use super::ControllerError;

/// Inputs of an LQR design.
#[derive(Debug, Clone)]
pub struct LqrSpec {
    /// State weight `Q` (symmetric, `>= 0`).
    pub q: DMatrix<f64>,
    /// Input weight `R` (symmetric, `> 0`).
    pub r: DMatrix<f64>,
    /// Design on the discretised plant with this sample period (DARE) instead of CARE.
    pub discrete_period: Option<f64>,
}

/// Which algebraic Riccati equation an LQR design solved (JSON `"care"` or `"dare"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RiccatiEquation {
    /// The continuous-time equation (continuous feedback).
    Care,
    /// The discrete-time equation of the zero-order-hold discretisation (sampled feedback).
    Dare,
}

impl RiccatiEquation {
    /// The lower-case name (`care`, `dare`), as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            RiccatiEquation::Care => "care",
            RiccatiEquation::Dare => "dare",
        }
    }
}

impl std::fmt::Display for RiccatiEquation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The result of an LQR design, kept for reports.
#[derive(Debug, Clone)]
pub struct LqrDesign {
    /// Gain `K`.
    pub k: DMatrix<f64>,
    /// Riccati solution `X`.
    pub x: DMatrix<f64>,
    /// Closed-loop eigenvalues (continuous `A - BK`, or discrete `Ad - Bd K`).
    pub closed_loop_eigenvalues: Vec<Complex64>,
    /// Relative residual of the Riccati equation.
    pub residual_rel: f64,
    /// Whether the solver flagged the problem as ill-conditioned.
    pub ill_conditioned: bool,
    /// The Riccati equation solved.
    pub equation: RiccatiEquation,
    /// The weights and sampling the design used (for co-design re-designs).
    pub spec: LqrSpec,
}

/// Designs an LQR gain for `(A, B)`.
#[allow(non_snake_case)]
pub fn design_lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    spec: &LqrSpec,
) -> Result<LqrDesign, ControllerError> {
    let settings = RiccatiSettings::default();
    let wrap = |source| ControllerError::Riccati {
        what: "controller".into(),
        source,
    };
    let (s, equation) = match spec.discrete_period {
        None => (
            care(a, b, &spec.q, &spec.r, &settings).map_err(wrap)?,
            RiccatiEquation::Care,
        ),
        Some(h) => {
            let (ad, bd) = solvers::ode::zoh(a, b, h).map_err(|e| ControllerError::Value {
                what: "controller.sample_rate".into(),
                message: e.to_string(),
            })?;
            (
                dare(&ad, &bd, &spec.q, &spec.r, &settings).map_err(wrap)?,
                RiccatiEquation::Dare,
            )
        }
    };
    Ok(LqrDesign {
        ill_conditioned: s.info.ill_conditioned,
        k: s.k,
        x: s.x,
        closed_loop_eigenvalues: s.closed_loop_eigenvalues,
        residual_rel: s.residual_rel,
        equation,
        spec: spec.clone(),
    })
}
