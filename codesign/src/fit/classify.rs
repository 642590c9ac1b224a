//! Steps 1-2: fit every family to a portrait and decide its class.

use num_complex::Complex64;
use serde::Serialize;
use serde_json::{Map, Value, json};

use super::core::{FamilyRun, Frame, crossing_frequency, fit_families, ranking};
use super::error::FitError;
use super::family::{Family, Hints, template};
use super::fitter::{Stage, evaluate};
use super::linear_model::{LinearModel, fit_linear_model};
use super::settings::{DecisionRule, FitSettings};
use super::window::window_start;

/// One DoF's trajectory: times, position and velocity (borrowed, equal lengths).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Portrait<'a> {
    /// Sample times, strictly increasing (s).
    pub t: &'a [f64],
    /// Position `q(t)`.
    pub q: &'a [f64],
    /// Velocity `qdot(t)`.
    pub qdot: &'a [f64],
}

impl<'a> Portrait<'a> {
    /// A portrait from three equally long series.
    pub fn new(t: &'a [f64], q: &'a [f64], qdot: &'a [f64]) -> Self {
        Self { t, q, qdot }
    }

    /// Checks lengths, finiteness and increasing time.
    pub fn validate(&self) -> Result<(), FitError> {
        let (nt, nq, nd) = (self.t.len(), self.q.len(), self.qdot.len());
        if nt != nq || nt != nd {
            return Err(FitError::LengthMismatch {
                t: nt,
                q: nq,
                qdot: nd,
            });
        }
        for (column, v) in [("t", self.t), ("q", self.q), ("qdot", self.qdot)] {
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(FitError::NonFinite { column, index });
            }
        }
        if let Some(i) = self.t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(FitError::TimeNotIncreasing {
                index: i + 1,
                t: self.t[i + 1],
            });
        }
        Ok(())
    }
}

/// The fit of one family.
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyFit {
    /// The family.
    pub family: Family,
    /// `C` of eq (5) (in normalised units when [`FitSettings::normalise`] is on).
    pub cost: f64,
    /// Named parameters in the paper's form; amplitudes in data units.
    pub params: Vec<(&'static str, f64)>,
    /// The two eigenvalues of the fitted template.
    pub eigenvalues: [Complex64; 2],
    /// Whether the fitted template decays (a centre counts as stable, marginally).
    pub stable: bool,
    /// Whether the final Levenberg-Marquardt run met a convergence test.
    pub converged: bool,
    /// Cost evaluations spent on this family (all variants and starts).
    pub evaluations: usize,
    /// Levenberg-Marquardt iterations spent on this family.
    pub iterations: usize,
    /// Number of parameters (nonlinear plus amplitudes), as charged by the decision rule.
    pub n_params: usize,
    /// The decision rule's score (lower is better; `C` itself for `argmin`).
    pub score: f64,
    pub(crate) theta: Vec<f64>,
    pub(crate) c: Vec<f64>,
    pub(crate) t0: f64,
    pub(crate) scale: f64,
}

impl FamilyFit {
    /// The fit of a family run with its reported cost and score (`t0`: window start time,
    /// `scale`: normalisation divisor).
    pub(crate) fn new(run: &FamilyRun, cost: f64, score: f64, t0: f64, scale: f64) -> Self {
        let r = &run.fit;
        let tpl = template(run.family);
        let c_data: Vec<f64> = r.c.iter().map(|c| c * scale).collect();
        let eigenvalues = tpl.eigenvalues(&r.theta);
        FamilyFit {
            family: run.family,
            cost,
            params: tpl.params(&r.theta, &c_data),
            eigenvalues,
            stable: is_stable(&eigenvalues, run.family),
            converged: r.status.is_converged(),
            evaluations: run.evaluations,
            iterations: run.iterations,
            n_params: tpl.n_nonlinear() + tpl.n_linear(),
            score,
            theta: r.theta.clone(),
            c: r.c.clone(),
            t0,
            scale,
        }
    }

    /// Value of a named parameter.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }

    /// The fitted template `(qhat, qhatdot)` at absolute times `t`, in data units (time in the
    /// template runs from the window start), e.g. for overlay figures.
    pub fn evaluate(&self, t: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let rel: Vec<f64> = t.iter().map(|v| v - self.t0).collect();
        let (mut q, mut qd) = evaluate(template(self.family), &self.theta, &self.c, &rel);
        for v in q.iter_mut().chain(qd.iter_mut()) {
            *v *= self.scale;
        }
        (q, qd)
    }
}

/// The window that was fitted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WindowInfo {
    /// Index of the first sample in the portrait.
    pub start_index: usize,
    /// Its time (templates run from here).
    pub start_time: f64,
    /// Last time.
    pub end_time: f64,
    /// Samples in the window.
    pub samples: usize,
    /// Whether the grid is uniform (recurrences used).
    pub uniform: bool,
    /// Resolved lowest frequency of spiral and centre (rad/s).
    pub w_min: f64,
    /// Resolved smallest rate separation of node and saddle (1/s).
    pub delta: f64,
    /// The normalisation divisor (1 without normalisation).
    pub scale: f64,
}

