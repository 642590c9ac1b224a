//! The Jacobian of forward dynamics at one state, without allocation per call: for an
//! implicit integrator that needs `d qdd / d(q, v)` at every step.
//!
//! With `M(q) qdd + b(q, v) = tau + tau_p(v)` and `ID(q, v, a) = M(q) a + b(q, v)`, at the
//! solution `qdd` (the same identities as [`aba_derivatives`](super::aba_derivatives)):
//!
//! ```text
//! d qdd / d q = -M^-1 dID/dq (q, v, qdd)
//! d qdd / d v =  M^-1 (dtau_p/dv - dID/dv (q, v, qdd))
//! ```
//!
//! The partials of `ID` are forward differences of [`rnea`] (step `sqrt(eps max(|z|, 1e-5))`,
//! as an integrator's finite-difference Jacobian: `2 nv + 1` inverse dynamics, each about half
//! a forward dynamics' cost; [`aba_derivatives`](super::aba_derivatives) has them exact, by
//! dual numbers, at about three forward dynamics per column). `M` comes from [`crba`] and is
//! factored once by Cholesky, so that [`ForwardJacobian::solve_mass`] applies `M^-1` to the
//! derivatives of whatever else drives the joints (a feedback law's `d tau / d x`). Unlike
//! `aba_derivatives` the caller passes `qdd` (an integrator has it: the right-hand side at the
//! point) and `M^-1` is never formed.

use nalgebra::DMatrix;

use super::{Model, RbdError, Workspace, crba, rnea};

/// Buffers and results of [`ForwardJacobian::compute`] for models of `nv` DoFs.
#[derive(Debug, Clone)]
pub struct ForwardJacobian {
    n: usize,
    ws: Workspace<f64>,
    m: DMatrix<f64>,
    /// Lower Cholesky factor of `M`, row-major `n x n`.
    chol: Vec<f64>,
    /// The perturbed `q` and `v`.
    qp: Vec<f64>,
    vp: Vec<f64>,
    /// `ID(q, v, qdd)` and a perturbed one.
    base: Vec<f64>,
    tau: Vec<f64>,
    slope: Vec<f64>,
    col: Vec<f64>,
    dq: Vec<f64>,
    dv: Vec<f64>,
}

impl ForwardJacobian {
    /// Buffers for a model with `nv` degrees of freedom.
    pub fn new(nv: usize) -> Self {
        let z = || vec![0.0; nv * nv];
        let d = || vec![0.0; nv];
        ForwardJacobian {
            n: nv,
            ws: Workspace::new(nv),
            m: DMatrix::zeros(nv, nv),
            chol: z(),
            qp: d(),
            vp: d(),
            base: d(),
            tau: d(),
            slope: vec![0.0; nv],
            col: vec![0.0; nv],
            dq: z(),
            dv: z(),
        }
    }

    /// Computes `d qdd / d q` and `d qdd / d v` at `(q, v)` where forward dynamics (passive
    /// friction included) gives `qdd`.
    ///
    /// Errors: slice lengths that do not match the model or these buffers, or a mass matrix
    /// that is not positive definite.
    pub fn compute(
        &mut self,
        model: &Model,
        q: &[f64],
        v: &[f64],
        qdd: &[f64],
    ) -> Result<(), RbdError> {
        let n = self.n;
        for (what, len) in [
            ("model", model.nv()),
            ("q", q.len()),
            ("v", v.len()),
            ("qdd", qdd.len()),
        ] {
            if len != n {
                return Err(RbdError::DimensionMismatch {
                    what,
                    expected: n,
                    got: len,
                });
            }
        }
        crba(model, &mut self.ws, q, &mut self.m);
        if !self.factor() {
            return Err(RbdError::MassMatrixNotPositiveDefinite);
        }
        self.qp.copy_from_slice(q);
        self.vp.copy_from_slice(v);
        rnea(model, &mut self.ws, q, v, qdd, &mut self.base);
        model.passive_torque_slope(v, &mut self.slope);
        for j in 0..n {
            let (z, h) = step(q[j]);
            self.qp[j] = z + h;
            rnea(model, &mut self.ws, &self.qp, v, qdd, &mut self.tau);
            self.qp[j] = z;
            for i in 0..n {
                self.col[i] = -(self.tau[i] - self.base[i]) / h;
            }
            self.solve_col();
            for i in 0..n {
                self.dq[i * n + j] = self.col[i];
            }
            let (z, h) = step(v[j]);
            self.vp[j] = z + h;
            rnea(model, &mut self.ws, q, &self.vp, qdd, &mut self.tau);
            self.vp[j] = z;
            for i in 0..n {
                self.col[i] = -(self.tau[i] - self.base[i]) / h;
            }
            self.col[j] += self.slope[j];
            self.solve_col();
            for i in 0..n {
                self.dv[i * n + j] = self.col[i];
            }
        }
        Ok(())
    }

