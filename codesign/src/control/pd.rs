//! [`PdGains`]: PD and PID control of the actuated joints,
//! `u_j = u_ff,j + kp_j e_j + kd_j edot_j (+ ki_j z_j)` with `e = q_ref - q` at the joint input
//! `j` drives and `z_j` the integral of `e_j`. The gains are in input units per position unit
//! (N m/rad for a torque, N/m for a force; for a mechanical plant's input with a coefficient
//! `b` the force is `b u`).
//!
//! The PD part is state feedback on the tracking error: `u = u_ff - K (x - x_ref)` with `K`
//! holding `kp_j` at the joint's position and `kd_j` at its velocity
//! ([`PdGains::gain_matrix`]), so the loop's margins and a regulation run need nothing new.
//!
//! **Anti-windup** (with `ki` and a saturation): clamping, i.e. conditional integration. The
//! integral stops (`dz_j = 0`) while input `j` is saturated and its error would drive it further
//! into the limit (`ki_j e_j` has the sign of the unsaturated `u_j`); it integrates otherwise.
//! This needs no tuning constant, keeps the integral from growing during saturation and lets it
//! unwind as soon as the error changes sign.

use nalgebra::DMatrix;

use super::ControllerError;

/// PD/PID gains per input, with the states of the joint each input drives.
#[derive(Debug, Clone, PartialEq)]
pub struct PdGains {
    /// Proportional gains.
    pub kp: Vec<f64>,
    /// Derivative gains.
    pub kd: Vec<f64>,
    /// Integral gains.
    pub ki: Option<Vec<f64>>,
    /// Per input: the (position, velocity) state of its joint.
    pub joints: Vec<(usize, usize)>,
}

fn check(what: &str, v: &[f64], m: usize) -> Result<(), ControllerError> {
    if v.len() != m {
        return Err(ControllerError::Shape {
            what: format!("controller.{what}"),
            expected: format!("1 or {m} entries (one per input)"),
            got: v.len().to_string(),
        });
    }
    if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
        return Err(ControllerError::Value {
            what: format!("controller.{what}"),
            message: format!("{x} must be finite and >= 0"),
        });
    }
    Ok(())
}

impl PdGains {
    /// Checks the gains (one per input, finite, `>= 0`).
    pub fn new(
        kp: Vec<f64>,
        kd: Vec<f64>,
        ki: Option<Vec<f64>>,
        joints: Vec<(usize, usize)>,
    ) -> Result<Self, ControllerError> {
        let m = joints.len();
        check("kp", &kp, m)?;
        check("kd", &kd, m)?;
        if let Some(k) = &ki {
            check("ki", k, m)?;
        }
        Ok(PdGains { kp, kd, ki, joints })
    }

    /// Number of integrator states (inputs with an integral).
    pub fn integrators(&self) -> usize {
        self.ki.as_ref().map_or(0, Vec::len)
    }

    /// The state-feedback gain of the PD part (`m x nx`).
    pub fn gain_matrix(&self, nx: usize) -> DMatrix<f64> {
        let mut k = DMatrix::zeros(self.joints.len(), nx);
        for (j, &(p, v)) in self.joints.iter().enumerate() {
            k[(j, p)] = self.kp[j];
            k[(j, v)] = self.kd[j];
        }
        k
    }

    /// `u_j += ki_j z_j` and the integral's rate `dz_j` (clamped while saturated; see the
    /// module docs). `u` is the unsaturated command so far; `limits` the saturation if any.
    #[inline]
    pub fn integrate(
        &self,
        x: &[f64],
        x_ref: &[f64],
        z: &[f64],
        limits: Option<&[f64]>,
        u: &mut [f64],
        dz: &mut [f64],
    ) {
        let Some(ki) = &self.ki else {
            return;
        };
        for (j, &(p, _)) in self.joints.iter().enumerate() {
            u[j] += ki[j] * z[j];
            let e = x_ref[p] - x[p];
            let winding = match limits {
                Some(l) => u[j].abs() > l[j] && (ki[j] * e) * u[j] > 0.0,
                None => false,
            };
            dz[j] = if winding { 0.0 } else { e };
        }
    }
}
