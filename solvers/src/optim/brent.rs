//! Bounded scalar minimisation by Brent's method: parabolic interpolation safeguarded by
//! golden-section steps (R. P. Brent, "Algorithms for minimization without derivatives",
//! Prentice-Hall 1973, ch. 5), driven with an evaluation budget.
//!
//! The iteration is that of argmin's `BrentOpt` (0.11) under its `Executor`, step for step and
//! operation for operation, so results are bit-identical to the argmin-driven search this
//! replaces (`tests/brent_argmin.rs` compares the two on random functions).

/// Why the scalar search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScalarStatus {
    /// Brent's tolerance was met.
    Converged,
    /// The evaluation budget ran out (best point so far returned).
    Budget,
    /// The interval was degenerate (`lo == hi`): the single point was evaluated.
    Degenerate,
}

/// The result of a scalar minimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarMin {
    /// Best point.
    pub x: f64,
    /// Its value.
    pub fx: f64,
    /// Function evaluations.
    pub evals: usize,
    /// Outcome.
    pub status: ScalarStatus,
    /// Every evaluated `(x, f(x))`, in order.
    pub history: Vec<(f64, f64)>,
}

/// Brent's state: the bracket `[a, b]`, the best point `x`, the second best `w`, the previous
/// `w` in `v`, and the last two steps.
struct Brent {
    /// Relative tolerance.
    eps: f64,
    /// Absolute tolerance.
    t: f64,
    a: f64,
    b: f64,
    v: f64,
    w: f64,
    x: f64,
    fv: f64,
    fw: f64,
    fx: f64,
    /// The step before the last.
    e: f64,
    /// The last step.
    d: f64,
}

/// `(3 - sqrt 5) / 2`, the golden-section fraction.
const GOLDEN: f64 = 0.381_966_011_250_105_1;

impl Brent {
    /// The first point, golden-section into `[a, b]`, evaluated.
    fn new(a: f64, b: f64, eps: f64, t: f64, cost: &mut impl FnMut(f64) -> f64) -> Self {
        let u = a + GOLDEN * (b - a);
        let f = cost(u);
        Brent {
            eps,
            t,
            a,
            b,
            v: u,
            w: u,
            x: u,
            fv: f,
            fw: f,
            fx: f,
            e: 0.0,
            d: 0.0,
        }
    }

    /// One iteration: `true` when converged (then nothing is evaluated).
    fn step(&mut self, cost: &mut impl FnMut(f64) -> f64) -> bool {
        let two = 2.0;
        let tol = self.eps * self.x.abs() + self.t;
        let m = (self.a + self.b) / two;
        if (self.x - m).abs() <= two * tol - (self.b - self.a) / two {
            return true;
        }
        let p = (self.x - self.v) * (self.x - self.v) * (self.fx - self.fw)
            - (self.x - self.w) * (self.x - self.w) * (self.fx - self.fv);
        let q = two
            * ((self.x - self.w) * (self.fx - self.fv) - (self.x - self.v) * (self.fx - self.fw));
        let (p, q) = if q >= 0.0 { (p, q) } else { (-p, -q) };
        self.d = if self.e.abs() <= tol
            || p < q * (self.a - self.x)
            || p > q * (self.b - self.x)
            || two * p.abs() >= q * self.e.abs()
        {
            // Golden-section step into the larger part.
            self.e = if self.x < m { self.b } else { self.a } - self.x;
            GOLDEN * self.e
        } else {
            // Parabolic step, not too close to a or b.
            self.e = self.d;
            let d = p / q;
            if self.x + d - self.a < two * tol || self.b - self.x - d < two * tol {
                (m - self.x).signum() * tol
            } else {
                d
            }
        };
        // Not too close to x either.
        let u = self.x
            + if self.d.abs() >= tol {
                self.d
            } else {
                self.d.signum() * tol
            };
        let fu = cost(u);
        self.accept(u, fu);
        false
    }

    /// Narrows the bracket with the new point `(u, fu)`.
    fn accept(&mut self, u: f64, fu: f64) {
        if fu <= self.fx {
            if u < self.x {
                self.b = self.x;
            } else {
                self.a = self.x;
            }
            (self.v, self.fv) = (self.w, self.fw);
            (self.w, self.fw) = (self.x, self.fx);
            (self.x, self.fx) = (u, fu);
        } else {
            if u < self.x {
                self.a = u;
            } else {
                self.b = u;
            }
            if fu <= self.fw || self.w == self.x {
                (self.v, self.fv) = (self.w, self.fw);
                (self.w, self.fw) = (u, fu);
            } else if fu <= self.fv || self.v == self.x || self.v == self.w {
                (self.v, self.fv) = (u, fu);
            }
        }
    }
}

