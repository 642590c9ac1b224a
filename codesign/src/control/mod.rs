//! Controllers: state feedback `u = u* - K (x_meas - x*)`, designed once and then held fixed
//! while a physical parameter of the plant changes (the paper's setting), with optional
//! saturation and sample rate (zero-order hold).
//!
//! Along a task a controller applies its [`ControlLaw`] ([`law`]): LQR or given gains with a
//! [`Feedforward`] ([`feedforward`]), PD/PID on the actuated joints ([`pd`]) or computed torque
//! ([`computed_torque`]), the last two and the feed-forward through the nominal plant's inverse
//! dynamics ([`dynamics`]). `K` is always the law's linear state feedback at the operating point
//! (for PD its gains, for computed torque its linear equivalent), which margins and regulation
//! runs use.

pub mod computed_torque;
pub mod dynamics;
pub mod feedforward;
pub mod law;
mod lqr;
pub mod margins;
pub mod pd;
mod stability;

pub use computed_torque::ComputedTorque;
pub use dynamics::{LawScratch, NominalDynamics};
pub use feedforward::Feedforward;
pub use law::{ControlLaw, FeedforwardLaw};
pub use lqr::{LqrDesign, LqrSpec, RiccatiEquation, design_lqr};
pub use margins::{MarginValue, Margins};
pub use pd::PdGains;
pub use stability::{LoopStability, SampledLoop, loop_stability};

use nalgebra::DMatrix;
use num_complex::Complex64;

/// A state-feedback controller.
#[derive(Debug, Clone)]
pub struct Controller {
    /// Gain `K` (`m x n`).
    pub k: DMatrix<f64>,
    /// Row-major copy of `K` for the hot loop.
    k_rm: Vec<f64>,
    /// Reference state `x*`.
    pub x_ref: Vec<f64>,
    /// Feed-forward input `u*`.
    pub u_ref: Vec<f64>,
    /// Symmetric input limits `|u_j| <= limit_j`, if any.
    pub saturation: Option<Vec<f64>>,
    /// Sample period (s) of a sampled-data implementation with zero-order hold; `None` means
    /// continuous-time feedback.
    pub sample_period: Option<f64>,
    /// How the gain came about (for reports).
    pub origin: ControllerOrigin,
    /// What it computes along a task ([`Controller::track`]).
    law: ControlLaw,
}

/// Where the gain came from.
#[derive(Debug, Clone)]
pub enum ControllerOrigin {
    /// LQR design, with the Riccati solution.
    Lqr(Box<LqrDesign>),
    /// Gains given by the user.
    Given,
}

/// Errors building a controller.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// A matrix or vector has the wrong size.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// Which key.
        what: String,
        /// Expected size.
        expected: String,
        /// Actual size.
        got: String,
    },
    /// A value is out of range.
    #[error("{what}: {message}")]
    Value {
        /// Which key.
        what: String,
        /// What is wrong.
        message: String,
    },
    /// The Riccati equation failed (R not positive definite, unstabilisable pair, ...).
    #[error("{what}: {source}")]
    Riccati {
        /// Which controller.
        what: String,
        /// The solver's error.
        #[source]
        source: solvers::riccati::RiccatiError,
    },
}

impl Controller {
    /// A controller from a gain matrix.
    pub fn new(
        k: DMatrix<f64>,
        x_ref: Vec<f64>,
        u_ref: Vec<f64>,
        saturation: Option<Vec<f64>>,
        sample_period: Option<f64>,
        origin: ControllerOrigin,
    ) -> Result<Self, ControllerError> {
        let (m, n) = k.shape();
        if x_ref.len() != n {
            return Err(ControllerError::Shape {
                what: "controller.reference".into(),
                expected: format!("{n} entries"),
                got: format!("{}", x_ref.len()),
            });
        }
        if u_ref.len() != m {
            return Err(ControllerError::Shape {
                what: "controller.feedforward".into(),
                expected: format!("{m} entries"),
                got: format!("{}", u_ref.len()),
            });
        }
        if k.iter().any(|v| !v.is_finite()) {
            return Err(ControllerError::Value {
                what: "controller.k".into(),
                message: "contains a non-finite value".into(),
            });
        }
        if let Some(s) = &saturation {
            if s.len() != m {
                return Err(ControllerError::Shape {
                    what: "controller.saturation".into(),
                    expected: format!("1 or {m} entries"),
                    got: format!("{}", s.len()),
                });
            }
            if s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(ControllerError::Value {
                    what: "controller.saturation".into(),
                    message: "limits must be finite and > 0".into(),
                });
            }
        }
        if let Some(h) = sample_period
            && !(h.is_finite() && h > 0.0)
        {
            return Err(ControllerError::Value {
                what: "controller.sample_rate".into(),
                message: "must be finite and > 0".into(),
            });
        }
        let mut k_rm = Vec::with_capacity(m * n);
        for i in 0..m {
            for j in 0..n {
                k_rm.push(k[(i, j)]);
            }
        }
        Ok(Controller {
            k,
            k_rm,
            x_ref,
            u_ref,
            saturation,
            sample_period,
            origin,
            law: ControlLaw::StateFeedback { feedforward: None },
        })
    }

    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.k.nrows()
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.k.ncols()
    }

    /// `u = sat(u* - K (x - x*))`, on slices, no allocation.
    #[inline]
    pub fn control(&self, x: &[f64], u: &mut [f64]) {
        let n = self.nx();
        for (i, ui) in u.iter_mut().enumerate() {
            let row = &self.k_rm[i * n..(i + 1) * n];
            let mut s = 0.0;
            for j in 0..n {
                s += row[j] * (x[j] - self.x_ref[j]);
            }
            let mut v = self.u_ref[i] - s;
            if let Some(lim) = &self.saturation {
                v = v.clamp(-lim[i], lim[i]);
            }
            *ui = v;
        }
    }

    /// Whether the feedback is linear (no saturation).
    pub fn is_linear(&self) -> bool {
        self.saturation.is_none()
    }

    /// Eigenvalues of the continuous closed loop `A - B K`, sorted by real part, then imaginary.
    pub fn closed_loop_eigenvalues(&self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> Vec<Complex64> {
        let acl = a - b * &self.k;
        sorted_eigenvalues(&acl)
    }
}

/// Eigenvalues of a real square matrix, sorted by (real, imaginary) part.
pub fn sorted_eigenvalues(m: &DMatrix<f64>) -> Vec<Complex64> {
    let mut ev: Vec<Complex64> = m.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    ev
}

/// Largest real part of the eigenvalues (the spectral abscissa); `< 0` means stable.
pub fn spectral_abscissa(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max)
}
