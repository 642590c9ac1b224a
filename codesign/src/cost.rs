//! The cost J of eq (6): `J = int_0^T (e^T Gamma e + u^T gamma u) dt + eta * t_settle`,
//! `e = x - x*`.
//!
//! The quadratic integral is exact for linear loops ([`WindowModel`]: Van Loan's integral over
//! every output interval, from the trial's samples), integrated with the state by the
//! integrator for nonlinear loops ([`crate::sim::Trial::integral`]), and the trapezoid rule on
//! the samples only where neither exists (a recorded trajectory). The settling time is located
//! between samples (the `settle` module): on the exact solution for linear loops, on a cubic
//! Hermite interpolant of the samples otherwise, so that it moves continuously with the
//! parameters.
//!
//! With [`Horizon::Infinite`] the integral runs to infinity: the simulated window plus the
//! *tail* `z(T)^T P z(T)` of the free response after it ([`Tail`]), `z = x - x_ss`, with `P`
//! from the Lyapunov equation of the closed loop (continuous feedback:
//! `Acl^T P + P Acl + Gamma + K^T gamma K = 0`; sampled feedback: the Stein equation of the
//! sampled loop with Van Loan's exact cost of each hold interval). The tail is exact for linear
//! loops (no forcing after `T`, no sensor noise in the continuation) and an approximation from
//! the linearisation for nonlinear plants, refused when the trial ends far from the equilibrium.

mod settle;
mod window;
mod window_gradient;
mod window_rows;

pub use window::{LinearLoop, Weights, WindowCost, WindowModel, generator};
pub use window_gradient::{HeldInput, WindowDirection, WindowGradient};

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::sim::{CostIntegral, Disturbance};

/// Over what time J is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Horizon {
    /// The simulated window `[0, T]` (the paper's).
    #[default]
    Simulation,
    /// `[0, inf)`: the window plus the exact (linear) or linearised (nonlinear) tail.
    Infinite,
}

/// A trial ending within this fraction of its peak deviation may take the linearised tail.
pub const TAIL_NEAR: f64 = 0.1;

/// How a tail was formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TailKind {
    /// A linear loop: exact.
    Exact,
    /// A nonlinear loop: from its linearisation at the equilibrium (an approximation).
    Linearised,
}

/// The free response's cost after the window: `z^T P z`, `z = x(T) - x_ss`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tail {
    /// `P` (`n x n`).
    pub p: DMatrix<f64>,
    /// The loop's steady state.
    pub x_ss: Vec<f64>,
    /// Exact or linearised.
    pub kind: TailKind,
}

impl Tail {
    /// The tail from end state `x_end`, or why it is refused: for a linearised tail, the trial
    /// must have come within [`TAIL_NEAR`] of its peak deviation from the steady state.
    pub fn cost(&self, x_end: &[f64], peak: f64) -> Result<f64, TailRefusal> {
        let n = self.x_ss.len();
        let z: Vec<f64> = (0..n).map(|i| x_end[i] - self.x_ss[i]).collect();
        if self.kind == TailKind::Linearised {
            let end = z.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if end > TAIL_NEAR * peak {
                return Err(TailRefusal::TooFar { end, peak });
            }
        }
        let mut acc = 0.0;
        for i in 0..n {
            for j in 0..n {
                acc += z[i] * self.p[(i, j)] * z[j];
            }
        }
        Ok(acc)
    }
}

/// Why the infinite-horizon tail of a trial cannot be formed (with `horizon = "infinite"`, the
/// trial's failure reason).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TailRefusal {
    /// The candidate's loop cannot be formed (its adaptation or discretisation failed).
    #[error("infinite horizon: the loop cannot be formed")]
    NoLoop,
    /// The linearised closed loop is unstable.
    #[error(
        "infinite horizon: the linearised closed loop is unstable (spectral abscissa {spectral_abscissa:.4e}): J grows without bound"
    )]
    Unstable {
        /// Its spectral abscissa (1/s).
        spectral_abscissa: f64,
    },
    /// `Acl x + d = 0` has no solution.
    #[error("infinite horizon: the closed loop has no steady state")]
    NoSteadyState,
    /// The steady state has a nonzero cost rate: J grows without bound.
    #[error(
        "infinite horizon: the loop settles at a cost rate of {rate:.4e} per second (an offset \
         from the reference or a nonzero input), so J grows without bound: use horizon = \"simulation\""
    )]
    CostRate {
        /// The cost rate at the steady state (per second).
        rate: f64,
    },
    /// The Lyapunov or Stein equation of `P` failed.
    #[error("infinite horizon: {0}")]
    Lyapunov(solvers::riccati::RiccatiError),
    /// Van Loan's hold-interval cost of a sampled loop failed.
    #[error("infinite horizon: {0}")]
    HoldCost(solvers::ode::OdeError),
    /// A nonlinear loop's trial ends too far from the equilibrium for the linearised tail.
    #[error(
        "infinite horizon: the trial ends {end:.3e} from the equilibrium (max |x - x_ss|), \
         over {pct:.0} % of its peak deviation {peak:.3e}: too far for the linearised tail \
         (lengthen simulation.horizon or use horizon = \"simulation\")",
        pct = 100.0 * TAIL_NEAR
    )]
    TooFar {
        /// max |x(T) - x_ss|.
        end: f64,
        /// The trial's peak deviation from the steady state.
        peak: f64,
    },
}

