//! A trust-region method for a few bounded parameters with inequality constraints, whose
//! convex quadratic subproblems clarabel solves.
//!
//! Minimise `f(x)` over `lo <= x <= hi` subject to `c_j(x) <= 0` (cheap, smooth constraints,
//! e.g. a stability margin) and an *admissibility* oracle (expensive, discontinuous: `f` returns
//! `None` where the candidate is inadmissible, e.g. the phase class changed). Each iteration:
//! central-difference gradient of `f`, forward-difference Jacobian of `c`, a BFGS model `B`, and
//! the convex QP
//!
//! ```text
//! min_d  g^T d + d^T B d / 2   s.t.  max(lo - x, -r) <= d <= min(hi - x, r),  c(x) + J d <= 0
//! ```
//!
//! solved by clarabel's interior point method. A step is accepted when the candidate is
//! admissible and the actual decrease is at least `eta` of the predicted one; the radius `r`
//! grows after good steps and shrinks after bad ones. Stops when the radius falls below `tol`
//! or the evaluation budget is spent.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Settings of [`TrustQp`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrustQpSettings {
    /// Initial radius as a fraction of each bound's width. Default 0.1.
    pub radius: f64,
    /// Stop when the radius (as a fraction of the widths) is below this. Default 1e-3.
    pub tol: f64,
    /// Evaluation budget of `f`. Default 60.
    pub max_evals: usize,
    /// Acceptance ratio. Default 0.1.
    pub eta: f64,
    /// Finite-difference step as a fraction of each width. Default 1e-3.
    pub fd_step: f64,
}

impl Default for TrustQpSettings {
    fn default() -> Self {
        TrustQpSettings {
            radius: 0.1,
            tol: 1e-3,
            max_evals: 60,
            eta: 0.1,
            fd_step: 1e-3,
        }
    }
}

/// The result.
#[derive(Debug, Clone, PartialEq)]
pub struct TrustQpResult {
    /// Best admissible point.
    pub x: Vec<f64>,
    /// Its value.
    pub fx: f64,
    /// Evaluations of `f`.
    pub evals: usize,
    /// Accepted steps.
    pub steps: usize,
    /// QP subproblems solved.
    pub qps: usize,
    /// Whether it stopped on the radius tolerance (else on the budget or a QP failure).
    pub converged: bool,
}

/// The trust-region QP driver (holds only settings).
#[derive(Debug, Clone, Default)]
pub struct TrustQp {
    /// Settings.
    pub settings: TrustQpSettings,
}

