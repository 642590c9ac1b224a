//! Steps 1-2: fit every family to a portrait and decide its class.

use num_complex::Complex64;
use rayon::prelude::*;
use serde::Serialize;
use serde_json::{Map, Value, json};

use super::basis::Grid;
use super::error::FitError;
use super::family::{Family, Hints, Scales, Variant, template};
use super::fitter::{Options, Stage, VariantFit, evaluate, fit_variant};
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
    theta: Vec<f64>,
    c: Vec<f64>,
    t0: f64,
    scale: f64,
}

impl FamilyFit {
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
    pub rule: String,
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
            "rule": self.rule,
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

/// Zero-crossing frequency of `q` with a hysteresis of 3% of its peak.
fn crossing_frequency(t: &[f64], q: &[f64]) -> Option<f64> {
    let peak = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let thr = 0.03 * peak;
    let mut state = 0i8;
    let mut times = Vec::new();
    for (i, &v) in q.iter().enumerate() {
        let s = if v > thr {
            1
        } else if v < -thr {
            -1
        } else {
            0
        };
        if s != 0 && s != state {
            if state != 0 {
                times.push(t[i]);
            }
            state = s;
        }
    }
    (times.len() >= 2).then(|| {
        let dt = times[times.len() - 1] - times[0];
        std::f64::consts::PI * (times.len() - 1) as f64 / dt
    })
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
    let n = t.len();
    if n < s.min_samples {
        return Err(FitError::TooFewSamples {
            found: n,
            needed: s.min_samples,
        });
    }
    let (qmin, qmax) = q
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let qpeak = qmin.abs().max(qmax.abs());
    if qmax - qmin <= 1e-12 * qpeak {
        return Err(FitError::ConstantSignal { column: "q" });
    }
    let scale = if s.normalise { qpeak } else { 1.0 };
    let qs: Vec<f64> = q.iter().map(|v| v / scale).collect();
    let qds: Vec<f64> = qd.iter().map(|v| v / scale).collect();
    let grid = Grid::new(t);
    let span = grid.span();
    let mut spacings: Vec<f64> = grid.t.windows(2).map(|w| w[1] - w[0]).collect();
    spacings.sort_by(f64::total_cmp);
    let dt = spacings[spacings.len() / 2];
    let w_min = s.w_min.unwrap_or(std::f64::consts::PI / span);
    let delta = s.delta.unwrap_or(1.0 / span);
    let scales = Scales {
        span,
        dt,
        w_min,
        w_max: std::f64::consts::PI / dt,
        delta,
        decay_max: 1.0 / dt,
        growth_max: 30.0 / span,
    };
    if w_min >= scales.w_max {
        return Err(FitError::Setting {
            name: "w_min",
            reason: format!(
                "{w_min} rad/s is not below the Nyquist frequency {}",
                scales.w_max
            ),
        });
    }
    if delta >= 0.5 * scales.decay_max {
        return Err(FitError::Setting {
            name: "delta",
            reason: format!("{delta} 1/s is too large for the sample spacing"),
        });
    }
    let fine = Stage::new(grid.clone(), &qs, &qds);
    let linear_model = fit_linear_model(&grid.t, &qs, &qds, &fine.w[..n], w_min, delta);
    let w_cross = crossing_frequency(&grid.t, &qs);
    let hints = Hints {
        eigenvalues: Some(linear_model.eigenvalues),
        w_crossings: w_cross,
    };
    let stride = if let Some(by_count) = n.checked_div(s.coarse_samples) {
        let by_freq = w_cross.map_or(usize::MAX, |w| {
            ((2.0 * std::f64::consts::PI / w) / (16.0 * dt)) as usize
        });
        by_count.min(by_freq).max(1)
    } else {
        1
    };
    let coarse = (stride >= 2).then(|| fine.decimate(stride));
    let options = Options {
        starts: s.starts,
        max_iterations: s.max_iterations,
        tolerance: s.tolerance,
    };
    let families: Vec<Family> = Family::ALL
        .iter()
        .copied()
        .filter(|f| s.families.contains(f))
        .collect();
    let jobs: Vec<(Family, Variant)> = families
        .iter()
        .flat_map(|&f| {
            template(f)
                .variants()
                .iter()
                .copied()
                .filter(|&v| v == Variant::Stable || s.include_unstable)
                .map(move |v| (f, v))
        })
        .collect();
    let run = |&(f, v): &(Family, Variant)| {
        fit_variant(
            template(f),
            v,
            &scales,
            &hints,
            &fine,
            coarse.as_ref(),
            &options,
        )
    };
    let results: Vec<VariantFit> = if s.parallel {
        jobs.par_iter().map(run).collect()
    } else {
        jobs.iter().map(run).collect()
    };
    let energy = fine
        .y
        .iter()
        .zip(&fine.w)
        .map(|(y, w)| w * y * y)
        .sum::<f64>();
    let floor = s.noise_floor * energy;
    let rows = (2 * n) as f64;
    let mut fits = Vec::with_capacity(families.len());
    for &f in &families {
        let tpl = template(f);
        let mut best: Option<&VariantFit> = None;
        let (mut evaluations, mut iterations) = (0, 0);
        for (j, r) in jobs.iter().zip(&results) {
            if j.0 == f {
                evaluations += r.evaluations;
                iterations += r.iterations;
                if best.is_none_or(|b| r.cost < b.cost) {
                    best = Some(r);
                }
            }
        }
        let r = best.expect("every family has a variant");
        let k = tpl.n_nonlinear() + tpl.n_linear();
        let c_data: Vec<f64> = r.c.iter().map(|c| c * scale).collect();
        let eigenvalues = tpl.eigenvalues(&r.theta);
        let fit_term = rows * (r.cost + floor).ln();
        let score = match s.rule {
            DecisionRule::Bic => fit_term + k as f64 * rows.ln(),
            DecisionRule::Aic => fit_term + 2.0 * k as f64,
            DecisionRule::Argmin => r.cost,
        };
        let score = if score.is_nan() { f64::INFINITY } else { score };
        fits.push(FamilyFit {
            family: f,
            cost: r.cost,
            params: tpl.params(&r.theta, &c_data),
            eigenvalues,
            stable: is_stable(&eigenvalues, f),
            converged: r.status.is_converged(),
            evaluations,
            iterations,
            n_params: k,
            score,
            theta: r.theta.clone(),
            c: r.c.clone(),
            t0: t[0],
            scale,
        });
    }
    // Ties go to the family with fewer parameters, then to Table 1's order.
    let order = |a: &&FamilyFit, b: &&FamilyFit| {
        a.score
            .total_cmp(&b.score)
            .then(a.n_params.cmp(&b.n_params))
    };
    let mut ranked: Vec<&FamilyFit> = fits.iter().collect();
    ranked.sort_by(order);
    let best = ranked[0].family;
    let runner_up = ranked.get(1).map(|r| (r.family, r.score - ranked[0].score));
    let paper_argmin = fits
        .iter()
        .min_by(|a, b| a.cost.total_cmp(&b.cost))
        .map(|x| x.family)
        .expect("at least one family");
    let stable = fits
        .iter()
        .find(|x| x.family == best)
        .map(|x| x.stable)
        .unwrap_or(false);
    let agree = linear_model.class == best;
    Ok(Classification {
        fits,
        best,
        stable,
        rule: s.rule.name().to_string(),
        runner_up,
        paper_argmin,
        linear_model,
        agree,
        window: WindowInfo {
            start_index: start,
            start_time: t[0],
            end_time: t[n - 1],
            samples: n,
            uniform: grid.step.is_some(),
            w_min,
            delta,
            scale,
        },
    })
}
