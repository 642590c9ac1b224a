//! The scalar search (`solvers::optim::brent_minimise`, an own implementation of Brent's
//! method) against the argmin-driven search it replaced (argmin 0.11's `BrentOpt` under its
//! `Executor`, the code as it was): bit-identical evaluations, best point and status on random
//! functions, intervals, tolerances and budgets, with infinite and NaN regions.

use std::cell::{Cell, RefCell};

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use solvers::optim::{ScalarMin, ScalarStatus, brent_minimise};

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
pub fn argmin_brent_minimise<F: Fn(f64) -> f64>(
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

fn bits(r: &ScalarMin) -> (u64, u64, usize, ScalarStatus, Vec<(u64, u64)>) {
    (
        r.x.to_bits(),
        r.fx.to_bits(),
        r.evals,
        r.status,
        r.history
            .iter()
            .map(|(x, v)| (x.to_bits(), v.to_bits()))
            .collect(),
    )
}

#[test]
fn brent_equals_argmin_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut budgets = 0;
    for case in 0..2000 {
        let c = rng.random_range(-3.0..3.0);
        let a = rng.random_range(0.1..5.0);
        let w = rng.random_range(0.0..8.0);
        let kind = case % 5;
        let f = move |x: f64| match kind {
            0 => a * (x - c).powi(2) + 1.0,
            1 => (x - c).powi(4) - a * x + (w * x).sin(),
            2 => -(x - c).abs().sqrt() * a,
            3 => {
                if x > c {
                    f64::INFINITY
                } else {
                    (x - 0.5 * c).powi(2)
                }
            }
            _ => {
                if (x - c).abs() < 0.1 {
                    f64::NAN
                } else {
                    (w * x).cos() + 0.1 * x * x
                }
            }
        };
        let lo = rng.random_range(-5.0..0.0);
        let hi = lo + rng.random_range(1e-3..10.0);
        let tol = 10f64.powf(rng.random_range(-10.0..-1.0));
        let max_evals = rng.random_range(1..60);
        let mine = brent_minimise(f, lo, hi, tol, max_evals);
        let theirs = argmin_brent_minimise(f, lo, hi, tol, max_evals);
        assert_eq!(
            bits(&mine),
            bits(&theirs),
            "case {case}: {mine:?} vs {theirs:?}"
        );
        budgets += usize::from(mine.status == ScalarStatus::Budget);
    }
    // Both outcomes are exercised.
    assert!(budgets > 100 && budgets < 1900, "{budgets}");
}

#[test]
fn golden_fraction_is_argmins() {
    let r = brent_minimise(|x| x, 0.0, 1.0, 1e-3, 1);
    assert_eq!(
        r.history[0].0.to_bits(),
        ((3f64 - 5f64.sqrt()) / 2f64).to_bits()
    );
}
