//! Steps 1-2 from a recording: classify a record (times, position, optional measured velocity)
//! without letting a velocity estimate made of noise decide the class.
//!
//! [`classify_record`] fits every template of Table 1 by maximum likelihood under white noise:
//!
//! - **position only** ([`Method::PositionTemplate`]): each template `qhat(t)` is fitted to the
//!   position samples alone, one weight per sample, and its velocity is the template's own
//!   derivative. No derivative of the data enters the decision.
//! - **with a measured velocity** ([`Method::PositionAndVelocity`]): the template is fitted to
//!   `q` and `qdot` together, each row weighted by the inverse of its noise variance estimated
//!   before the fit ([`super::noise::difference_sigma`]).
//! - **a clean record with a velocity** ([`Method::Eq5`], both noise levels below `1e-4` of
//!   the signals, e.g. a simulation): fitted as eq (5) and decided exactly as
//!   [`super::classify`] does, with the same numbers.
//!
//! The decision is the Bayesian information criterion of these fits,
//! `BIC_j = chi2_j / tau + k_j ln(n / tau)`, with `chi2_j` the residual sum of squares over the
//! noise variance estimated from the best-fitting family's residual and `tau` that residual's
//! integrated autocorrelation time ([`super::noise::correlation_time`]; 1 for white noise, more
//! for quantisation staircases or a model that fits only approximately, which would otherwise
//! make the decision overconfident). `exp(-BIC_j / 2)`, normalised, is a posterior-like weight
//! per family; the decided family's weight is the fit's **confidence**, and a record whose
//! decided family stays below [`RecordSettings::credible`] is **ambiguous**: it lists the
//! smallest set of families whose weights reach that level instead of pretending to know.
//!
//! eq (5)'s `C` is still reported, as the paper defines it, for every fitted template:
//! `C = integral (q - qhat)^2 + (qdot - qhatdot)^2 dt` against the measured velocity, or
//! without one against a Savitzky-Golay derivative whose window is set from the estimated
//! noise level ([`super::derivative::noise_aware_half_width`]). That velocity estimate is used
//! for `C` and for the peak-velocity window only.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

use super::classify::{Classification, FamilyFit, Portrait, WindowInfo, decide};
use super::core::{FamilyRun, Frame, crossing_frequency, fit_families};
use super::derivative::{SavitzkyGolay, derivative, noise_aware_half_width};
use super::error::FitError;
use super::family::{Family, Hints, template};
use super::fitter::{RowWeights, Stage, evaluate};
use super::linear_model::{LinearModel, fit_linear_model, fit_linear_model_position};
use super::noise::{correlation_time, difference_sigma, quantum};
use super::settings::{DecisionRule, FitSettings, Window};
use super::window::window_start;

/// One DoF's recording: times, position and, where a sensor gives it, the measured velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record<'a> {
    /// Sample times, strictly increasing (s).
    pub t: &'a [f64],
    /// Position `q(t)`.
    pub q: &'a [f64],
    /// Measured velocity, if there is one.
    pub qdot: Option<&'a [f64]>,
}

impl<'a> Record<'a> {
    /// A position-only record.
    pub fn position(t: &'a [f64], q: &'a [f64]) -> Self {
        Self { t, q, qdot: None }
    }

    /// A record with a measured velocity.
    pub fn with_velocity(t: &'a [f64], q: &'a [f64], qdot: &'a [f64]) -> Self {
        Self {
            t,
            q,
            qdot: Some(qdot),
        }
    }

    /// Checks lengths, finiteness and increasing time.
    pub fn validate(&self) -> Result<(), FitError> {
        Portrait::new(self.t, self.q, self.qdot.unwrap_or(self.q)).validate()
    }
}

/// Which velocity the decision uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum VelocityUse {
    /// The measured velocity where the record has one; the position alone otherwise.
    #[default]
    Auto,
    /// The position alone, even where a velocity was measured.
    PositionOnly,
}