/// The best point so far as argmin's `IterState` keeps it: replaced by a strictly lower cost,
/// or by an infinite one of the same sign when the best is infinite too.
#[derive(Clone, Copy)]
struct Best {
    x: Option<f64>,
    fx: f64,
}

impl Best {
    fn update(&mut self, x: f64, fx: f64) {
        if fx < self.fx
            || (fx.is_infinite()
                && self.fx.is_infinite()
                && fx.is_sign_positive() == self.fx.is_sign_positive())
        {
            self.x = Some(x);
            self.fx = fx;
        }
    }
}

/// Brent's iterations until convergence, at most `max_iters` after the first evaluation, or a
/// best value of `-inf`: the best point and the iterations done.
fn iterate(
    brent: &mut Brent,
    max_iters: usize,
    cost: &mut impl FnMut(f64) -> f64,
) -> (Best, usize) {
    let mut best = Best {
        x: None,
        fx: f64::INFINITY,
    };
    best.update(brent.x, brent.fx);
    let mut iters = 0;
    while iters < max_iters && best.fx > f64::NEG_INFINITY {
        let converged = brent.step(cost);
        best.update(brent.x, brent.fx);
        iters += 1;
        if converged {
            break;
        }
    }
    (best, iters)
}

/// Minimises `f` on `[lo, hi]` with Brent's method to tolerance `tol` on `x` (absolute), with at
/// most `max_evals` evaluations. `f` may return `+inf` for infeasible points. Never panics.
pub fn brent_minimise<F: Fn(f64) -> f64>(
    f: F,
    lo: f64,
    hi: f64,
    tol: f64,
    max_evals: usize,
) -> ScalarMin {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    if hi - lo <= tol.max(f64::EPSILON * hi.abs().max(1.0))
        || hi.is_nan()
        || lo.is_nan()
        || max_evals == 0
    {
        let x = 0.5 * (lo + hi);
        let fx = if max_evals == 0 { f64::NAN } else { f(x) };
        return ScalarMin {
            x,
            fx,
            evals: usize::from(max_evals > 0),
            status: ScalarStatus::Degenerate,
            history: vec![(x, fx)],
        };
    }
    let mut history = Vec::new();
    let mut cost = |x: f64| {
        let v = f(x);
        history.push((x, v));
        // Brent needs finite comparisons: NaN counts as +inf.
        if v.is_nan() { f64::INFINITY } else { v }
    };
    let rel = (tol / (hi - lo).max(f64::MIN_POSITIVE)).clamp(1e-12, 0.5);
    let mut brent = Brent::new(lo, hi, rel.sqrt().min(1e-4), tol, &mut cost);
    let (best, iters) = iterate(&mut brent, max_evals, &mut cost);
    let evals = history.len();
    let best_hist = history
        .iter()
        .copied()
        .filter(|(_, v)| !v.is_nan())
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let (x, fx) = match (best.x, best_hist) {
        (Some(_), Some((hx, hv))) if hv < best.fx => (hx, hv),
        (Some(x), _) => (x, best.fx),
        (None, Some(h)) => h,
        (None, None) => (0.5 * (lo + hi), f64::NAN),
    };
    let status = if iters >= max_evals {
        ScalarStatus::Budget
    } else {
        ScalarStatus::Converged
    };
    let mut out = ScalarMin {
        x,
        fx,
        evals,
        status,
        history,
    };
    // Brent never evaluates the end points: where it converged next to one (a minimum on the
    // boundary), evaluate it too.
    for e in [lo, hi] {
        if (out.x - e).abs() < 0.05 * (hi - lo) && (out.x - e).abs() > 0.0 {
            let v = f(e);
            out.evals += 1;
            out.history.push((e, v));
            if v < out.fx {
                out.x = e;
                out.fx = v;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_parabola() {
        let r = brent_minimise(|x| (x - 1.234).powi(2) + 3.0, 0.0, 5.0, 1e-6, 100);
        assert!((r.x - 1.234).abs() < 1e-5, "{r:?}");
        assert!((r.fx - 3.0).abs() < 1e-10);
        assert_eq!(r.status, ScalarStatus::Converged);
        assert!(r.evals < 40, "{}", r.evals);
    }

    #[test]
    fn minimum_at_the_boundary() {
        let r = brent_minimise(|x| -x, 0.0, 2.0, 1e-6, 100);
        assert!((r.x - 2.0).abs() < 1e-4, "{r:?}");
    }

    #[test]
    fn budget_is_respected_and_infinite_values_are_tolerated() {
        let r = brent_minimise(
            |x| {
                if x > 1.5 {
                    f64::INFINITY
                } else {
                    (x - 1.0).powi(2)
                }
            },
            0.0,
            3.0,
            1e-9,
            8,
        );
        assert!(r.evals <= 9, "{}", r.evals);
        assert!(r.fx.is_finite());
    }
}
