//! A trust-region method for a few bounded parameters with inequality constraints, whose
//! convex quadratic subproblems clarabel solves.
//!
//! Minimise `f(x)` over `lo <= x <= hi` subject to `c_j(x) <= 0` (cheap, smooth constraints,
//! e.g. a decay rate or a margin) and an *admissibility* oracle (expensive, discontinuous: `f`
//! returns `None` where the candidate is inadmissible, e.g. a trial failed), a
//! [`LocalProblem`]. Each iteration: the gradient of `f` (the objective's own where its sample
//! carries one, else central differences), a forward-difference Jacobian of `c`, a BFGS model
//! `B`, and the convex QP
//!
//! ```text
//! min_d  g^T d + d^T B d / 2   s.t.  max(lo - x, -r) <= d <= min(hi - x, r),  c(x) + J d <= 0
//! ```
//!
//! solved by clarabel's interior point method. A step is accepted when the candidate is
//! admissible, the actual decrease is at least `eta` of the predicted one, and the problem's
//! invariant holds there ([`LocalProblem::accept`], e.g. the phase class: checked only at
//! accepted points, a refusal steps back); the radius `r` grows after good steps and shrinks
//! after bad ones. Stops when the radius falls below `tol` or the evaluation budget is spent.

use super::problem::{FnProblem, LocalProblem, Sample};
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
    /// Calls of [`LocalProblem::accept`] (the expensive invariant, once per accepted step).
    pub checks: usize,
    /// Gradients taken from the objective's samples (the rest by central differences).
    pub exact_gradients: usize,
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

/// The iterate and the model of [`TrustQp::solve`], in scaled coordinates `z = x / width`.
struct State {
    x: Vec<f64>,
    fx: f64,
    /// Scaled gradient `d f / d z`.
    g: Vec<f64>,
    /// BFGS model, row-major.
    bm: Vec<f64>,
    r: f64,
    evals: usize,
    steps: usize,
    qps: usize,
    checks: usize,
    exact_gradients: usize,
}

/// The box and the step sizes of one solve.
struct Frame<'b> {
    lo: &'b [f64],
    hi: &'b [f64],
    width: Vec<f64>,
}

impl TrustQp {
    /// Minimises from an admissible `x0` with value `f0` (closures: an objective without
    /// gradients and `n_cons` smooth constraints; see [`TrustQp::solve`]).
    #[allow(clippy::too_many_arguments)]
    pub fn minimise<F, C>(
        &self,
        f: F,
        cons: C,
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
        let mut p = FnProblem { f, cons, n: n_cons };
        self.solve(&mut p, x0, &Sample::value(f0), lo, hi)
    }