/// Settings of [`classify_record`]. Every field has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordSettings {
    /// The fit and its decision rule (default [`FitSettings::default`]).
    pub fit: FitSettings,
    /// Which velocity the decision uses (default [`VelocityUse::Auto`]).
    pub velocity: VelocityUse,
    /// The velocity estimate of a position-only record, for eq (5)'s `C` and the
    /// peak-velocity window (default degree 3, half-width from the estimated noise level).
    pub derivative: SavitzkyGolay,
    /// Weight the decided family must reach for an unambiguous decision (default 0.9).
    pub credible: f64,
    /// Fastest growth of a growing mode, per window length `T` (default 10: a growth of
    /// `e^10` over the window). A mode that grows faster is visible only in the last few
    /// samples, where it would fit sensor artefacts (an encoder's last count) instead of
    /// dynamics. Lower than the 30 of [`super::classify`].
    pub growth_max: f64,
}

/// Points of the scan that seeds the one-parameter families (see [`super::fitter`]).
const SCAN: usize = 48;

impl Default for RecordSettings {
    fn default() -> Self {
        Self {
            fit: FitSettings::default(),
            velocity: VelocityUse::Auto,
            derivative: SavitzkyGolay::default(),
            credible: 0.9,
            growth_max: 10.0,
        }
    }
}

impl RecordSettings {
    /// Checks every field; called by [`classify_record`] before any work.
    pub fn validate(&self) -> Result<(), FitError> {
        self.fit.validate()?;
        if !(2..=5).contains(&self.derivative.degree) {
            return Err(FitError::Setting {
                name: "degree",
                reason: format!("{} is not in 2..=5", self.derivative.degree),
            });
        }
        if self.derivative.half_width == Some(0) {
            return Err(FitError::Setting {
                name: "half_width",
                reason: "must be at least 1".to_string(),
            });
        }
        if !(self.growth_max.is_finite() && self.growth_max >= 1.0) {
            return Err(FitError::Setting {
                name: "growth_max",
                reason: "must be finite and at least 1".to_string(),
            });
        }
        if !(self.credible > 0.5 && self.credible < 1.0) {
            return Err(FitError::Setting {
                name: "credible",
                reason: "must be in (0.5, 1)".to_string(),
            });
        }
        Ok(())
    }
}

/// How the class was decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Templates fitted to the position samples alone; their velocity is the template's
    /// derivative.
    PositionTemplate,
    /// Templates fitted to the position and the measured velocity, each weighted by the
    /// inverse of its estimated noise variance.
    PositionAndVelocity,
    /// A clean record with a measured velocity (both noise levels below `1e-4` of the
    /// signals): fitted as eq (5), exactly as [`super::classify`] does.
    Eq5,
}

impl Method {
    /// The name as in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::PositionTemplate => "position_template",
            Method::PositionAndVelocity => "position_and_velocity",
            Method::Eq5 => "eq5",
        }
    }
}

/// Where the velocity of eq (5)'s `C` came from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum VelocitySource {
    /// The record's measured velocity.
    Measured,
    /// A Savitzky-Golay derivative of the position.
    SavitzkyGolay {
        /// Half-width `h` (the window has `2 h + 1` samples).
        half_width: usize,
        /// Polynomial degree.
        degree: usize,
        /// Whether `h` came from the estimated noise level (`true`) or from the settings.
        noise_aware: bool,
    },
}

/// Estimated noise, in data units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NoiseLevels {
    /// Standard deviation of `q` about the best-fitting template (its residual).
    pub q: f64,
    /// The same over the peak `|q|` of the window.
    pub q_relative: f64,
    /// Standard deviation of `q` from local prediction residuals, before any fit.
    pub q_difference: f64,
    /// The step of a quantised `q` (an encoder count), if `q` is quantised.
    pub q_quantum: Option<f64>,
    /// Standard deviation of the measured velocity about the best-fitting template.
    pub qdot: Option<f64>,
    /// Standard deviation of the measured velocity from local prediction residuals.
    pub qdot_difference: Option<f64>,
    /// Integrated autocorrelation time of the best fit's residual (samples; 1 = white).
    pub correlation_time: f64,
    /// Samples over the correlation time: the effectively independent samples.
    pub effective_samples: f64,
}