impl WindowInfo {
    /// The window of `frame`, starting at sample `start` (`t`: the window's times).
    pub(crate) fn new(start: usize, t: &[f64], frame: &Frame) -> Self {
        WindowInfo {
            start_index: start,
            start_time: t[0],
            end_time: t[frame.n - 1],
            samples: frame.n,
            uniform: frame.grid.step.is_some(),
            w_min: frame.scales.w_min,
            delta: frame.scales.delta,
            scale: frame.scale,
        }
    }
}

/// Result of [`classify`].
#[derive(Debug, Clone, PartialEq)]
pub struct Classification {
    /// One fit per selected family, in [`Family::ALL`] order.
    pub fits: Vec<FamilyFit>,
    /// The decided class.
    pub best: Family,
    /// Whether the decided fit is stable.
    pub stable: bool,
    /// Which rule decided (`bic`, `aic` or `argmin`).
    pub rule: DecisionRule,
    /// The runner-up under the rule, and its score margin (0 with a single family).
    pub runner_up: Option<(Family, f64)>,
    /// Plain `argmin C`, the paper's rule.
    pub paper_argmin: Family,
    /// The linear model `qdd = alpha q + beta qdot` and its eigenvalue class.
    pub linear_model: LinearModel,
    /// Whether the decided class equals the linear model's class.
    pub agree: bool,
    /// The fitted window.
    pub window: WindowInfo,
}

impl Classification {
    /// `C` of a family (`f64::INFINITY` if it was not fitted).
    pub fn cost(&self, f: Family) -> f64 {
        self.fit(f).map_or(f64::INFINITY, |x| x.cost)
    }

    /// The fit of a family, if it was selected.
    pub fn fit(&self, f: Family) -> Option<&FamilyFit> {
        self.fits.iter().find(|x| x.family == f)
    }

    /// The decided family's fit.
    pub fn best_fit(&self) -> &FamilyFit {
        self.fit(self.best).expect("the decided family was fitted")
    }

    /// JSON with sorted keys: `best`, `stable`, `rule`, `paper_argmin`, `agree`, `costs`,
    /// `params`, `eigenvalues` (`[re, im]` pairs), `converged`, `scores`, `evaluations`,
    /// `linear_model`, `window`, `runner_up`.
    pub fn to_json(&self) -> Value {
        let per = |f: &dyn Fn(&FamilyFit) -> Value| {
            let mut m = Map::new();
            for x in &self.fits {
                m.insert(x.family.name().to_string(), f(x));
            }
            Value::Object(m)
        };
        json!({
            "best": self.best.name(),
            "stable": self.stable,
            "rule": self.rule.name(),
            "paper_argmin": self.paper_argmin.name(),
            "agree": self.agree,
            "runner_up": self.runner_up.map(|(f, m)| json!({"family": f.name(), "margin": m})),
            "costs": per(&|x| json!(x.cost)),
            "scores": per(&|x| json!(x.score)),
            "params": per(&|x| {
                let mut m = Map::new();
                for (n, v) in &x.params {
                    m.insert(n.to_string(), json!(v));
                }
                Value::Object(m)
            }),
            "eigenvalues": per(&|x| eigen_json(&x.eigenvalues)),
            "stable_fit": per(&|x| json!(x.stable)),
            "converged": per(&|x| json!(x.converged)),
            "evaluations": per(&|x| json!(x.evaluations)),
            "linear_model": serde_json::to_value(&self.linear_model).unwrap_or(Value::Null),
            "window": serde_json::to_value(self.window).unwrap_or(Value::Null),
        })
    }
}

