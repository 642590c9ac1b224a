//! Sensitivities of the Lyapunov, Stein and Riccati solutions to a parameter of the system.
//!
//! Differentiating each equation gives an equation of the same kind for the derivative, with
//! the same operator and a new constant term, so one Schur form serves every parameter:
//!
//! - Lyapunov `A^T P + P A + W = 0`: `A^T dP + dP A + (dA^T P + P dA + dW) = 0`;
//! - Stein `A^T P A - P + W = 0`: `A^T dP A - dP + (dA^T P A + A^T P dA + dW) = 0`;
//! - CARE with the optimal gain `K = R^-1 B^T X` and `Ac = A - B K` (Q, R fixed): by the
//!   envelope property of the optimum the gain's own derivative drops out,
//!   `Ac^T dX + dX Ac + (dA - dB K)^T X + X (dA - dB K) = 0`, then
//!   `dK = R^-1 (dB^T X + B^T dX)`;
//! - DARE with `K = (R + B^T X B)^-1 B^T X A` and `Ac = A - B K`:
//!   `Ac^T dX Ac - dX + (dA - dB K)^T X Ac + Ac^T X (dA - dB K) = 0`, then
//!   `dK = (R + B^T X B)^-1 (dB^T X A + B^T dX A + B^T X dA - (dB^T X B + B^T dX B + B^T X dB) K)`.

use nalgebra::DMatrix;

use super::RiccatiError;
use super::dense::real_schur;
use super::lyapunov::lyapunov_schur;
use super::stein::stein_schur;

/// Which equation an operator solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Continuous,
    Discrete,
}

/// The operator `Z -> A^T Z + Z A` (continuous) or `Z -> A^T Z A - Z` (discrete) of one matrix
/// `A`, factored once (real Schur form) to solve for many right-hand sides.
#[derive(Debug, Clone)]
pub struct LyapunovOperator {
    a: DMatrix<f64>,
    u: DMatrix<f64>,
    t: DMatrix<f64>,
    kind: Kind,
}

impl LyapunovOperator {
    fn new(a: &DMatrix<f64>, kind: Kind) -> Result<Self, RiccatiError> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(RiccatiError::DimensionMismatch {
                what: format!("A must be square, got {}x{}", a.nrows(), a.ncols()),
            });
        }
        if a.iter().any(|v| !v.is_finite()) {
            return Err(RiccatiError::NonFinite { matrix: "A" });
        }
        let (u, t) = if n == 0 {
            (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0))
        } else {
            real_schur(a, "real Schur decomposition of A")?
        };
        Ok(LyapunovOperator {
            a: a.clone(),
            u,
            t,
            kind,
        })
    }

    /// The continuous operator of `A` (`A^T X + X A + C = 0`).
    pub fn continuous(a: &DMatrix<f64>) -> Result<Self, RiccatiError> {
        Self::new(a, Kind::Continuous)
    }

    /// The discrete operator of `A` (`A^T X A - X + C = 0`).
    pub fn discrete(a: &DMatrix<f64>) -> Result<Self, RiccatiError> {
        Self::new(a, Kind::Discrete)
    }

    /// The matrix `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// Solves the equation with constant term `C` (a symmetric `C` gives a symmetric `X`).
    pub fn solve(&self, c: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
        let n = self.a.nrows();
        if c.shape() != (n, n) {
            return Err(RiccatiError::DimensionMismatch {
                what: format!("C must be {n}x{n} like A, got {}x{}", c.nrows(), c.ncols()),
            });
        }
        if c.iter().any(|v| !v.is_finite()) {
            return Err(RiccatiError::NonFinite { matrix: "C" });
        }
        if n == 0 {
            return Ok(DMatrix::zeros(0, 0));
        }
        match self.kind {
            Kind::Continuous => {
                let symmetric = (0..n).all(|j| (0..j).all(|i| c[(i, j)] == c[(j, i)]));
                lyapunov_schur(&self.u, &self.t, c, symmetric)
            }
            Kind::Discrete => {
                let x = stein_schur(&self.u, &self.t, c)?;
                Ok((&x + x.transpose()) * 0.5)
            }
        }
    }

    /// `dP` of the solution `P` of this operator's equation with constant `W`, along
    /// `(dA, dW)` (see the module docs).
    pub fn solution_derivative(
        &self,
        p: &DMatrix<f64>,
        da: &DMatrix<f64>,
        dw: &DMatrix<f64>,
    ) -> Result<DMatrix<f64>, RiccatiError> {
        let a = &self.a;
        let c = match self.kind {
            Kind::Continuous => da.transpose() * p + p * da + dw,
            Kind::Discrete => da.transpose() * p * a + a.transpose() * p * da + dw,
        };
        self.solve(&((&c + c.transpose()) * 0.5))
    }
}

