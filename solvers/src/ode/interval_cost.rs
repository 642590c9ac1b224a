//! Exact quadratic cost of an autonomous linear system over one interval, and its derivative
//! with respect to a parameter of the system (C. F. Van Loan, "Computing integrals involving the
//! matrix exponential", IEEE TAC 23(3), 1978).
//!
//! For `xi' = M xi` (any affine or piecewise-constant forcing is folded into `xi` as constant
//! states with zero rows in `M`) and a symmetric weight `W`,
//!
//! ```text
//! int_0^h xi(s)^T W xi(s) ds = xi_0^T Qd xi_0,   xi(h) = Phi xi_0,
//! expm([[-M^T, W], [0, M]] h) = [[F11, F12], [0, F22]],   Phi = F22,   Qd = F22^T F12.
//! ```
//!
//! The derivative along a direction `(dM, dW)` follows from the same identity one level up: the
//! Frechet derivative of `expm` at `H` along `dH` is the upper-right block of
//! `expm([[H, dH], [0, H]])` (Najfeld & Havel 1995; Higham, *Functions of Matrices*, Thm 3.6),
//! so `dPhi = dF22` and `dQd = dF22^T F12 + F22^T dF12` are exact to rounding, not finite
//! differences. It is formed without that block of twice the size, by the differentiated
//! Pade approximant of [`super::expm_frechet_upper`] (its work shared by the directions, and
//! every product taken block by block: the Van Loan block is block upper-triangular).

use nalgebra::DMatrix;

use super::expm_frechet::expm_shared;
use super::upper::SharedUpper;
use super::{OdeError, UpperBlock, expm, expm_frechet_upper, expm_upper};

/// The propagator and cost matrix of one interval: `xi(h) = phi xi(0)`,
/// `int_0^h xi^T W xi = xi(0)^T q xi(0)`.
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalCost {
    /// `Phi = e^{M h}`.
    pub phi: DMatrix<f64>,
    /// `Qd` (symmetric).
    pub q: DMatrix<f64>,
}

/// The derivative of an [`IntervalCost`] along one direction `(dM, dW)`.
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalCostDerivative {
    /// `d Phi`.
    pub dphi: DMatrix<f64>,
    /// `d Qd` (symmetric).
    pub dq: DMatrix<f64>,
}

fn check(m: &DMatrix<f64>, w: &DMatrix<f64>, h: f64) -> Result<usize, OdeError> {
    let p = m.nrows();
    if m.ncols() != p {
        return Err(OdeError::NotSquare {
            what: "M",
            rows: p,
            cols: m.ncols(),
        });
    }
    if w.shape() != (p, p) {
        return Err(OdeError::DimensionMismatch {
            what: "W (like M)",
            expected: p,
            got: w.nrows(),
        });
    }
    if !(h.is_finite() && h >= 0.0) {
        return Err(OdeError::InvalidSetting {
            name: "h",
            value: h,
            reason: "must be finite and >= 0",
        });
    }
    Ok(p)
}

/// Van Loan's block matrix `[[-M^T, W], [0, M]] h`, block upper-triangular ([`UpperBlock`]:
/// its exponential and Frechet derivatives at half the work of the dense `2p` form).
fn van_loan_block(m: &DMatrix<f64>, w: &DMatrix<f64>, h: f64) -> UpperBlock {
    UpperBlock {
        a11: -m.transpose() * h,
        a12: w * h,
        a22: m * h,
    }
}

fn symmetric(m: DMatrix<f64>) -> DMatrix<f64> {
    (&m + m.transpose()) * 0.5
}

/// The exact propagator and cost of one interval of length `h` (see the module docs).
///
/// ```
/// use nalgebra::dmatrix;
/// // x' = -x: int_0^1 x^2 = x0^2 (1 - e^-2) / 2
/// let c = solvers::ode::interval_cost(&dmatrix![-1.0], &dmatrix![1.0], 1.0).unwrap();
/// assert!((c.q[(0, 0)] - (1.0 - (-2.0f64).exp()) / 2.0).abs() < 1e-15);
/// assert!((c.phi[(0, 0)] - (-1.0f64).exp()).abs() < 1e-15);
/// ```
pub fn interval_cost(m: &DMatrix<f64>, w: &DMatrix<f64>, h: f64) -> Result<IntervalCost, OdeError> {
    check(m, w, h)?;
    Ok(from_exponential(expm_upper(&van_loan_block(m, w, h))?).0)
}