/// Result of [`classify_record`].
#[derive(Debug, Clone, PartialEq)]
pub struct RecordClassification {
    /// The fits, their eq (5) costs against the velocity reference and the decision.
    pub classification: Classification,
    /// How the class was decided.
    pub method: Method,
    /// The velocity eq (5)'s `C` is computed against.
    pub velocity: VelocitySource,
    /// Estimated noise.
    pub noise: NoiseLevels,
    /// Posterior-like weight of every fitted family (BIC weights), in the order of `fits`.
    pub weights: Vec<(Family, f64)>,
    /// The decided family's weight.
    pub confidence: f64,
    /// When the decided family's weight is below [`RecordSettings::credible`]: the smallest
    /// set of families (most likely first) whose weights reach it. Empty otherwise.
    pub ambiguous: Vec<Family>,
}

impl RecordClassification {
    /// The decided class.
    pub fn best(&self) -> Family {
        self.classification.best
    }

    /// The weight of a family (0 if it was not fitted).
    pub fn weight(&self, f: Family) -> f64 {
        self.weights
            .iter()
            .find(|(g, _)| *g == f)
            .map_or(0.0, |(_, w)| *w)
    }

    /// JSON with sorted keys: those of [`Classification::to_json`] (`costs` are eq (5)'s `C`
    /// against the velocity reference) plus `method`, `velocity`, `noise`, `weights`,
    /// `confidence` and `ambiguous`.
    pub fn to_json(&self) -> Value {
        let mut v = self.classification.to_json();
        let mut weights = Map::new();
        for (f, w) in &self.weights {
            weights.insert(f.name().to_string(), json!(w));
        }
        if let Some(o) = v.as_object_mut() {
            o.insert("method".into(), json!(self.method.name()));
            o.insert(
                "velocity".into(),
                serde_json::to_value(self.velocity).unwrap_or(Value::Null),
            );
            o.insert(
                "noise".into(),
                serde_json::to_value(self.noise).unwrap_or(Value::Null),
            );
            o.insert("weights".into(), Value::Object(weights));
            o.insert("confidence".into(), json!(self.confidence));
            o.insert(
                "ambiguous".into(),
                json!(self.ambiguous.iter().map(|f| f.name()).collect::<Vec<_>>()),
            );
        }
        v
    }

    /// The text report: the method and noise, a table like the paper's Table 4 (eq (5)'s `C`,
    /// parameters, eigenvalues, weight), the decision with its confidence (or the ambiguity),
    /// and the linear-model cross-check.
    pub fn to_text(&self) -> String {
        super::text::record_text(self)
    }
}

/// The root mean square of `v`.
fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// The dominant mode for the derivative's bias: the linear model's eigenvalue of largest
/// modulus, kept between `1 / T` and the Nyquist frequency.
fn dominant_mode(ev: &[Complex64; 2], frame: &Frame) -> Complex64 {
    let e = if ev[0].norm() >= ev[1].norm() {
        ev[0]
    } else {
        ev[1]
    };
    let (lo, hi) = (1.0 / frame.scales.span, frame.scales.w_max);
    let m = e.norm();
    if !m.is_finite() || m == 0.0 {
        return Complex64::new(0.0, frame.scales.w_min.max(lo));
    }
    e * (m.clamp(lo, hi) / m)
}

