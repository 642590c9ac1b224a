//! Fixed-step classic Runge-Kutta 4 with a reusable workspace.
//!
//! Meant for sampled-data control loops: the controller holds its input constant between
//! samples, so the caller advances the plant one sample at a time with
//! [`Rk4::step_inplace`] (or [`Rk4::integrate`] with `substeps` RK4 steps per sample interval),
//! updating the held input between calls. The global error is `O(h^4)`.

use super::dopri5::check_inputs;
use super::{OdeError, OdeOutcome, OdeStats, OdeStatus, OdeSystem};

/// Classic RK4 (Kutta 1901): workspace for one system dimension.
#[derive(Debug, Clone)]
pub struct Rk4 {
    dim: usize,
    x: Vec<f64>,
    y: Vec<f64>,
    k: [Vec<f64>; 4],
}

impl Rk4 {
    /// Allocates the workspace for systems of dimension `dim`.
    pub fn new(dim: usize) -> Result<Self, OdeError> {
        if dim == 0 {
            return Err(OdeError::ZeroDimension);
        }
        let v = || vec![0.0; dim];
        Ok(Self {
            dim,
            x: v(),
            y: v(),
            k: [v(), v(), v(), v()],
        })
    }

    /// The system dimension this workspace was built for.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The state at the end of the last [`integrate`](Self::integrate) run.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// One RK4 step of size `h` from `(t, x)`, overwriting `x` with the state at `t + h`.
    pub fn step_inplace<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
    ) -> Result<(), OdeError> {
        let n = self.dim;
        if sys.dim() != n {
            return Err(OdeError::DimensionMismatch {
                what: "system dimension",
                expected: n,
                got: sys.dim(),
            });
        }
        if x.len() != n {
            return Err(OdeError::DimensionMismatch {
                what: "x",
                expected: n,
                got: x.len(),
            });
        }
        step(sys, t, x, h, &mut self.y, &mut self.k);
        Ok(())
    }

    /// Integrates from `(t0, x0)` through the sorted output times `t_out` (all `>= t0`), taking
    /// `substeps` equal RK4 steps across each interval between consecutive output times (and
    /// from `t0` to `t_out[0]`). Row `i` of the row-major `out` (`t_out.len() x dim`) receives
    /// the state at `t_out[i]`. The run stops with [`OdeStatus::NonFinite`] at the last finite
    /// output time if the state stops being finite.
    pub fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &[f64],
        t_out: &[f64],
        substeps: usize,
        out: &mut [f64],
    ) -> Result<OdeOutcome, OdeError> {
        let n = self.dim;
        check_inputs(n, sys.dim(), t0, x0, t_out, out, &[])?;
        if substeps == 0 {
            return Err(OdeError::InvalidSetting {
                name: "substeps",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let mut stats = OdeStats::default();
        self.x.copy_from_slice(x0);
        let mut t = t0;
        for (i, &t_next) in t_out.iter().enumerate() {
            if t_next > t {
                let h = (t_next - t) / substeps as f64;
                for j in 0..substeps {
                    step(
                        sys,
                        t + j as f64 * h,
                        &mut self.x,
                        h,
                        &mut self.y,
                        &mut self.k,
                    );
                }
                stats.steps += substeps;
                stats.rhs_evals += 4 * substeps;
                if !self.x.iter().all(|v| v.is_finite()) {
                    let status = OdeStatus::NonFinite { t };
                    return Ok(OdeOutcome {
                        status,
                        n_out: i,
                        t_end: t,
                        stats,
                    });
                }
                t = t_next;
            }
            out[i * n..(i + 1) * n].copy_from_slice(&self.x);
        }
        Ok(OdeOutcome {
            status: OdeStatus::Completed,
            n_out: t_out.len(),
            t_end: t,
            stats,
        })
    }
}

/// The RK4 step proper, on slices of equal length.
fn step<S: OdeSystem + ?Sized>(
    sys: &S,
    t: f64,
    x: &mut [f64],
    h: f64,
    y: &mut [f64],
    k: &mut [Vec<f64>; 4],
) {
    let [k1, k2, k3, k4] = k;
    let n = x.len();
    sys.rhs(t, x, k1);
    for i in 0..n {
        y[i] = x[i] + 0.5 * h * k1[i];
    }
    sys.rhs(t + 0.5 * h, y, k2);
    for i in 0..n {
        y[i] = x[i] + 0.5 * h * k2[i];
    }
    sys.rhs(t + 0.5 * h, y, k3);
    for i in 0..n {
        y[i] = x[i] + h * k3[i];
    }
    sys.rhs(t + h, y, k4);
    for i in 0..n {
        x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::FnSystem;

    #[test]
    fn one_step_matches_taylor_polynomial() {
        // For x' = x one RK4 step multiplies by 1 + h + h^2/2 + h^3/6 + h^4/24 exactly.
        let sys = FnSystem::new(1, |_t: f64, x: &[f64], dx: &mut [f64]| dx[0] = x[0]);
        let mut rk = Rk4::new(1).unwrap();
        let h = 0.3_f64;
        let mut x = [2.0];
        rk.step_inplace(&sys, 0.0, &mut x, h).unwrap();
        let p = 1.0 + h + h * h / 2.0 + h.powi(3) / 6.0 + h.powi(4) / 24.0;
        assert!((x[0] - 2.0 * p).abs() < 1e-15);
        assert!(rk.step_inplace(&sys, 0.0, &mut [1.0, 2.0], h).is_err());
        let mut out = [0.0];
        assert!(
            rk.integrate(&sys, 0.0, &[1.0], &[1.0], 0, &mut out)
                .is_err()
        );
        assert_eq!(Rk4::new(0).unwrap_err(), OdeError::ZeroDimension);
    }
}