/// The propagator and the cost matrices of one interval of length `h` for several weights
/// `ws` at once: `(Phi, [Qd_1, Qd_2, ...])`, as [`interval_cost`] of each weight gives them (to
/// rounding), for about `(1 + w) / (2 w)` of the work of `w` calls. The Van Loan blocks of one
/// generator share their diagonal blocks `-M^T h` and `M h`, and so do their Pade parts and
/// squarings (`SharedUpper`); only the upper-right blocks are formed per weight.
///
/// ```
/// use nalgebra::dmatrix;
/// let m = dmatrix![0.0, 1.0; -4.0, -0.4];
/// let (ws, wu) = (dmatrix![2.0, 0.0; 0.0, 1.0], dmatrix![0.0, 0.0; 0.0, 0.5]);
/// let (phi, qs) = solvers::ode::interval_costs(&m, &[&ws, &wu], 0.1).unwrap();
/// let one = solvers::ode::interval_cost(&m, &wu, 0.1).unwrap();
/// assert!((&qs[1] - &one.q).amax() < 1e-14 && (&phi - &one.phi).amax() < 1e-14);
/// ```
pub fn interval_costs(
    m: &DMatrix<f64>,
    ws: &[&DMatrix<f64>],
    h: f64,
) -> Result<(DMatrix<f64>, Vec<DMatrix<f64>>), OdeError> {
    for w in ws {
        check(m, w, h)?;
    }
    let f = expm_shared(&SharedUpper {
        a11: -m.transpose() * h,
        a12: ws.iter().map(|w| *w * h).collect(),
        a22: m * h,
    })?;
    let f22t = f.a22.transpose();
    let qs = f.a12.iter().map(|f12| symmetric(&f22t * f12)).collect();
    Ok((f.a22, qs))
}

/// The interval cost from `expm` of the Van Loan block, and that block's `F12`.
fn from_exponential(f: UpperBlock) -> (IntervalCost, DMatrix<f64>) {
    let q = symmetric(f.a22.transpose() * &f.a12);
    (IntervalCost { phi: f.a22, q }, f.a12)
}

/// The interval cost and its derivatives along each direction `(dM_i, dW_i)`.
///
/// The derivatives are the Frechet derivatives of the exponential of Van Loan's `2 p` block
/// ([`expm_frechet_upper`]: its powers and factors shared by the directions; `p` the size of
/// `M`).
pub fn interval_cost_derivatives(
    m: &DMatrix<f64>,
    w: &DMatrix<f64>,
    directions: &[(DMatrix<f64>, DMatrix<f64>)],
    h: f64,
) -> Result<(IntervalCost, Vec<IntervalCostDerivative>), OdeError> {
    let p = check(m, w, h)?;
    let hb = van_loan_block(m, w, h);
    let mut dhs = Vec::with_capacity(directions.len());
    for (dm, dw) in directions {
        check(dm, dw, h)?;
        if dm.nrows() != p {
            return Err(OdeError::DimensionMismatch {
                what: "dM (like M)",
                expected: p,
                got: dm.nrows(),
            });
        }
        dhs.push(van_loan_block(dm, dw, h));
    }
    // the Frechet derivatives of expm at the Van Loan block, sharing its powers and factors
    let (f, ls) = expm_frechet_upper(&hb, &dhs)?;
    let (base, f12) = from_exponential(f);
    let out = ls
        .into_iter()
        .map(|l| {
            let dq = symmetric(l.a22.transpose() * &f12 + base.phi.transpose() * &l.a12);
            IntervalCostDerivative { dphi: l.a22, dq }
        })
        .collect();
    Ok((base, out))
}