/// The noise-aware (or given) derivative of the whole record, and its settings.
fn velocity_estimate(
    r: &Record,
    s: &RecordSettings,
    frame: &Frame,
    sigma: f64,
    amplitude: f64,
    mode: Complex64,
) -> Result<(Vec<f64>, VelocitySource), FitError> {
    let h_max = 400.min((frame.n - 1) / 4).max(2);
    let (h, noise_aware) = match s.derivative.half_width {
        Some(h) => (h, false),
        None => (
            noise_aware_half_width(frame.dt, sigma, amplitude, mode, s.derivative.degree, h_max),
            true,
        ),
    };
    let sg = SavitzkyGolay {
        half_width: Some(h),
        degree: s.derivative.degree,
    };
    let v = derivative(r.t, r.q, &sg)?;
    Ok((
        v,
        VelocitySource::SavitzkyGolay {
            half_width: h,
            degree: sg.degree,
            noise_aware,
        },
    ))
}

/// The window as the decision sees it: scaled data, the velocity reference, the row weights
/// and the pre-fit noise estimates.
struct Prepared {
    start: usize,
    frame: Frame,
    /// Position over the normalisation divisor.
    qs: Vec<f64>,
    /// The velocity reference (measured or estimated) over the divisor.
    vs: Vec<f64>,
    method: Method,
    velocity: VelocitySource,
    weights: RowWeights,
    linear_model: LinearModel,
    /// Pre-fit noise of `q` (difference estimate, at least the quantisation noise), scaled.
    sigma_q: f64,
    q_difference: f64,
    q_quantum: Option<f64>,
    qdot_difference: Option<f64>,
}

/// A measured velocity and position whose noise before the fit is below this fraction of
/// their root mean square are clean: they are fitted as eq (5), as [`super::classify`] does.
const CLEAN: f64 = 1e-4;

/// The window, its scales, the pre-fit noise, the velocity reference and the row weights.
fn prepare(r: &Record, s: &RecordSettings) -> Result<Prepared, FitError> {
    let fs = &s.fit;
    let measured = match s.velocity {
        VelocityUse::Auto => r.qdot,
        VelocityUse::PositionOnly => None,
    };
    // The peak-velocity rule needs a velocity before the window is known.
    let start = match (fs.window, measured) {
        (Window::FromPeakVelocity, Some(v)) => window_start(r.t, v, fs.window)?,
        (Window::FromPeakVelocity, None) => {
            let whole = FitSettings {
                normalise: false,
                ..fs.clone()
            };
            let frame = Frame::new(r.t, r.q, &whole)?;
            let (sigma, amp, mode) = pre_fit(r.q, &frame);
            let (v, _) = velocity_estimate(r, s, &frame, sigma, amp, mode)?;
            window_start(r.t, &v, fs.window)?
        }
        (w, _) => window_start(r.t, r.q, w)?,
    };
    let (t, q) = (&r.t[start..], &r.q[start..]);
    let frame = Frame::new(t, q, fs)?;
    let scale = frame.scale;
    let (w_min, delta) = (frame.scales.w_min, frame.scales.delta);
    let qs: Vec<f64> = q.iter().map(|v| v / scale).collect();
    let q_difference = difference_sigma(&frame.grid.t, &qs);
    let q_quantum = quantum(q).map(|d| d / scale);
    let sigma_q = q_difference.max(q_quantum.map_or(0.0, |d| d / 12f64.sqrt()));
    let wt = frame.grid.trapezoid_weights();
    let (vs, velocity, method, weights, linear_model, qdot_difference) = match measured {
        Some(v) => {
            let vs: Vec<f64> = v[start..].iter().map(|x| x / scale).collect();
            let sd = difference_sigma(&frame.grid.t, &vs);
            let lm = fit_linear_model(&frame.grid.t, &qs, &vs, &wt, w_min, delta);
            let (method, weights) = if sigma_q <= CLEAN * rms(&qs) && sd <= CLEAN * rms(&vs) {
                (Method::Eq5, RowWeights::EQ5)
            } else {
                // Inverse noise variances, floored so that a clean column is not infinitely
                // sure of itself.
                let floor = CLEAN * (rms(&qs).powi(2) + rms(&vs).powi(2)).sqrt();
                let w = RowWeights {
                    q: 1.0 / sigma_q.max(floor).powi(2),
                    qdot: 1.0 / sd.max(floor).powi(2),
                    trapezoid: false,
                };
                (Method::PositionAndVelocity, w)
            };
            (vs, VelocitySource::Measured, method, weights, lm, Some(sd))
        }
        None => {
            let lm = fit_linear_model_position(&frame.grid.t, &qs, w_min, delta);
            let mode = dominant_mode(&lm.eigenvalues, &frame);
            let (v, source) = velocity_estimate(r, s, &frame, sigma_q * scale, rms(q), mode)?;
            let vs: Vec<f64> = v[start..].iter().map(|x| x / scale).collect();
            let weights = RowWeights {
                q: 1.0,
                qdot: 0.0,
                trapezoid: false,
            };
            (vs, source, Method::PositionTemplate, weights, lm, None)
        }
    };
    let mut frame = frame;
    if method != Method::Eq5 {
        let sc = &mut frame.scales;
        sc.growth_max = sc.growth_max.min(s.growth_max / sc.span);
    }
    Ok(Prepared {
        start,
        frame,
        qs,
        vs,
        method,
        velocity,
        weights,
        linear_model,
        sigma_q,
        q_difference,
        q_quantum,
        qdot_difference,
    })
}