    /// Minimises `p` from an admissible `x0` whose sample is `s0`. Where a sample carries the
    /// gradient it is used; elsewhere central differences (`2 n` evaluations) stand in for it.
    /// A step the model accepts is accepted only if [`LocalProblem::accept`] agrees.
    pub fn solve<P: LocalProblem>(
        &self,
        p: &mut P,
        x0: &[f64],
        s0: &Sample,
        lo: &[f64],
        hi: &[f64],
    ) -> TrustQpResult {
        let s = &self.settings;
        let n = x0.len();
        let fr = Frame {
            lo,
            hi,
            width: lo
                .iter()
                .zip(hi)
                .map(|(a, b)| (b - a).max(f64::MIN_POSITIVE))
                .collect(),
        };
        let mut st = State {
            x: x0.to_vec(),
            fx: s0.value,
            g: Vec::new(),
            bm: vec![0.0; n * n],
            r: s.radius,
            evals: 0,
            steps: 0,
            qps: 0,
            checks: 0,
            exact_gradients: 0,
        };
        for i in 0..n {
            st.bm[i * n + i] = 1.0;
        }
        st.g = self.gradient(p, &fr, &st.x.clone(), s0, &mut st);
        let mut scaled_b_init = false;
        let mut converged = false;
        while st.evals < s.max_evals {
            if st.r < s.tol {
                converged = true;
                break;
            }
            if !scaled_b_init {
                // scale the initial model so that a unit step along -g predicts a decrease of |fx|
                let gn = st.g.iter().map(|v| v * v).sum::<f64>().sqrt();
                let scale = if st.fx.abs() > 0.0 {
                    (gn * gn / st.fx.abs()).max(1e-8)
                } else {
                    1.0
                };
                for i in 0..n {
                    st.bm[i * n + i] = scale;
                }
                scaled_b_init = true;
            }
            let (gm, h) = self.rows(p, &fr, &st);
            st.qps += 1;
            let Some(d) = solve_qp(&st.bm, &st.g, &gm, &h, n) else {
                st.r *= 0.25;
                continue;
            };
            let pred = -(st.g.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>()
                + 0.5
                    * (0..n)
                        .map(|i| (0..n).map(|j| d[i] * st.bm[i * n + j] * d[j]).sum::<f64>())
                        .sum::<f64>());
            let dn = d.iter().map(|v| v.abs()).fold(0.0, f64::max);
            if pred.is_nan() || pred <= 0.0 || dn < 1e-12 {
                st.r *= 0.25;
                continue;
            }
            self.step(p, &fr, &mut st, &d, pred, dn);
        }
        TrustQpResult {
            x: st.x,
            fx: st.fx,
            evals: st.evals,
            steps: st.steps,
            qps: st.qps,
            converged,
            checks: st.checks,
            exact_gradients: st.exact_gradients,
        }
    }

    /// The scaled gradient at `x` (sample `sx`): the sample's own, else the problem's
    /// ([`LocalProblem::gradient`]), else central differences.
    fn gradient<P: LocalProblem>(
        &self,
        p: &mut P,
        fr: &Frame<'_>,
        x: &[f64],
        sx: &Sample,
        st: &mut State,
    ) -> Vec<f64> {
        let n = x.len();
        let own = match &sx.gradient {
            Some(g) => Some(g.clone()),
            None => p.gradient(x),
        };
        if let Some(g) = own.filter(|g| g.len() == n) {
            st.exact_gradients += 1;
            return g.iter().zip(&fr.width).map(|(g, w)| g * w).collect();
        }
        let fx = sx.value;
        let mut g = vec![0.0; n];
        for i in 0..n {
            let h = self.settings.fd_step * fr.width[i];
            let mut xp = x.to_vec();
            let mut xm = x.to_vec();
            xp[i] = (x[i] + h).min(fr.hi[i]);
            xm[i] = (x[i] - h).max(fr.lo[i]);
            let fp = p.evaluate(&xp).map(|s| s.value);
            let fm = p.evaluate(&xm).map(|s| s.value);
            st.evals += 2;
            // scaled gradient d f / d z_i = width_i * d f / d x_i
            g[i] = match (fp, fm) {
                (Some(a), Some(b)) if xp[i] > xm[i] => (a - b) / (xp[i] - xm[i]) * fr.width[i],
                (Some(a), None) if xp[i] > x[i] => (a - fx) / (xp[i] - x[i]) * fr.width[i],
                (None, Some(b)) if x[i] > xm[i] => (fx - b) / (x[i] - xm[i]) * fr.width[i],
                _ => 0.0,
            };
        }
        g
    }