/// The derivative of an LQR design along one parameter direction.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrSensitivity {
    /// `dX`.
    pub dx: DMatrix<f64>,
    /// `dK`.
    pub dk: DMatrix<f64>,
}

/// Derivatives of the CARE solution `x` and gain `k` of `(a, b, q, r)` along the directions
/// `(dA_i, dB_i)` (weights fixed); see the module docs.
pub fn care_sensitivity(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
    k: &DMatrix<f64>,
    directions: &[(DMatrix<f64>, DMatrix<f64>)],
) -> Result<Vec<LqrSensitivity>, RiccatiError> {
    let acl = a - b * k;
    let op = LyapunovOperator::continuous(&acl)?;
    let r_lu = r.clone().lu();
    directions
        .iter()
        .map(|(da, db)| {
            let g = da - db * k;
            let c = g.transpose() * x + x * &g;
            let dx = op.solve(&((&c + c.transpose()) * 0.5))?;
            let rhs = db.transpose() * x + b.transpose() * &dx;
            let dk = r_lu.solve(&rhs).ok_or(RiccatiError::RNotPositiveDefinite {
                min_eigenvalue: 0.0,
            })?;
            Ok(LqrSensitivity { dx, dk })
        })
        .collect()
}

/// Derivatives of the DARE solution `x` and gain `k` of `(a, b, q, r)` along the directions
/// `(dA_i, dB_i)` (weights fixed); see the module docs.
pub fn dare_sensitivity(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
    k: &DMatrix<f64>,
    directions: &[(DMatrix<f64>, DMatrix<f64>)],
) -> Result<Vec<LqrSensitivity>, RiccatiError> {
    let acl = a - b * k;
    let op = LyapunovOperator::discrete(&acl)?;
    let s_lu = (r + b.transpose() * x * b).lu();
    directions
        .iter()
        .map(|(da, db)| {
            let g = da - db * k;
            let c = g.transpose() * x * &acl + acl.transpose() * x * &g;
            let dx = op.solve(&((&c + c.transpose()) * 0.5))?;
            let rhs = db.transpose() * x * a + b.transpose() * &dx * a + b.transpose() * x * da
                - (db.transpose() * x * b + b.transpose() * &dx * b + b.transpose() * x * db) * k;
            let dk = s_lu.solve(&rhs).ok_or(RiccatiError::RNotPositiveDefinite {
                min_eigenvalue: 0.0,
            })?;
            Ok(LqrSensitivity { dx, dk })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::riccati::{RiccatiSettings, care, dare, lyapunov, stein};
    use nalgebra::dmatrix;

    fn plant(e: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let a = dmatrix![0.0, 1.0, 0.0; 2.0 + e, -0.1, 0.3 * e; 0.0, 0.5, -1.0];
        let b = dmatrix![0.0; 1.0 + 0.2 * e; 0.5];
        (a, b)
    }

    fn da_db() -> (DMatrix<f64>, DMatrix<f64>) {
        (
            dmatrix![0.0, 0.0, 0.0; 1.0, 0.0, 0.3; 0.0, 0.0, 0.0],
            dmatrix![0.0; 0.2; 0.0],
        )
    }

    #[test]
    fn lyapunov_and_stein_derivatives_match_central_differences() {
        let acl = |e: f64| dmatrix![-1.0, 1.0 + e; -2.0 * e, -3.0];
        let w = |e: f64| dmatrix![1.0 + e, 0.2; 0.2, 2.0];
        let e = 1e-6;
        let op = LyapunovOperator::continuous(&acl(0.0)).unwrap();
        let p = op.solve(&w(0.0)).unwrap();
        assert!((&p - lyapunov(&acl(0.0), &w(0.0)).unwrap()).amax() < 1e-14);
        let dp = op
            .solution_derivative(
                &p,
                &dmatrix![0.0, 1.0; -2.0, 0.0],
                &dmatrix![1.0, 0.0; 0.0, 0.0],
            )
            .unwrap();
        let fd =
            (lyapunov(&acl(e), &w(e)).unwrap() - lyapunov(&acl(-e), &w(-e)).unwrap()) / (2.0 * e);
        assert!((&dp - &fd).amax() < 1e-8 * fd.amax(), "{dp} vs {fd}");
        let phi = |e: f64| dmatrix![0.5, 0.1 + e; -e, 0.3];
        let op = LyapunovOperator::discrete(&phi(0.0)).unwrap();
        let p = op.solve(&w(0.0)).unwrap();
        assert!((&p - stein(&phi(0.0), &w(0.0)).unwrap()).amax() < 1e-13);
        let dp = op
            .solution_derivative(
                &p,
                &dmatrix![0.0, 1.0; -1.0, 0.0],
                &dmatrix![1.0, 0.0; 0.0, 0.0],
            )
            .unwrap();
        let fd = (stein(&phi(e), &w(e)).unwrap() - stein(&phi(-e), &w(-e)).unwrap()) / (2.0 * e);
        assert!((&dp - &fd).amax() < 1e-8 * fd.amax(), "{dp} vs {fd}");
    }

    #[test]
    fn care_sensitivity_matches_central_differences() {
        let q = DMatrix::identity(3, 3);
        let r = dmatrix![0.1];
        let s = RiccatiSettings::default();
        let (a, b) = plant(0.0);
        let sol = care(&a, &b, &q, &r, &s).unwrap();
        let d = care_sensitivity(&a, &b, &r, &sol.x, &sol.k, &[da_db()]).unwrap();
        let e = 1e-6;
        let (ap, bp) = plant(e);
        let (am, bm) = plant(-e);
        let sp = care(&ap, &bp, &q, &r, &s).unwrap();
        let sm = care(&am, &bm, &q, &r, &s).unwrap();
        let fdx = (&sp.x - &sm.x) / (2.0 * e);
        let fdk = (&sp.k - &sm.k) / (2.0 * e);
        assert!(
            (&d[0].dx - &fdx).amax() < 1e-7 * fdx.amax(),
            "{} vs {fdx}",
            d[0].dx
        );
        assert!(
            (&d[0].dk - &fdk).amax() < 1e-7 * fdk.amax(),
            "{} vs {fdk}",
            d[0].dk
        );
    }

    #[test]
    fn dare_sensitivity_matches_central_differences() {
        let q = DMatrix::identity(3, 3);
        let r = dmatrix![0.1];
        let s = RiccatiSettings::default();
        let h = 0.05;
        let disc = |e: f64| {
            let (a, b) = plant(e);
            crate::ode::zoh(&a, &b, h).unwrap()
        };
        let (ad, bd) = disc(0.0);
        let sol = dare(&ad, &bd, &q, &r, &s).unwrap();
        let e = 1e-6;
        let (ap, bp) = disc(e);
        let (am, bm) = disc(-e);
        let dad = (&ap - &am) / (2.0 * e);
        let dbd = (&bp - &bm) / (2.0 * e);
        let d = dare_sensitivity(&ad, &bd, &r, &sol.x, &sol.k, &[(dad, dbd)]).unwrap();
        let sp = dare(&ap, &bp, &q, &r, &s).unwrap();
        let sm = dare(&am, &bm, &q, &r, &s).unwrap();
        let fdx = (&sp.x - &sm.x) / (2.0 * e);
        let fdk = (&sp.k - &sm.k) / (2.0 * e);
        assert!(
            (&d[0].dx - &fdx).amax() < 1e-6 * fdx.amax(),
            "{} vs {fdx}",
            d[0].dx
        );
        assert!(
            (&d[0].dk - &fdk).amax() < 1e-6 * fdk.amax(),
            "{} vs {fdk}",
            d[0].dk
        );
    }
}
