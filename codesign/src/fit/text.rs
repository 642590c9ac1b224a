//! The text form of a record's classification (`codesign fit` without `--json`).

use num_complex::Complex64;

use std::fmt::Write as _;

use super::record::{Method, RecordClassification, VelocitySource};
use super::{Classification, FamilyFit};

/// Writes a line; `String` writes never fail.
fn line(s: &mut String, text: std::fmt::Arguments) {
    let _ = s.write_fmt(text);
    s.push('\n');
}

/// Eigenvalues as `re ± im i` or `l1, l2`, four decimals.
fn eigen_text(e: &[Complex64; 2]) -> String {
    crate::format::eigen_pair(e, 4)
}

fn g(v: f64) -> String {
    crate::format::three_digits(v)
}

pub(crate) fn record_text(r: &RecordClassification) -> String {
    let mut s = String::new();
    line(&mut s, format_args!("method:   {}", method_text(r.method)));
    line(
        &mut s,
        format_args!("C of eq (5) against: {}", velocity_text(&r.velocity)),
    );
    noise_lines(&mut s, r);
    window_line(&mut s, &r.classification);
    line(&mut s, format_args!(""));
    fits_table(&mut s, r);
    line(&mut s, format_args!(""));
    decision_lines(&mut s, r);
    linear_model_line(&mut s, &r.classification);
    s
}

impl Classification {
    /// The text form without a record's noise analysis (a trial average): the fit window, the
    /// table like the paper's Table 4, the decision and the linear model.
    pub fn to_text(&self) -> String {
        classification_text(self)
    }
}

fn classification_text(c: &Classification) -> String {
    let mut s = String::new();
    window_line(&mut s, c);
    line(&mut s, format_args!(""));
    line(
        &mut s,
        format_args!(
            "{:<9} {:>14}  {:<62} eigenvalues",
            "family", "C (eq 5)", "parameters"
        ),
    );
    for f in &c.fits {
        let mark = if f.family == c.best { " <" } else { "" };
        let conv = if f.converged { "" } else { " (not converged)" };
        line(
            &mut s,
            format_args!(
                "{:<9} {:>14.6}  {:<62} {}{}{}",
                f.family.name(),
                f.cost,
                params_text(f),
                eigen_text(&f.eigenvalues),
                conv,
                mark
            ),
        );
    }
    line(&mut s, format_args!(""));
    let margin = c
        .runner_up
        .map(|(f, m)| format!(", margin {m:.2} over {f}"))
        .unwrap_or_default();
    line(
        &mut s,
        format_args!(
            "decision: {} ({}), rule {}{margin}; the paper's argmin C: {}",
            c.best,
            if c.stable { "stable" } else { "unstable" },
            c.rule,
            c.paper_argmin
        ),
    );
    linear_model_line(&mut s, c);
    s
}

/// A fit's parameters as `chi = 0.50000, w = 5.00000`.
fn params_text(f: &FamilyFit) -> String {
    let params: Vec<String> = f
        .params
        .iter()
        .map(|(n, v)| format!("{n} = {v:.5}"))
        .collect();
    params.join(", ")
}

fn method_text(m: Method) -> &'static str {
    match m {
        Method::PositionTemplate => {
            "position template: each template fitted to q alone, its velocity from the template"
        }
        Method::PositionAndVelocity => {
            "position and measured velocity, each weighted by its estimated noise"
        }
        Method::Eq5 => "eq (5): position and measured velocity alike (both clean)",
    }
}

fn velocity_text(v: &VelocitySource) -> String {
    match *v {
        VelocitySource::Measured => "the measured velocity".to_string(),
        VelocitySource::SavitzkyGolay {
            half_width,
            degree,
            noise_aware,
        } => format!(
            "Savitzky-Golay derivative of q (degree {degree}, {} samples, {})",
            2 * half_width + 1,
            if noise_aware {
                "window from the noise level"
            } else {
                "window as given"
            }
        ),
    }
}

