//! Exact first derivatives of forward dynamics, for linearisation.
//!
//! With `M(q) qdd + b(q, v) = tau + tau_p(v)` (`tau_p` the passive joint friction) and
//! `ID(q, v, a) = M(q) a + b(q, v)` the inverse dynamics of [`rnea`](super::rnea),
//! differentiating at the solution `qdd` gives (as Pinocchio's `computeABADerivatives`,
//! Carpentier & Mansard, RSS 2018):
//!
//! ```text
//! d qdd / d q   = -M^-1 dID/dq (q, v, qdd)
//! d qdd / d v   =  M^-1 (dtau_p/dv - dID/dv (q, v, qdd))
//! d qdd / d tau =  M^-1
//! ```
//!
//! The partial derivatives of `ID` come from forward-mode automatic differentiation: `rnea`
//! evaluated on [`Dual`] numbers, one seeded direction per column (`2 nv` passes of an O(nv)
//! algorithm). They are exact to round-off; no step size is involved. `dtau_p/dv` is diagonal:
//! `-d_i - (f_i / eps) (1 - tanh^2(v_i / eps))` (viscous damping and the smooth Coulomb term;
//! at rest the latter is the steep slope `-f_i / eps` of the smoothing, which a caller that
//! wants to leave Coulomb friction out of a linear model removes with
//! [`Model::without_coulomb`]).

use nalgebra::{DMatrix, DVector};

use super::{Dual, Model, RbdError, Workspace, crba, forward_dynamics, rnea};

/// Forward dynamics and its Jacobians at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct AbaDerivatives {
    /// `qdd = fd(q, v, tau)` (passive friction included).
    pub qdd: DVector<f64>,
    /// `d qdd / d q` (`nv x nv`).
    pub ddq_dq: DMatrix<f64>,
    /// `d qdd / d v` (`nv x nv`), passive friction included.
    pub ddq_dv: DMatrix<f64>,
    /// `d qdd / d tau = M(q)^-1` (symmetric, both triangles).
    pub minv: DMatrix<f64>,
    /// `M(q)`.
    pub mass_matrix: DMatrix<f64>,
}

/// Computes [`AbaDerivatives`] at `(q, v, tau)`.
///
/// Errors: slice lengths that do not match the model, non-finite input, or a mass matrix that
/// is not positive definite (a body without mass or inertia about its joint's axis).
pub fn aba_derivatives(
    model: &Model,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<AbaDerivatives, RbdError> {
    let n = model.nv();
    for (what, len) in [("q", q.len()), ("v", v.len()), ("tau", tau.len())] {
        if len != n {
            return Err(RbdError::DimensionMismatch {
                what,
                expected: n,
                got: len,
            });
        }
    }
    if !q.iter().chain(v).chain(tau).all(|x| x.is_finite()) {
        return Err(RbdError::NonFinite {
            what: "state or joint forces".into(),
        });
    }
    let mut ws = Workspace::<f64>::new(n);
    let mut mass_matrix = DMatrix::zeros(n, n);
    crba(model, &mut ws, q, &mut mass_matrix);
    let minv = mass_matrix
        .clone()
        .cholesky()
        .ok_or(RbdError::MassMatrixNotPositiveDefinite)?
        .inverse();
    let minv = (&minv + minv.transpose()) * 0.5;
    let mut qdd = DVector::zeros(n);
    forward_dynamics(model, &mut ws, q, v, tau, qdd.as_mut_slice());

    let (did_dq, did_dv) = inverse_dynamics_jacobians(model, q, v, qdd.as_slice());
    let mut slope = vec![0.0; n];
    model.passive_torque_slope(v, &mut slope);
    let ddq_dq = -(&minv * did_dq);
    let mut rhs_v = -did_dv;
    for (i, s) in slope.iter().enumerate() {
        rhs_v[(i, i)] += s;
    }
    let ddq_dv = &minv * rhs_v;
    Ok(AbaDerivatives {
        qdd,
        ddq_dq,
        ddq_dv,
        minv,
        mass_matrix,
    })
}

/// `(dID/dq, dID/dv)` at `(q, v, a)` by dual-number RNEA, one column per pass.
pub fn inverse_dynamics_jacobians(
    model: &Model,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = model.nv();
    let mut ws = Workspace::<Dual>::new(n);
    let lift = |x: &[f64]| x.iter().map(|&x| Dual::constant(x)).collect::<Vec<_>>();
    let (mut qd, mut vd, ad) = (lift(q), lift(v), lift(a));
    let mut tau = vec![Dual::default(); n];
    let mut dq = DMatrix::zeros(n, n);
    let mut dv = DMatrix::zeros(n, n);
    for j in 0..n {
        qd[j].eps = 1.0;
        rnea(model, &mut ws, &qd, &vd, &ad, &mut tau);
        qd[j].eps = 0.0;
        for i in 0..n {
            dq[(i, j)] = tau[i].eps;
        }
        vd[j].eps = 1.0;
        rnea(model, &mut ws, &qd, &vd, &ad, &mut tau);
        vd[j].eps = 0.0;
        for i in 0..n {
            dv[(i, j)] = tau[i].eps;
        }
    }
    (dq, dv)
}