    /// The QP's inequality rows `G d <= h`: the bounds and the radius (`2 n` rows), then the
    /// constraints linearised by forward differences.
    fn rows<P: LocalProblem>(&self, p: &mut P, fr: &Frame<'_>, st: &State) -> (Vec<f64>, Vec<f64>) {
        let n = st.x.len();
        let n_cons = p.n_constraints();
        let x = &st.x;
        let mut cx = vec![0.0; n_cons];
        p.constraints(x, &mut cx);
        let mut jac = vec![0.0; n_cons * n];
        for i in 0..n {
            let h = self.settings.fd_step * fr.width[i];
            let mut xp = x.clone();
            xp[i] = x[i] + h;
            let mut cp = vec![0.0; n_cons];
            p.constraints(&xp, &mut cp);
            for j in 0..n_cons {
                jac[j * n + i] = (cp[j] - cx[j]) / h * fr.width[i];
            }
        }
        let m = 2 * n + n_cons;
        let mut gm = vec![0.0; m * n];
        let mut h = vec![0.0; m];
        for i in 0..n {
            let z = x[i] / fr.width[i];
            let (zl, zh) = (fr.lo[i] / fr.width[i], fr.hi[i] / fr.width[i]);
            gm[i * n + i] = 1.0;
            h[i] = (zh - z).min(st.r).max(0.0);
            gm[(n + i) * n + i] = -1.0;
            h[n + i] = (z - zl).min(st.r).max(0.0);
        }
        for j in 0..n_cons {
            for i in 0..n {
                gm[(2 * n + j) * n + i] = jac[j * n + i];
            }
            h[2 * n + j] = -cx[j];
        }
        (gm, h)
    }

    /// Tries the step `d` (scaled) with predicted decrease `pred` and size `dn`.
    fn step<P: LocalProblem>(
        &self,
        p: &mut P,
        fr: &Frame<'_>,
        st: &mut State,
        d: &[f64],
        pred: f64,
        dn: f64,
    ) {
        let n = d.len();
        let xn: Vec<f64> = (0..n).map(|i| fr.along(&st.x, d, 1.0, i)).collect();
        let snew = p.evaluate(&xn);
        st.evals += 1;
        match snew {
            Some(sv) if (st.fx - sv.value) >= self.settings.eta * pred => {
                st.checks += 1;
                if p.accept(&xn) {
                    let gn = self.gradient(p, fr, &xn, &sv, st);
                    bfgs(&mut st.bm, d, &gn, &st.g);
                    st.x = xn;
                    st.fx = sv.value;
                    st.g = gn;
                    st.steps += 1;
                    if dn >= 0.9 * st.r {
                        st.r = (2.0 * st.r).min(1.0);
                    }
                } else {
                    self.cut_step(p, fr, st, d, dn);
                }
            }
            Some(_) => st.r = 0.5 * dn.min(st.r),
            None => self.cut_step(p, fr, st, d, dn),
        }
    }

    /// The full step `d` is inadmissible or breaks the invariant: the boundary of the admissible
    /// set cuts it. Try half and a quarter of it, then its coordinates one at a time, and move
    /// to the first that decreases `f` and keeps the invariant; else shrink the radius.
    fn cut_step<P: LocalProblem>(
        &self,
        p: &mut P,
        fr: &Frame<'_>,
        st: &mut State,
        d: &[f64],
        dn: f64,
    ) {
        let n = d.len();
        let tries = [(0.5, None), (0.25, None)].into_iter().chain(
            (0..n)
                .filter(|&i| d[i].abs() >= 1e-12)
                .map(|i| (1.0, Some(i))),
        );
        for (t, coordinate) in tries {
            if st.evals >= self.settings.max_evals {
                break;
            }
            let xt: Vec<f64> = match coordinate {
                None => (0..n).map(|i| fr.along(&st.x, d, t, i)).collect(),
                Some(i) => {
                    let mut xi = st.x.clone();
                    xi[i] = fr.along(&st.x, d, t, i);
                    xi
                }
            };
            st.evals += 1;
            let Some(sv) = p.evaluate(&xt).filter(|sv| sv.value < st.fx) else {
                continue;
            };
            st.checks += 1;
            if p.accept(&xt) {
                st.g = self.gradient(p, fr, &xt, &sv, st);
                st.x = xt;
                st.fx = sv.value;
                st.steps += 1;
                return;
            }
        }
        st.r = 0.5 * dn.min(st.r);
    }
}

impl Frame<'_> {
    /// Coordinate `i` of `x + t d` (d scaled), clamped into the box.
    fn along(&self, x: &[f64], d: &[f64], t: f64, i: usize) -> f64 {
        (x[i] + t * d[i] * self.width[i]).clamp(self.lo[i], self.hi[i])
    }
}

