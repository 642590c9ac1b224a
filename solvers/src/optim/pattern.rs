//! Derivative-free local search over a box: compass (generalised pattern) search, for
//! objectives that are not smooth enough to differentiate (e.g. a settling-time term that jumps
//! when another peak enters its band).
//!
//! Torczon, "On the convergence of pattern search algorithms", SIAM J. Optim. 7(1), 1997;
//! Kolda, Lewis and Torczon, "Optimization by direct search", SIAM Review 45(3), 2003. Each poll
//! tries `x +- step * width_i e_i`, coordinate by coordinate (the last successful direction
//! first), and moves to the first point that decreases `f` and passes
//! [`LocalProblem::accept`]; points outside the box are clipped to it, points that break a smooth
//! constraint (`c_j > 0`) are skipped without evaluating `f` (an extreme barrier: along a
//! constraint that is not aligned with the axes the search may stop short of the constrained
//! minimum, since the coordinate directions do not span its tangent cone). After a
//! successful poll the step doubles (up to its initial size), after a failed one it halves; the
//! search stops when the step falls below `tol` (a fraction of each width) or the evaluation
//! budget is spent.

use super::problem::{LocalProblem, Sample};

/// Settings of [`PatternSearch`].
#[derive(Debug, Clone, PartialEq)]
pub struct PatternSettings {
    /// Initial step as a fraction of each bound's width (also the largest). Default 0.1.
    pub step: f64,
    /// Stop when the step (fraction of the widths) is below this. Default 1e-3.
    pub tol: f64,
    /// Evaluation budget of `f`. Default 60.
    pub max_evals: usize,
}

impl Default for PatternSettings {
    fn default() -> Self {
        PatternSettings {
            step: 0.1,
            tol: 1e-3,
            max_evals: 60,
        }
    }
}

/// The result of [`PatternSearch::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct PatternResult {
    /// Best accepted point.
    pub x: Vec<f64>,
    /// Its value.
    pub fx: f64,
    /// Evaluations of `f`.
    pub evals: usize,
    /// Successful polls (moves).
    pub steps: usize,
    /// Polls.
    pub polls: usize,
    /// Calls of [`LocalProblem::accept`].
    pub checks: usize,
    /// Whether it stopped on the step tolerance (else on the budget).
    pub converged: bool,
}

/// The compass search (holds only settings).
#[derive(Debug, Clone, Default)]
pub struct PatternSearch {
    /// Settings.
    pub settings: PatternSettings,
}

impl PatternSearch {
    /// Minimises `p` from an accepted `x0` whose sample is `s0`, inside `[lo, hi]`.
    pub fn solve<P: LocalProblem>(
        &self,
        p: &mut P,
        x0: &[f64],
        s0: &Sample,
        lo: &[f64],
        hi: &[f64],
    ) -> PatternResult {
        let s = &self.settings;
        let n = x0.len();
        let width: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| b - a).collect();
        let mut cons = vec![0.0; p.n_constraints()];
        let mut out = PatternResult {
            x: x0.to_vec(),
            fx: s0.value,
            evals: 0,
            steps: 0,
            polls: 0,
            checks: 0,
            converged: false,
        };
        let mut step = s.step;
        // directions 0..2n: +e_0, -e_0, +e_1, ...; the last success is polled first
        let mut first = 0usize;
        while out.evals < s.max_evals {
            if step < s.tol {
                out.converged = true;
                break;
            }
            out.polls += 1;
            let mut moved = false;
            for k in 0..2 * n {
                if out.evals >= s.max_evals {
                    break;
                }
                let dir = (first + k) % (2 * n);
                let (i, sign) = (dir / 2, if dir.is_multiple_of(2) { 1.0 } else { -1.0 });
                let mut y = out.x.clone();
                y[i] = (y[i] + sign * step * width[i]).clamp(lo[i], hi[i]);
                if y[i] == out.x[i] {
                    continue;
                }
                p.constraints(&y, &mut cons);
                if cons.iter().any(|c| c.is_nan() || *c > 0.0) {
                    continue;
                }
                out.evals += 1;
                let Some(sy) = p.evaluate(&y) else {
                    continue;
                };
                if sy.value < out.fx {
                    out.checks += 1;
                    if p.accept(&y) {
                        out.x = y;
                        out.fx = sy.value;
                        out.steps += 1;
                        first = dir;
                        moved = true;
                        break;
                    }
                }
            }
            step = if moved {
                (2.0 * step).min(s.step)
            } else {
                0.5 * step
            };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::problem::FnProblem;

    #[test]
    fn minimises_a_kinked_function_in_a_box_with_a_constraint() {
        // |x - 0.3| + 2 |y - 0.6| on [0, 1]^2 (not differentiable at its minimum), with
        // x <= 0.2 active: the minimum is at (0.2, 0.6), f = 0.1
        let mut p = FnProblem {
            f: |x: &[f64]| Some((x[0] - 0.3).abs() + 2.0 * (x[1] - 0.6).abs()),
            cons: |x: &[f64], out: &mut [f64]| out[0] = x[0] - 0.2,
            n: 1,
        };
        let ps = PatternSearch {
            settings: PatternSettings {
                max_evals: 400,
                tol: 1e-6,
                ..Default::default()
            },
        };
        let x0 = [0.0, 0.0];
        let r = ps.solve(&mut p, &x0, &Sample::value(1.5), &[0.0, 0.0], &[1.0, 1.0]);
        assert!(r.converged, "{r:?}");
        assert!(
            (r.x[0] - 0.2).abs() < 1e-5 && (r.x[1] - 0.6).abs() < 1e-5,
            "{r:?}"
        );
        assert!((r.fx - 0.1).abs() < 3e-5, "{r:?}");
        assert!(r.x[0] <= 0.2 + 1e-12);
    }

    #[test]
    fn the_invariant_is_checked_at_accepted_points_only_and_a_refusal_steps_back() {
        // (x - 2)^2 on [0, 3]; the invariant holds for x <= 1.5 only: the search stops at the
        // last accepted point below 1.5 and asks the invariant once per improving point
        struct P {
            asked: Vec<f64>,
        }
        impl LocalProblem for P {
            fn evaluate(&mut self, x: &[f64]) -> Option<Sample> {
                Some(Sample::value((x[0] - 2.0).powi(2)))
            }
            fn accept(&mut self, x: &[f64]) -> bool {
                self.asked.push(x[0]);
                x[0] <= 1.5
            }
        }
        let mut p = P { asked: Vec::new() };
        let ps = PatternSearch {
            settings: PatternSettings {
                max_evals: 200,
                tol: 1e-4,
                ..Default::default()
            },
        };
        let r = ps.solve(&mut p, &[0.0], &Sample::value(4.0), &[0.0], &[3.0]);
        assert!(r.x[0] <= 1.5 && r.x[0] > 1.49, "{r:?}");
        assert_eq!(r.checks, p.asked.len());
        assert!(r.checks < r.evals, "{r:?}");
        assert!(p.asked.iter().any(|&x| x > 1.5), "a refusal was exercised");
    }
}