/// Residuals of one fitted family on the window.
struct Residuals {
    /// `sum (q - qhat)^2` over the samples.
    q: f64,
    /// `sum (v - qhatdot)^2` against the velocity reference.
    qdot: f64,
    /// eq (5): `integral (q - qhat)^2 + (v - qhatdot)^2 dt` against the velocity reference.
    c: f64,
    /// The position residual series.
    series: Vec<f64>,
    /// The velocity residual series.
    vseries: Vec<f64>,
}

fn residuals(p: &Prepared, runs: &[FamilyRun]) -> Vec<Residuals> {
    let trapezoid = p.frame.grid.trapezoid_weights();
    runs.iter()
        .map(|run| {
            let (qh, qdh) = evaluate(
                template(run.family),
                &run.fit.theta,
                &run.fit.c,
                &p.frame.grid.t,
            );
            let series: Vec<f64> = p.qs.iter().zip(&qh).map(|(a, b)| a - b).collect();
            let vseries: Vec<f64> = p.vs.iter().zip(&qdh).map(|(a, b)| a - b).collect();
            let c = if p.method == Method::Eq5 {
                // The fit's own cost: eq (5) exactly as classify reports it.
                run.fit.cost
            } else {
                (0..series.len())
                    .map(|i| trapezoid[i] * (series[i] * series[i] + vseries[i] * vseries[i]))
                    .sum()
            };
            Residuals {
                q: series.iter().map(|x| x * x).sum(),
                qdot: vseries.iter().map(|x| x * x).sum(),
                c,
                series,
                vseries,
            }
        })
        .collect()
}

/// The statistics of the decision: `chi2` per family, the BIC, and the noise behind them.
struct Evidence {
    chi2: Vec<f64>,
    bic: Vec<f64>,
    /// Parameters per family.
    k: Vec<usize>,
    var_q: f64,
    var_v: Option<f64>,
    tau: f64,
    effective: f64,
}