/// The noise estimates and the residual's correlation.
fn noise_lines(s: &mut String, r: &RecordClassification) {
    let n = &r.noise;
    let mut noise = format!(
        "noise:    q {} ({:.2} % of the peak) about the best fit, {} before the fit",
        g(n.q),
        100.0 * n.q_relative,
        g(n.q_difference)
    );
    if let Some(d) = n.q_quantum {
        noise.push_str(&format!(", quantised in steps of {}", g(d)));
    }
    let floor = n
        .q_difference
        .max(n.q_quantum.map_or(0.0, |d| d / 12f64.sqrt()));
    if n.q > 3.0 * floor {
        noise.push_str(" (the residual is mostly the templates' misfit, not noise)");
    }
    if let (Some(v), Some(d)) = (n.qdot, n.qdot_difference) {
        noise.push_str(&format!(
            "; qdot {} about the best fit, {} before",
            g(v),
            g(d)
        ));
    }
    line(s, format_args!("{noise}"));
    line(
        s,
        format_args!(
            "          residual correlation time {:.1} samples, {:.0} effective samples",
            n.correlation_time, n.effective_samples
        ),
    );
}

fn window_line(s: &mut String, c: &Classification) {
    let w = &c.window;
    line(
        s,
        format_args!(
            "window:   t = {:.4} .. {:.4} s, {} samples ({}), w_min = {:.4} rad/s, delta = {:.4} 1/s{}",
            w.start_time,
            w.end_time,
            w.samples,
            if w.uniform { "uniform" } else { "uneven" },
            w.w_min,
            w.delta,
            if w.scale != 1.0 {
                format!(", normalised by {:.6}", w.scale)
            } else {
                String::new()
            }
        ),
    );
}

/// One row per fitted family, the best marked `<`.
fn fits_table(s: &mut String, r: &RecordClassification) {
    let c = &r.classification;
    line(
        s,
        format_args!(
            "{:<9} {:>14}  {:>7}  {:<62} eigenvalues",
            "family", "C (eq 5)", "weight", "parameters"
        ),
    );
    for f in &c.fits {
        let mark = if f.family == c.best { " <" } else { "" };
        let conv = if f.converged { "" } else { " (not converged)" };
        line(
            s,
            format_args!(
                "{:<9} {:>14.6}  {:>7.4}  {:<62} {}{}{}",
                f.family.name(),
                f.cost,
                r.weight(f.family),
                params_text(f),
                eigen_text(&f.eigenvalues),
                conv,
                mark
            ),
        );
    }
}

/// The decision, and the families the record cannot tell apart.
fn decision_lines(s: &mut String, r: &RecordClassification) {
    let c = &r.classification;
    let margin = c
        .runner_up
        .map(|(f, m)| format!(", margin {m:.2} over {f}"))
        .unwrap_or_default();
    line(
        s,
        format_args!(
            "decision: {} ({}), rule {}{margin}, confidence {:.3}; the paper's argmin C: {}",
            c.best,
            if c.stable { "stable" } else { "unstable" },
            c.rule,
            r.confidence,
            c.paper_argmin
        ),
    );
    if !r.ambiguous.is_empty() {
        let names: Vec<String> = r
            .ambiguous
            .iter()
            .map(|f| format!("{f} ({:.2})", r.weight(*f)))
            .collect();
        line(
            s,
            format_args!(
                "ambiguous: the record cannot tell {} apart",
                names.join(", ")
            ),
        );
    }
}

fn linear_model_line(s: &mut String, c: &Classification) {
    let lm = &c.linear_model;
    let model = if lm.first_order {
        format!("qdot = {:.5} q", lm.beta)
    } else {
        format!(
            "qdd = {:.5} q {} {:.5} qdot",
            lm.alpha,
            if lm.beta < 0.0 { "-" } else { "+" },
            lm.beta.abs()
        )
    };
    line(
        s,
        format_args!(
            "linear model: {model}, eigenvalues {} -> {} ({})",
            eigen_text(&lm.eigenvalues),
            lm.class,
            if c.agree { "agrees" } else { "disagrees" }
        ),
    );
}