    /// `d qdd / d q` of the last [`compute`](Self::compute), row-major `nv x nv`.
    pub fn ddq_dq(&self) -> &[f64] {
        &self.dq
    }

    /// `d qdd / d v` of the last [`compute`](Self::compute) (passive friction included),
    /// row-major `nv x nv`.
    pub fn ddq_dv(&self) -> &[f64] {
        &self.dv
    }

    /// `b <- M^-1 b` with the mass matrix of the last [`compute`](Self::compute)
    /// (`b.len() == nv`).
    pub fn solve_mass(&self, b: &mut [f64]) {
        let (n, l) = (self.n, &self.chol);
        for i in 0..n {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i * n + k] * b[k];
            }
            b[i] = s / l[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for k in i + 1..n {
                s -= l[k * n + i] * b[k];
            }
            b[i] = s / l[i * n + i];
        }
    }

    /// `col <- M^-1 col`.
    fn solve_col(&mut self) {
        let mut col = std::mem::take(&mut self.col);
        self.solve_mass(&mut col);
        self.col = col;
    }

    /// Cholesky factor of `m` into `chol`; `false` if `M` is not positive definite.
    fn factor(&mut self) -> bool {
        let n = self.n;
        let l = &mut self.chol;
        for i in 0..n {
            for j in 0..=i {
                let mut s = self.m[(i, j)];
                for k in 0..j {
                    s -= l[i * n + k] * l[j * n + k];
                }
                if i == j {
                    if !(s > 0.0 && s.is_finite()) {
                        return false;
                    }
                    l[i * n + i] = s.sqrt();
                } else {
                    l[i * n + j] = s / l[j * n + j];
                }
            }
        }
        true
    }
}

/// `(z, h)`: a forward-difference step `h` at `z`, exact in binary (`(z + h) - z == h`).
#[inline]
fn step(z: f64) -> (f64, f64) {
    let h = (f64::EPSILON * z.abs().max(1e-5)).sqrt();
    (z, (z + h) - z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rbd::tests::{random_state, random_tree};
    use crate::rbd::{aba_derivatives, forward_dynamics};

    /// The Jacobian of `aba_derivatives` (exact, by dual numbers) to forward differences'
    /// accuracy, on random trees with and without friction, and `solve_mass` inverts `M`.
    #[test]
    fn agrees_with_aba_derivatives() {
        for (seed, friction) in [(3, false), (7, true), (11, true)] {
            let n = 6;
            let model = random_tree(n, seed, friction);
            let (q, v, tau) = random_state(n, seed + 100);
            let d = aba_derivatives(&model, &q, &v, &tau).unwrap();
            let mut qdd = vec![0.0; n];
            forward_dynamics(&model, &mut Workspace::new(n), &q, &v, &tau, &mut qdd);
            let mut fj = ForwardJacobian::new(n);
            fj.compute(&model, &q, &v, &qdd).unwrap();
            let scale = d.ddq_dq.amax().max(d.ddq_dv.amax());
            for i in 0..n {
                for j in 0..n {
                    assert!((fj.ddq_dq()[i * n + j] - d.ddq_dq[(i, j)]).abs() < 1e-6 * scale);
                    assert!((fj.ddq_dv()[i * n + j] - d.ddq_dv[(i, j)]).abs() < 1e-6 * scale);
                }
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                fj.solve_mass(&mut e);
                for (k, ek) in e.iter().enumerate() {
                    assert!((ek - d.minv[(k, i)]).abs() < 1e-12 * d.minv.amax());
                }
            }
        }
    }

    #[test]
    fn bad_lengths_are_refused() {
        let model = random_tree(3, 1, false);
        let mut fj = ForwardJacobian::new(3);
        let e = fj
            .compute(&model, &[0.0; 2], &[0.0; 3], &[0.0; 3])
            .unwrap_err();
        assert!(matches!(e, RbdError::DimensionMismatch { what: "q", .. }));
        let mut small = ForwardJacobian::new(2);
        let e = small
            .compute(&model, &[0.0; 3], &[0.0; 3], &[0.0; 3])
            .unwrap_err();
        assert!(matches!(
            e,
            RbdError::DimensionMismatch { what: "model", .. }
        ));
    }
}