/// When a trial counts as settled: every listed state's error stays inside its band from
/// `t_settle` on.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleRule {
    /// State indices.
    pub states: Vec<usize>,
    /// Band half-width (a fraction of each state's peak |error| when `relative`).
    pub band: f64,
    /// Whether `band` is relative to the peak.
    pub relative: bool,
}

/// The cost's weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Cost {
    /// Gamma (`n x n`).
    pub gamma_x: DMatrix<f64>,
    /// gamma (`m x m`).
    pub gamma_u: DMatrix<f64>,
    /// eta.
    pub eta: f64,
    /// Settling rule; `None` means "the studied DoF's position, 2 % of its peak".
    pub settle: Option<SettleRule>,
    /// x*.
    pub reference: Vec<f64>,
    /// Window or infinite.
    pub horizon: Horizon,
    /// eta_w: the weight of the total positive work of the inputs
    /// ([`crate::sim::InputStats::positive_work`]) added to J along a task.
    pub work_weight: f64,
}

/// A sampled trajectory: states `x` (`rows x n`, row-major) and inputs `u` (`rows x m`) on a
/// grid of step `dt`, with the cost its integrator integrated, if any.
#[derive(Debug, Clone, Copy)]
pub struct Trajectory<'a> {
    /// The integrated cost (a nonlinear loop's trial).
    pub integral: Option<CostIntegral>,
    /// States.
    pub x: &'a [f64],
    /// Inputs.
    pub u: &'a [f64],
    /// Number of states.
    pub n: usize,
    /// Number of inputs.
    pub m: usize,
    /// Output step (s).
    pub dt: f64,
}

/// Per-trial figures of merit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialCost {
    /// J (over the configured horizon).
    pub j: f64,
    /// J over the simulated window alone.
    pub j_window: f64,
    /// The tail after the window (`null` where it cannot be formed: an unstable or nonlinear
    /// loop far from equilibrium, a steady state with a nonzero cost rate).
    pub j_tail: Option<f64>,
    /// State part `int e^T Gamma e dt`.
    pub j_state: f64,
    /// Input part `int u^T gamma u dt`.
    pub j_input: f64,
    /// RMS of the input (all channels, `sqrt(mean |u|^2)`).
    pub rms_u: f64,
    /// Settling time (s); the horizon if never settled.
    pub t_settle: f64,
    /// Whether it settled before the horizon.
    pub settled: bool,
}

/// A linear loop's exact window model with the disturbance a trial ran under.
#[derive(Debug, Clone, Copy)]
pub struct ExactWindow<'a> {
    /// The candidate's model.
    pub model: &'a WindowModel,
    /// The trial's disturbance.
    pub disturbance: &'a Disturbance,
}

impl Cost {
    /// The cost's weights as a window model takes them.
    pub fn weights(&self) -> Weights<'_> {
        Weights {
            gamma_x: &self.gamma_x,
            gamma_u: &self.gamma_u,
            reference: &self.reference,
        }
    }

    /// The running cost a nonlinear loop integrates.
    pub fn running(&self) -> crate::sim::RunningCost {
        crate::sim::RunningCost {
            gamma_x: self.gamma_x.clone(),
            gamma_u: self.gamma_u.clone(),
            reference: self.reference.clone(),
        }
    }

    /// Evaluates the cost of a trajectory, with `default_settle` the states used when no rule
    /// was given, `tail` the loop's tail model and `exact` its window model (linear loops). An
    /// infinite horizon without a usable tail is an error (the trial's reason).
    pub fn evaluate(
        &self,
        tr: &Trajectory<'_>,
        default_settle: &[usize],
        tail: Result<&Tail, &TailRefusal>,
        exact: Option<ExactWindow<'_>>,
    ) -> Result<TrialCost, TailRefusal> {
        let Trajectory { x, u, n, m, .. } = *tr;
        let rows = x.len() / n;
        let (js, ju) = self.quadratic(tr, exact);
        let usq: f64 = u[..rows * m].iter().map(|v| v * v).sum();
        let rms_u = (usq / rows.max(1) as f64).sqrt();
        let (t_settle, settled) = self.settling(tr, default_settle, exact);
        let j_window = js + ju + self.eta * t_settle;
        let tail_cost = tail.map(|t| {
            let peak = (0..rows)
                .map(|k| {
                    (0..n)
                        .map(|i| (x[k * n + i] - t.x_ss[i]).abs())
                        .fold(0.0, f64::max)
                })
                .fold(0.0, f64::max);
            t.cost(&x[rows.saturating_sub(1) * n..rows * n], peak)
        });
        let j = match self.horizon {
            Horizon::Simulation => j_window,
            Horizon::Infinite => match &tail_cost {
                Ok(Ok(t)) => j_window + t,
                Ok(Err(e)) => return Err(e.clone()),
                Err(why) => return Err((*why).clone()),
            },
        };
        Ok(TrialCost {
            j,
            j_window,
            j_tail: tail_cost.ok().and_then(Result::ok),
            j_state: js,
            j_input: ju,
            rms_u,
            t_settle,
            settled,
        })
    }
}

