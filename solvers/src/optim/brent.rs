//! Bounded scalar minimisation by Brent's method (argmin's `BrentOpt`).

use std::cell::{Cell, RefCell};

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;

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

struct Wrapped<'a, F: Fn(f64) -> f64> {
    f: &'a F,
    evals: &'a Cell<usize>,
    history: &'a RefCell<Vec<(f64, f64)>>,
}

impl<F: Fn(f64) -> f64> CostFunction for Wrapped<'_, F> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> Result<f64, argmin::core::Error> {
        self.evals.set(self.evals.get() + 1);
        let v = (self.f)(*x);
        self.history.borrow_mut().push((*x, v));
        // Brent needs finite comparisons: map NaN to +inf.
        Ok(if v.is_nan() { f64::INFINITY } else { v })
    }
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
    let evals_cell = Cell::new(0);
    let history_cell = RefCell::new(Vec::new());
    let wrapped = Wrapped {
        f: &f,
        evals: &evals_cell,
        history: &history_cell,
    };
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
    let rel = (tol / (hi - lo).max(f64::MIN_POSITIVE)).clamp(1e-12, 0.5);
    let solver = BrentOpt::new(lo, hi).set_tolerance(rel.sqrt().min(1e-4), tol);
    let run = Executor::new(wrapped, solver)
        .configure(|s| s.max_iters(max_evals as u64))
        .run();
    let history = history_cell.borrow().clone();
    let evals = evals_cell.get();
    let best_hist = history
        .iter()
        .copied()
        .filter(|(_, v)| !v.is_nan())
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match run {
        Ok(res) => {
            let st = res.state();
            let (x, fx) = match (st.get_best_param(), best_hist) {
                (Some(&x), Some((hx, hv))) if hv < st.get_best_cost() => {
                    let _ = x;
                    (hx, hv)
                }
                (Some(&x), _) => (x, st.get_best_cost()),
                (None, Some(h)) => h,
                (None, None) => (0.5 * (lo + hi), f64::NAN),
            };
            let status = if st.get_iter() >= max_evals as u64 {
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
            // Brent never evaluates the end points: where it converged next to one (a minimum on
            // the boundary), evaluate it too.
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
        Err(_) => {
            let (x, fx) = best_hist.unwrap_or((0.5 * (lo + hi), f64::NAN));
            ScalarMin {
                x,
                fx,
                evals,
                status: ScalarStatus::Budget,
                history,
            }
        }
    }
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