fn evidence(p: &Prepared, runs: &[FamilyRun], res: &[Residuals], fs: &FitSettings) -> Evidence {
    let n = p.frame.n;
    let k: Vec<usize> = runs
        .iter()
        .map(|r| {
            let t = template(r.family);
            t.n_nonlinear() + t.n_linear()
        })
        .collect();
    // The noise about the best-fitting family (lowest fit cost, ties to fewer parameters).
    let reference = (0..runs.len())
        .min_by(|&a, &b| {
            runs[a]
                .fit
                .cost
                .total_cmp(&runs[b].fit.cost)
                .then(k[a].cmp(&k[b]))
        })
        .expect("at least one family");
    let r0 = &res[reference];
    let with_velocity = p.method != Method::PositionTemplate;
    let dof = (n.saturating_sub(k[reference])).max(1) as f64;
    let var_q = (r0.q / dof).max(fs.noise_floor * rms(&p.qs).powi(2));
    let var_v = (r0.qdot / dof).max(fs.noise_floor * rms(&p.vs).powi(2));
    let mut tau = correlation_time(&r0.series);
    if with_velocity {
        tau = tau.max(correlation_time(&r0.vseries));
    }
    let rows = if with_velocity { 2 * n } else { n } as f64;
    let effective = (rows / tau).max(2.0);
    // eq (5)'s rows share one variance: C over the reference's C per row.
    let c_row = if p.method == Method::Eq5 {
        let energy: f64 = p
            .frame
            .grid
            .trapezoid_weights()
            .iter()
            .enumerate()
            .map(|(i, w)| w * (p.qs[i] * p.qs[i] + p.vs[i] * p.vs[i]))
            .sum();
        r0.c.max(fs.noise_floor * energy) / (rows - k[reference] as f64).max(1.0)
    } else {
        1.0
    };
    let chi2: Vec<f64> = res
        .iter()
        .map(|r| {
            let x = match p.method {
                Method::PositionTemplate => r.q / var_q,
                Method::PositionAndVelocity => r.q / var_q + r.qdot / var_v,
                Method::Eq5 => r.c / c_row,
            };
            if x.is_nan() { f64::INFINITY } else { x }
        })
        .collect();
    let bic = chi2
        .iter()
        .zip(&k)
        .map(|(x, &k)| x / tau + k as f64 * effective.ln())
        .collect();
    Evidence {
        chi2,
        bic,
        k,
        var_q,
        var_v: with_velocity.then_some(var_v),
        tau,
        effective,
    }
}

/// Classifies a record (steps 1-2): see the module documentation for the method.
///
/// Deterministic: the result does not depend on [`FitSettings::parallel`] or the thread count.
///
/// ```
/// use codesign::fit::{Family, Record, RecordSettings, classify_record};
/// let t: Vec<f64> = (0..1500).map(|i| i as f64 * 0.002).collect();
/// // A decaying oscillation read as a position only, with a small deterministic wobble.
/// let q: Vec<f64> = t
///     .iter()
///     .enumerate()
///     .map(|(i, &t)| (-0.8 * t).exp() * (5.0 * t).cos() + 0.01 * ((i * 7919) % 13) as f64 / 13.0)
///     .collect();
/// let r = classify_record(&Record::position(&t, &q), &RecordSettings::default()).unwrap();
/// assert_eq!(r.best(), Family::Spiral);
/// assert!(r.confidence > 0.99 && r.ambiguous.is_empty());
/// let w = r.classification.best_fit().param("w").unwrap();
/// assert!((w - 5.0).abs() < 0.05, "{w}");
/// ```
pub fn classify_record(r: &Record, s: &RecordSettings) -> Result<RecordClassification, FitError> {
    s.validate()?;
    r.validate()?;
    let fs = &s.fit;
    let p = prepare(r, s)?;
    let (n, scale) = (p.frame.n, p.frame.scale);
    let fine = Stage::weighted(p.frame.grid.clone(), &p.qs, &p.vs, p.weights);
    let peak = p.qs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let hints = Hints {
        eigenvalues: Some(p.linear_model.eigenvalues),
        w_crossings: crossing_frequency(&p.frame.grid.t, &p.qs, (0.03 * peak).max(3.0 * p.sigma_q)),
    };
    let eq5 = p.method == Method::Eq5;
    let runs = fit_families(&p.frame, fs, &hints, &fine, if eq5 { 0 } else { SCAN });
    let res = residuals(&p, &runs);
    let ev = evidence(&p, &runs, &res, fs);
    let energy = fine
        .y()
        .iter()
        .zip(fine.w())
        .map(|(y, w)| w * y * y)
        .sum::<f64>();
    let t0 = r.t[p.start];
    let fits: Vec<FamilyFit> = runs
        .iter()
        .enumerate()
        .map(|(j, run)| {
            let k = ev.k[j] as f64;
            let score = match (fs.rule, eq5) {
                // The clean eq (5) fit decides as classify does.
                (DecisionRule::Bic, true) | (DecisionRule::Aic, true) => {
                    let rows = (2 * n) as f64;
                    let fit = rows * (run.fit.cost + fs.noise_floor * energy).ln();
                    let pen = if fs.rule == DecisionRule::Bic {
                        rows.ln()
                    } else {
                        2.0
                    };
                    fit + k * pen
                }
                (DecisionRule::Argmin, true) => run.fit.cost,
                (DecisionRule::Bic, false) => ev.bic[j],
                (DecisionRule::Aic, false) => ev.chi2[j] / ev.tau + 2.0 * k,
                (DecisionRule::Argmin, false) => ev.chi2[j],
            };
            let score = if score.is_nan() { f64::INFINITY } else { score };
            FamilyFit::new(run, res[j].c, score, t0, scale)
        })
        .collect();
    let (best, runner_up, paper_argmin, stable) = decide(&fits);
    let weights = bic_weights(&fits, &ev.bic);
    let confidence = weights
        .iter()
        .find(|(f, _)| *f == best)
        .map_or(0.0, |(_, w)| *w);
    let ambiguous = credible_set(&weights, confidence, s.credible);
    let noise = NoiseLevels {
        q: ev.var_q.sqrt() * scale,
        q_relative: ev.var_q.sqrt() / peak,
        q_difference: p.q_difference * scale,
        q_quantum: p.q_quantum.map(|d| d * scale),
        qdot: ev.var_v.map(|v| v.sqrt() * scale),
        qdot_difference: p.qdot_difference.map(|d| d * scale),
        correlation_time: ev.tau,
        effective_samples: ev.effective,
    };
    let agree = p.linear_model.class == best;
    Ok(RecordClassification {
        classification: Classification {
            fits,
            best,
            stable,
            rule: fs.rule,
            runner_up,
            paper_argmin,
            linear_model: p.linear_model,
            agree,
            window: WindowInfo::new(p.start, &r.t[p.start..], &p.frame),
        },
        method: p.method,
        velocity: p.velocity,
        noise,
        weights,
        confidence,
        ambiguous,
    })
}