/// The Frechet derivative of `e^{M h}` along `dM`: `d/de e^{(M + e dM) h}` at `e = 0`, and
/// `e^{M h}` itself, from one exponential of size `2 p`.
pub fn expm_derivative(
    m: &DMatrix<f64>,
    dm: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), OdeError> {
    let p = check(m, dm, h)?;
    let mut big = DMatrix::zeros(2 * p, 2 * p);
    big.view_mut((0, 0), (p, p)).copy_from(&(m * h));
    big.view_mut((0, p), (p, p)).copy_from(&(dm * h));
    big.view_mut((p, p), (p, p)).copy_from(&(m * h));
    let e = expm(&big)?;
    Ok((
        e.view((0, 0), (p, p)).into_owned(),
        e.view((0, p), (p, p)).into_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    /// Reference by composite Simpson on a fine grid with `expm` at every node.
    fn simpson_cost(m: &DMatrix<f64>, w: &DMatrix<f64>, h: f64, x0: &[f64]) -> f64 {
        let n = 2000;
        let x0 = DMatrix::from_column_slice(x0.len(), 1, x0);
        let f = |s: f64| {
            let x = expm(&(m * s)).unwrap() * &x0;
            (x.transpose() * w * &x)[(0, 0)]
        };
        let dh = h / n as f64;
        let mut acc = f(0.0) + f(h);
        for i in 1..n {
            acc += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * dh);
        }
        acc * dh / 3.0
    }

    fn system(e: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        // a damped oscillator with a constant force state (affine forcing folded in)
        let m = dmatrix![0.0, 1.0, 0.0; -4.0 - e, -0.4 + 0.3 * e, 1.0; 0.0, 0.0, 0.0];
        let w = dmatrix![2.0, 0.3, 0.0; 0.3, 1.0, -0.2; 0.0, -0.2, 0.5 + e];
        (m, w)
    }

    #[test]
    fn cost_matches_quadrature_of_the_exact_solution() {
        let (m, w) = system(0.0);
        let x0 = [0.3, -0.1, 0.7];
        let c = interval_cost(&m, &w, 0.8).unwrap();
        let x = DMatrix::from_column_slice(3, 1, &x0);
        let exact = (x.transpose() * &c.q * &x)[(0, 0)];
        let reference = simpson_cost(&m, &w, 0.8, &x0);
        assert!(
            (exact - reference).abs() < 1e-11 * reference.abs(),
            "{exact} vs {reference}"
        );
        let phi = expm(&(&m * 0.8)).unwrap();
        assert!((&c.phi - phi).amax() < 1e-14);
    }

    #[test]
    fn derivatives_match_central_differences() {
        let h = 0.5;
        let (m, w) = system(0.0);
        let dm = dmatrix![0.0, 0.0, 0.0; -1.0, 0.3, 0.0; 0.0, 0.0, 0.0];
        let dw = dmatrix![0.0, 0.0, 0.0; 0.0, 0.0, 0.0; 0.0, 0.0, 1.0];
        let (base, ds) = interval_cost_derivatives(&m, &w, &[(dm, dw)], h).unwrap();
        let e = 1e-5;
        let (mp, wp) = system(e);
        let (mm, wm) = system(-e);
        let cp = interval_cost(&mp, &wp, h).unwrap();
        let cm = interval_cost(&mm, &wm, h).unwrap();
        let fd_q = (&cp.q - &cm.q) / (2.0 * e);
        let fd_phi = (&cp.phi - &cm.phi) / (2.0 * e);
        assert!(
            (&ds[0].dq - &fd_q).amax() < 1e-8 * fd_q.amax(),
            "{}",
            ds[0].dq
        );
        assert!((&ds[0].dphi - &fd_phi).amax() < 1e-8 * fd_phi.amax());
        let plain = interval_cost(&m, &w, h).unwrap();
        assert!((&base.q - &plain.q).amax() < 1e-14 * plain.q.amax());
        assert!((&base.phi - &plain.phi).amax() < 1e-14 * plain.phi.amax());
        let (phi, dphi) = expm_derivative(&m, &ds_dm(), h).unwrap();
        assert!((phi - expm(&(&m * h)).unwrap()).amax() < 1e-14);
        assert!((dphi - fd_phi).amax() < 1e-8);
    }

    fn ds_dm() -> DMatrix<f64> {
        dmatrix![0.0, 0.0, 0.0; -1.0, 0.3, 0.0; 0.0, 0.0, 0.0]
    }

    #[test]
    fn several_weights_match_one_call_each() {
        // weights of different norms (the degree and scaling are the largest's), and a
        // generator past the size from which the factors are faer's blocked LU
        let (m, w) = system(0.0);
        let small = &w * 1e-3;
        let big = &w * 40.0;
        let (phi, qs) = interval_costs(&m, &[&w, &small, &big], 0.7).unwrap();
        for (q, wi) in qs.iter().zip([&w, &small, &big]) {
            let one = interval_cost(&m, wi, 0.7).unwrap();
            assert!(
                (q - &one.q).amax() <= 1e-13 * one.q.amax(),
                "{q} vs {}",
                one.q
            );
            assert!((&phi - &one.phi).amax() <= 1e-13 * one.phi.amax());
        }
        let p = 70;
        let m = DMatrix::from_fn(p, p, |i, j| {
            if i == j {
                -1.0 - 0.01 * i as f64
            } else {
                ((i * 13 + j * 7) % 17) as f64 / 170.0 - 0.05
            }
        });
        let ws = DMatrix::from_fn(p, p, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let wu = DMatrix::from_fn(p, p, |i, j| if i == j { 0.5 } else { 0.0 });
        let (phi, qs) = interval_costs(&m, &[&ws, &wu], 0.3).unwrap();
        for (q, wi) in qs.iter().zip([&ws, &wu]) {
            let one = interval_cost(&m, wi, 0.3).unwrap();
            assert!((q - &one.q).amax() <= 1e-12 * one.q.amax());
            assert!((&phi - &one.phi).amax() <= 1e-12 * one.phi.amax());
        }
        assert!(interval_costs(&m, &[&ws, &dmatrix![1.0]], 0.3).is_err());
    }

    #[test]
    fn bad_shapes_and_steps_are_errors() {
        let m = dmatrix![0.0, 1.0; 0.0, 0.0];
        assert!(interval_cost(&m, &dmatrix![1.0], 0.1).is_err());
        assert!(interval_cost(&m, &DMatrix::identity(2, 2), -0.1).is_err());
        assert!(interval_cost(&m, &DMatrix::identity(2, 2), f64::NAN).is_err());
    }
}