fn dense_upper_csc(b: &[f64], n: usize) -> CscMatrix<f64> {
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(b[i * n + j]);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

fn dense_csc(a: &[f64], m: usize, n: usize) -> CscMatrix<f64> {
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..n {
        for i in 0..m {
            rowval.push(i);
            nzval.push(a[i * n + j]);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// Solves `min g^T d + d^T B d / 2` s.t. `G d <= h` (dense, row-major `G`).
fn solve_qp(bm: &[f64], g: &[f64], gm: &[f64], h: &[f64], n: usize) -> Option<Vec<f64>> {
    let m = h.len();
    let p = dense_upper_csc(bm, n);
    let a = dense_csc(gm, m, n);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .build()
        .ok()?;
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, g, &a, h, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(solver.solution.x.clone()),
        _ => None,
    }
}

impl TrustQp {
    /// Minimises from an admissible `x0` with value `f0`.
    #[allow(clippy::too_many_arguments)]
    pub fn minimise<F, C>(
        &self,
        mut f: F,
        mut cons: C,
        n_cons: usize,
        x0: &[f64],
        f0: f64,
        lo: &[f64],
        hi: &[f64],
    ) -> TrustQpResult
    where
        F: FnMut(&[f64]) -> Option<f64>,
        C: FnMut(&[f64], &mut [f64]),
    {
        let s = &self.settings;
        let n = x0.len();
        let width: Vec<f64> = lo
            .iter()
            .zip(hi)
            .map(|(a, b)| (b - a).max(f64::MIN_POSITIVE))
            .collect();
        let mut x = x0.to_vec();
        let mut fx = f0;
        let mut evals = 0usize;
        let mut steps = 0;
        let mut qps = 0;
        let mut r = s.radius;
        // BFGS model in scaled coordinates z = x / width
        let mut bm = vec![0.0; n * n];
        for i in 0..n {
            bm[i * n + i] = 1.0;
        }
        let mut scaled_b_init = false;
        let grad = |f: &mut F, x: &[f64], fx: f64, evals: &mut usize| -> Vec<f64> {
            let mut g = vec![0.0; n];
            for i in 0..n {
                let h = s.fd_step * width[i];
                let mut xp = x.to_vec();
                let mut xm = x.to_vec();
                xp[i] = (x[i] + h).min(hi[i]);
                xm[i] = (x[i] - h).max(lo[i]);
                let fp = f(&xp);
                let fm = f(&xm);
                *evals += 2;
                // scaled gradient d f / d z_i = width_i * d f / d x_i
                g[i] = match (fp, fm) {
                    (Some(a), Some(b)) if xp[i] > xm[i] => (a - b) / (xp[i] - xm[i]) * width[i],
                    (Some(a), None) if xp[i] > x[i] => (a - fx) / (xp[i] - x[i]) * width[i],
                    (None, Some(b)) if x[i] > xm[i] => (fx - b) / (x[i] - xm[i]) * width[i],
                    _ => 0.0,
                };
            }
            g
        };
        let mut g = grad(&mut f, &x, fx, &mut evals);
        let mut converged = false;
        while evals < s.max_evals {
            if r < s.tol {
                converged = true;
                break;
            }
            if !scaled_b_init {
                // scale the initial model so that a unit step along -g predicts a decrease of |fx|
                let gn = g.iter().map(|v| v * v).sum::<f64>().sqrt();
                let scale = if fx.abs() > 0.0 {
                    (gn * gn / fx.abs()).max(1e-8)
                } else {
                    1.0
                };
                for i in 0..n {
                    bm[i * n + i] = scale;
                }
                scaled_b_init = true;
            }
            // constraints: bounds and radius (2n rows), linearised c (n_cons rows)
            let mut cx = vec![0.0; n_cons];
            cons(&x, &mut cx);
            let mut jac = vec![0.0; n_cons * n];
            for i in 0..n {
                let h = s.fd_step * width[i];
                let mut xp = x.clone();
                xp[i] = x[i] + h;
                let mut cp = vec![0.0; n_cons];
                cons(&xp, &mut cp);
                for j in 0..n_cons {
                    jac[j * n + i] = (cp[j] - cx[j]) / h * width[i];
                }
            }
            let m = 2 * n + n_cons;
            let mut gm = vec![0.0; m * n];
            let mut h = vec![0.0; m];
            for i in 0..n {
                let z = x[i] / width[i];
                let (zl, zh) = (lo[i] / width[i], hi[i] / width[i]);
                gm[i * n + i] = 1.0;
                h[i] = (zh - z).min(r).max(0.0);
                gm[(n + i) * n + i] = -1.0;
                h[n + i] = (z - zl).min(r).max(0.0);
            }
            for j in 0..n_cons {
                for i in 0..n {
                    gm[(2 * n + j) * n + i] = jac[j * n + i];
                }
                h[2 * n + j] = -cx[j];
            }
            qps += 1;
            let Some(d) = solve_qp(&bm, &g, &gm, &h, n) else {
                r *= 0.25;
                continue;
            };
            let pred = -(g.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>()
                + 0.5
                    * (0..n)
                        .map(|i| (0..n).map(|j| d[i] * bm[i * n + j] * d[j]).sum::<f64>())
                        .sum::<f64>());
            let dn = d.iter().map(|v| v.abs()).fold(0.0, f64::max);
            if pred.is_nan() || pred <= 0.0 || dn < 1e-12 {
                r *= 0.25;
                continue;
            }
            let xn: Vec<f64> = (0..n)
                .map(|i| (x[i] + d[i] * width[i]).clamp(lo[i], hi[i]))
                .collect();
            let fnew = f(&xn);
            evals += 1;
            match fnew {
                Some(fv) if (fx - fv) >= s.eta * pred => {
                    let gn = grad(&mut f, &xn, fv, &mut evals);
                    // BFGS update on the scaled step
                    let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
                    let sy: f64 = d.iter().zip(&y).map(|(a, b)| a * b).sum();
                    if sy > 1e-12 {
                        let bs: Vec<f64> = (0..n)
                            .map(|i| (0..n).map(|j| bm[i * n + j] * d[j]).sum())
                            .collect();
                        let sbs: f64 = d.iter().zip(&bs).map(|(a, b)| a * b).sum();
                        for i in 0..n {
                            for j in 0..n {
                                bm[i * n + j] += y[i] * y[j] / sy - bs[i] * bs[j] / sbs.max(1e-300);
                            }
                        }
                    }
                    x = xn;
                    fx = fv;
                    g = gn;
                    steps += 1;
                    if dn >= 0.9 * r {
                        r = (2.0 * r).min(1.0);
                    }
                }
                Some(_) => r = 0.5 * dn.min(r),
                None => {
                    // Inadmissible: the boundary of the admissible set cuts the step. Try the
                    // step's coordinates one at a time and keep the best admissible decrease.
                    let mut best: Option<(Vec<f64>, f64)> = None;
                    for t in [0.5, 0.25] {
                        if evals >= s.max_evals {
                            break;
                        }
                        let xt: Vec<f64> = (0..n)
                            .map(|i| (x[i] + t * d[i] * width[i]).clamp(lo[i], hi[i]))
                            .collect();
                        evals += 1;
                        if let Some(fv) = f(&xt)
                            && fv < fx
                        {
                            best = Some((xt, fv));
                            break;
                        }
                    }
                    for i in 0..n {
                        if best.is_some() {
                            break;
                        }
                        if evals >= s.max_evals || d[i].abs() < 1e-12 {
                            continue;
                        }
                        let mut xi = x.clone();
                        xi[i] = (x[i] + d[i] * width[i]).clamp(lo[i], hi[i]);
                        evals += 1;
                        if let Some(fv) = f(&xi)
                            && fv < fx
                            && best.as_ref().is_none_or(|b| fv < b.1)
                        {
                            best = Some((xi, fv));
                        }
                    }
                    match best {
                        Some((xb, fb)) => {
                            x = xb;
                            fx = fb;
                            g = grad(&mut f, &x, fx, &mut evals);
                            steps += 1;
                        }
                        None => r = 0.5 * dn.min(r),
                    }
                }
            }
        }
        TrustQpResult {
            x,
            fx,
            evals,
            steps,
            qps,
            converged,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_a_bounded_quadratic_with_a_linear_constraint() {
        // min (x-2)^2 + 2 (y-1)^2 on [0,3]^2 s.t. x + y <= 2: optimum (4/3, 2/3)
        let f = |x: &[f64]| Some((x[0] - 2.0).powi(2) + 2.0 * (x[1] - 1.0).powi(2));
        let c = |x: &[f64], out: &mut [f64]| out[0] = x[0] + x[1] - 2.0;
        let tq = TrustQp {
            settings: TrustQpSettings {
                max_evals: 200,
                tol: 1e-5,
                ..Default::default()
            },
        };
        let x0 = [0.5, 0.5];
        let r = tq.minimise(f, c, 1, &x0, f(&x0).unwrap(), &[0.0, 0.0], &[3.0, 3.0]);
        assert!((r.x[0] - 4.0 / 3.0).abs() < 1e-3, "{r:?}");
        assert!((r.x[1] - 2.0 / 3.0).abs() < 1e-3, "{r:?}");
        assert!(r.qps > 0);
    }

    #[test]
    fn respects_an_inadmissible_region() {
        // unconstrained minimum at (2, 2) but x > 1.5 is inadmissible
        let f = |x: &[f64]| {
            if x[0] > 1.5 {
                None
            } else {
                Some((x[0] - 2.0).powi(2) + (x[1] - 2.0).powi(2))
            }
        };
        let c = |_x: &[f64], _o: &mut [f64]| {};
        let tq = TrustQp {
            settings: TrustQpSettings {
                max_evals: 200,
                tol: 1e-4,
                ..Default::default()
            },
        };
        let x0 = [0.0, 0.0];
        let r = tq.minimise(f, c, 0, &x0, f(&x0).unwrap(), &[0.0, 0.0], &[3.0, 3.0]);
        assert!(r.x[0] <= 1.5 && r.x[0] > 1.3, "{r:?}");
        assert!(r.fx < 0.3, "{r:?}"); // constrained optimum 0.25 at (1.5, 2)
    }
}