/// Pre-fit estimates on a frame of the whole record: noise level, amplitude, dominant mode.
fn pre_fit(q: &[f64], frame: &Frame) -> (f64, f64, Complex64) {
    let sigma =
        difference_sigma(&frame.grid.t, q).max(quantum(q).map_or(0.0, |d| d / 12f64.sqrt()));
    let lm = fit_linear_model_position(&frame.grid.t, q, frame.scales.w_min, frame.scales.delta);
    (sigma, rms(q), dominant_mode(&lm.eigenvalues, frame))
}

/// `exp(-BIC / 2)`, normalised, per family.
fn bic_weights(fits: &[FamilyFit], bic: &[f64]) -> Vec<(Family, f64)> {
    let min = bic.iter().copied().fold(f64::INFINITY, f64::min);
    let raw: Vec<f64> = bic
        .iter()
        .map(|b| {
            let x = (-(b - min) / 2.0).exp();
            if x.is_finite() { x } else { 0.0 }
        })
        .collect();
    let total: f64 = raw.iter().sum();
    fits.iter()
        .zip(&raw)
        .map(|(f, r)| (f.family, if total > 0.0 { r / total } else { 0.0 }))
        .collect()
}

/// The smallest set of families, most likely first, whose weights reach `level`, when the
/// decided family alone (weight `confidence`) does not; empty otherwise.
fn credible_set(weights: &[(Family, f64)], confidence: f64, level: f64) -> Vec<Family> {
    if confidence >= level {
        return Vec::new();
    }
    let mut sorted = weights.to_vec();
    sorted.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut out = Vec::new();
    let mut sum = 0.0;
    for (f, w) in sorted {
        out.push(f);
        sum += w;
        if sum >= level {
            break;
        }
    }
    out
}