fn eigen_json(ev: &[Complex64; 2]) -> Value {
    json!([[ev[0].re, ev[0].im], [ev[1].re, ev[1].im]])
}

/// Serialises eigenvalues as `[[re, im], [re, im]]`.
pub(crate) fn ser_eigen<S: serde::Serializer>(
    ev: &[Complex64; 2],
    s: S,
) -> Result<S::Ok, S::Error> {
    [[ev[0].re, ev[0].im], [ev[1].re, ev[1].im]].serialize(s)
}

fn is_stable(ev: &[Complex64; 2], family: Family) -> bool {
    family == Family::Centre || ev.iter().all(|e| e.re < 0.0)
}

/// Fits every selected family to the portrait's window and decides the class (steps 1-2).
///
/// Deterministic: the result does not depend on [`FitSettings::parallel`] or the thread count.
pub fn classify(p: &Portrait, s: &FitSettings) -> Result<Classification, FitError> {
    s.validate()?;
    p.validate()?;
    let start = window_start(p.t, p.qdot, s.window)?;
    let (t, q, qd) = (&p.t[start..], &p.q[start..], &p.qdot[start..]);
    let frame = Frame::new(t, q, s)?;
    let (n, scale) = (frame.n, frame.scale);
    let qs: Vec<f64> = q.iter().map(|v| v / scale).collect();
    let qds: Vec<f64> = qd.iter().map(|v| v / scale).collect();
    let (w_min, delta) = (frame.scales.w_min, frame.scales.delta);
    let fine = Stage::new(frame.grid.clone(), &qs, &qds);
    let linear_model = fit_linear_model(&frame.grid.t, &qs, &qds, &fine.w()[..n], w_min, delta);
    let peak = qs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let w_cross = crossing_frequency(&frame.grid.t, &qs, 0.03 * peak);
    let hints = Hints {
        eigenvalues: Some(linear_model.eigenvalues),
        w_crossings: w_cross,
    };
    let runs = fit_families(&frame, s, &hints, &fine, 0);
    let energy = fine
        .y()
        .iter()
        .zip(fine.w())
        .map(|(y, w)| w * y * y)
        .sum::<f64>();
    let floor = s.noise_floor * energy;
    let rows = (2 * n) as f64;
    let fits: Vec<FamilyFit> = runs
        .iter()
        .map(|run| {
            let r = &run.fit;
            let tpl = template(run.family);
            let k = tpl.n_nonlinear() + tpl.n_linear();
            let fit_term = rows * (r.cost + floor).ln();
            let score = match s.rule {
                DecisionRule::Bic => fit_term + k as f64 * rows.ln(),
                DecisionRule::Aic => fit_term + 2.0 * k as f64,
                DecisionRule::Argmin => r.cost,
            };
            let score = if score.is_nan() { f64::INFINITY } else { score };
            FamilyFit::new(run, r.cost, score, t[0], scale)
        })
        .collect();
    let (best, runner_up, paper_argmin, stable) = decide(&fits);
    let agree = linear_model.class == best;
    Ok(Classification {
        fits,
        best,
        stable,
        rule: s.rule,
        runner_up,
        paper_argmin,
        linear_model,
        agree,
        window: WindowInfo::new(start, t, &frame),
    })
}

/// The decided family under the fits' scores, the runner-up and its margin, the plain
/// `argmin C`, and whether the decided fit is stable.
pub(crate) fn decide(fits: &[FamilyFit]) -> (Family, Option<(Family, f64)>, Family, bool) {
    let scores: Vec<f64> = fits.iter().map(|f| f.score).collect();
    let k: Vec<usize> = fits.iter().map(|f| f.n_params).collect();
    let ranked = ranking(&scores, &k);
    let best = fits[ranked[0]].family;
    let runner_up = ranked
        .get(1)
        .map(|&r| (fits[r].family, scores[r] - scores[ranked[0]]));
    let paper_argmin = fits
        .iter()
        .min_by(|a, b| a.cost.total_cmp(&b.cost))
        .map(|x| x.family)
        .expect("at least one family");
    (best, runner_up, paper_argmin, fits[ranked[0]].stable)
}