/// The BFGS update of the model `bm` on the scaled step `d` from gradient `g` to `gn`.
fn bfgs(bm: &mut [f64], d: &[f64], gn: &[f64], g: &[f64]) {
    let n = d.len();
    let y: Vec<f64> = gn.iter().zip(g).map(|(a, b)| a - b).collect();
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

    /// The Rosenbrock function and its gradient, counting evaluations.
    struct Rosenbrock {
        with_gradient: bool,
        evals: usize,
    }

    impl LocalProblem for Rosenbrock {
        fn evaluate(&mut self, x: &[f64]) -> Option<Sample> {
            self.evals += 1;
            let (a, b) = (x[0], x[1]);
            let value = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
            let gradient = self.with_gradient.then(|| {
                vec![
                    -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
                    200.0 * (b - a * a),
                ]
            });
            Some(Sample { value, gradient })
        }
    }

    #[test]
    fn uses_the_objectives_gradient_where_it_has_one() {
        // Rosenbrock on [-2, 2]^2 from (-1.2, 1): the minimum (1, 1); with the exact gradient
        // every evaluation is a step, with central differences each gradient costs 4 more
        let tq = TrustQp {
            settings: TrustQpSettings {
                max_evals: 2000,
                tol: 1e-7,
                ..Default::default()
            },
        };
        let mut runs = Vec::new();
        for with_gradient in [true, false] {
            let mut p = Rosenbrock {
                with_gradient,
                evals: 0,
            };
            let x0 = [-1.2, 1.0];
            let s0 = p.evaluate(&x0).unwrap();
            let r = tq.solve(&mut p, &x0, &s0, &[-2.0, -2.0], &[2.0, 2.0]);
            assert!(r.converged, "{r:?}");
            // central differences (step 4e-3) blur the valley's floor a little
            let tol = if with_gradient { 1e-4 } else { 1e-2 };
            assert!(
                (r.x[0] - 1.0).abs() < tol && (r.x[1] - 1.0).abs() < 2.0 * tol,
                "{r:?}"
            );
            assert_eq!(r.evals + 1, p.evals, "every evaluation counted");
            assert_eq!(r.exact_gradients > 0, with_gradient, "{r:?}");
            runs.push(r);
        }
        assert!(runs[0].evals < runs[1].evals, "{runs:?}");
    }

    #[test]
    fn a_step_the_invariant_refuses_is_stepped_back_from() {
        // (x-2)^2 + (y-2)^2 on [0, 3]^2; the invariant (checked at accepted points only) holds
        // for x <= 1: the search ends on the invariant's edge, near (1, 2)
        struct P {
            checks: usize,
        }
        impl LocalProblem for P {
            fn evaluate(&mut self, x: &[f64]) -> Option<Sample> {
                Some(Sample {
                    value: (x[0] - 2.0).powi(2) + (x[1] - 2.0).powi(2),
                    gradient: Some(vec![2.0 * (x[0] - 2.0), 2.0 * (x[1] - 2.0)]),
                })
            }
            fn accept(&mut self, x: &[f64]) -> bool {
                self.checks += 1;
                x[0] <= 1.0
            }
        }
        let mut p = P { checks: 0 };
        let tq = TrustQp {
            settings: TrustQpSettings {
                max_evals: 200,
                tol: 1e-4,
                ..Default::default()
            },
        };
        let x0 = [0.0, 0.0];
        let s0 = p.evaluate(&x0).unwrap();
        let r = tq.solve(&mut p, &x0, &s0, &[0.0, 0.0], &[3.0, 3.0]);
        assert!(r.x[0] <= 1.0 && r.x[0] > 0.95, "{r:?}");
        assert!((r.x[1] - 2.0).abs() < 0.05, "{r:?}");
        assert_eq!(r.checks, p.checks);
        assert!(r.checks > r.steps, "some step was refused: {r:?}");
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