impl Cost {
    /// The quadratic parts `(int e'Gamma e, int u'gamma u)`: integrated, exact, or trapezoid.
    fn quadratic(&self, tr: &Trajectory<'_>, exact: Option<ExactWindow<'_>>) -> (f64, f64) {
        if let Some(c) = tr.integral {
            return (c.state, c.input);
        }
        let Trajectory { x, u, n, m, dt, .. } = *tr;
        let rows = x.len() / n;
        if let Some(w) = exact
            && let Ok(c) = w.model.cost(x, u, rows, w.disturbance)
        {
            return (c.state, c.input);
        }
        let mut e = vec![0.0; n];
        let gx = &self.gamma_x;
        let gu = &self.gamma_u;
        let diag_x = is_diagonal(gx);
        let diag_u = is_diagonal(gu);
        let mut js = 0.0;
        let mut ju = 0.0;
        for k in 0..rows {
            let w = if k == 0 || k + 1 == rows { 0.5 } else { 1.0 };
            let xr = &x[k * n..(k + 1) * n];
            for i in 0..n {
                e[i] = xr[i] - self.reference[i];
            }
            let ur = &u[k * m..(k + 1) * m];
            js += w * quad(gx, &e, diag_x);
            ju += w * quad(gu, ur, diag_u);
        }
        (js * dt, ju * dt)
    }

    /// The settling time and whether the trial settled: the last time any listed state's error
    /// leaves its band, located between samples ([`settle`]).
    fn settling(
        &self,
        tr: &Trajectory<'_>,
        default_settle: &[usize],
        exact: Option<ExactWindow<'_>>,
    ) -> (f64, bool) {
        let Trajectory { x, n, dt, .. } = *tr;
        let rows = x.len() / n;
        let (states, band, relative) = match &self.settle {
            Some(r) => (r.states.as_slice(), r.band, r.relative),
            None => (default_settle, 0.02, true),
        };
        let horizon = (rows.saturating_sub(1)) as f64 * dt;
        let mut t_settle = 0.0f64;
        for &s in states {
            let r = self.reference[s];
            let peak = (0..rows)
                .map(|k| (x[k * n + s] - r).abs())
                .fold(0.0, f64::max);
            let lim = if relative { band * peak } else { band };
            let Some(k) = (0..rows).rev().find(|&k| (x[k * n + s] - r).abs() > lim) else {
                continue;
            };
            if k + 1 >= rows {
                return (horizon, false);
            }
            let t = settle::crossing(tr, s, r, lim, k, exact);
            t_settle = t_settle.max(t);
        }
        (t_settle, true)
    }
}

fn is_diagonal(m: &DMatrix<f64>) -> bool {
    (0..m.nrows()).all(|i| (0..m.ncols()).all(|j| i == j || m[(i, j)] == 0.0))
}

#[inline]
fn quad(w: &DMatrix<f64>, v: &[f64], diag: bool) -> f64 {
    if diag {
        v.iter().enumerate().map(|(i, x)| w[(i, i)] * x * x).sum()
    } else {
        let mut s = 0.0;
        for i in 0..v.len() {
            for j in 0..v.len() {
                s += v[i] * w[(i, j)] * v[j];
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_cost_of_an_exponential_matches_the_closed_form() {
        // x(t) = e^{-t}, u = 0: int_0^T x^2 = (1 - e^{-2T}) / 2
        let dt = 1e-3;
        let x: Vec<f64> = (0..=4000).map(|k| (-(k as f64) * dt).exp()).collect();
        let u = vec![0.0; x.len()];
        let c = Cost {
            gamma_x: DMatrix::identity(1, 1),
            gamma_u: DMatrix::identity(1, 1),
            eta: 0.0,
            settle: Some(SettleRule {
                states: vec![0],
                band: 0.02,
                relative: true,
            }),
            reference: vec![0.0],
            horizon: Horizon::Simulation,
            work_weight: 0.0,
        };
        let tr = Trajectory {
            x: &x,
            u: &u,
            n: 1,
            m: 1,
            dt,
            integral: None,
        };
        let r = c
            .evaluate(&tr, &[0], Err(&TailRefusal::NoLoop), None)
            .unwrap();
        let exact = (1.0 - (-8.0f64).exp()) / 2.0;
        assert!((r.j - exact).abs() < 1e-6, "{} vs {exact}", r.j);
        // settles when e^{-t} < 0.02: t = ln 50, located between samples by the cubic
        // Hermite interpolant (error O(dt^4))
        assert!((r.t_settle - 50f64.ln()).abs() < 1e-9, "{}", r.t_settle);
        assert!(r.settled);
    }
}
