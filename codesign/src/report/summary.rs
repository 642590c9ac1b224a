//! The text summary of a run (what `codesign run` prints without `--json`), section by section
//! like [`super::markdown`]: the controller, then per study its baseline, the sweep table, the
//! constraints and the outcome, then the exploration's designs. Numbers have four decimals
//! (margins two) through [`crate::format`].

use std::fmt::Write as _;

use crate::explore::Design;
use crate::fit::Family;
use crate::format::{self, fixed, fixed_or_na};
use crate::recorded::RecordedSummary;
use crate::study::{RunResult, StudyResult};

/// The readable summary of a run.
pub fn render_summary(r: &RunResult) -> String {
    let mut s = String::new();
    controller(&mut s, r);
    for st in &r.studies {
        study(&mut s, st);
    }
    if let Some(designs) = &r.designs {
        explore(&mut s, designs);
    }
    s
}

/// Appends a line (writes to a `String` cannot fail).
fn line(s: &mut String, text: std::fmt::Arguments) {
    let _ = s.write_fmt(text);
    s.push('\n');
}

fn f(v: Option<f64>) -> String {
    fixed_or_na(v, 4)
}

fn margin(m: crate::control::MarginValue) -> String {
    format::margin(m.value(), |v| fixed(v, 2))
}

fn class(c: Option<Family>) -> String {
    c.map(|c| c.to_string())
        .unwrap_or_else(|| format::NA.into())
}

/// The problem's name, the controller's gain and its feed-forward.
fn controller(s: &mut String, r: &RunResult) {
    line(s, format_args!("problem: {}", r.problem));
    let gain: Vec<String> = r
        .controller
        .gain
        .iter()
        .map(|row| {
            row.iter()
                .map(|v| fixed(*v, 4))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    line(
        s,
        format_args!(
            "controller ({}): K = [{}]",
            r.controller.kind,
            gain.join("; ")
        ),
    );
    if let Some(u0) = &r.controller.u0 {
        let v: Vec<String> = u0.iter().map(|x| fixed(*x, 4)).collect();
        line(s, format_args!("feed-forward u0 = [{}]", v.join(" ")));
    }
}

/// One study: baseline, sweep, constraints, outcome.
fn study(s: &mut String, st: &StudyResult) {
    line(
        s,
        format_args!(
            "\nstudy: DoF {} with {} (parameter {})",
            st.dof, st.component, st.parameter
        ),
    );
    baseline(s, st);
    sweep(s, st);
    constraints(s, st);
    outcome(s, st);
    super::environments::environments_lines(s, st);
    super::parts::summary(s, st);
}

/// The baseline's class, the recorded baseline, the fit costs and the suggested components.
fn baseline(s: &mut String, st: &StudyResult) {
    let b = &st.baseline;
    line(
        s,
        format_args!(
            "  baseline class: {} (rule {}, paper's argmin {})",
            class(b.class),
            b.rule.map_or("-", |r| r.name()),
            b.paper_argmin
                .map(|c| c.to_string())
                .unwrap_or_else(|| "-".into()),
        ),
    );
    if let Some(r) = &st.recorded_baseline {
        recorded(s, r);
    }
    if !b.costs.is_empty() {
        s.push_str("  fit costs C (Table 4):");
        let mut costs: Vec<_> = b.costs.iter().collect();
        costs.sort_by(|a, b| a.1.total_cmp(b.1));
        for (k, v) in costs {
            let _ = write!(s, " {k} {};", fixed(*v, 4));
        }
        s.push('\n');
    }
    if !st.suggestions.is_empty() {
        let names: Vec<&str> = st
            .suggestions
            .iter()
            .take(4)
            .map(|x| x.component.as_str())
            .collect();
        line(
            s,
            format_args!("  suggested components: {}", names.join(", ")),
        );
    }
}

/// The line of a recorded baseline.
fn recorded(s: &mut String, r: &RecordedSummary) {
    let model: Vec<String> = r.model_classes.iter().map(|c| class(*c)).collect();
    line(
        s,
        format_args!(
            "  recorded baseline: {} ({} file{}{}); the study goes by it; the model's baseline: {} ({})",
            r.class,
            r.files.len(),
            if r.files.len() == 1 { "" } else { "s" },
            if r.average.is_some() {
                ", trial average"
            } else {
                ""
            },
            model.join(", "),
            if r.model_agrees {
                "agrees"
            } else {
                "DISAGREES: the model does not reproduce the experiment"
            }
        ),
    );
}

/// A candidate's parameter value, or its values `[a, b, ...]` when it tunes several.
fn shown_values(value: f64, values: &[f64]) -> String {
    if values.len() > 1 {
        let v: Vec<String> = values.iter().map(|x| format!("{x:.4}")).collect();
        format!("[{}]", v.join(", "))
    } else {
        format!("{value:.4}")
    }
}

/// The sweep table (the paper's Table 5 with margins and admissibility).
fn sweep(s: &mut String, st: &StudyResult) {
    line(
        s,
        format_args!(
            "  {:>10} {:>12} {:>10} {:>10} {:>10} {:>6} {:>8} {:>7} {:>7}  {}",
            st.parameter,
            "J",
            "J std",
            "RMS u",
            "class",
            "kept",
            "decay",
            "GM dB",
            "PM deg",
            "admissible"
        ),
    );
    for row in &st.sweep {
        line(
            s,
            format_args!(
                "  {:>10} {:>12} {:>10} {:>10} {:>10} {:>6} {:>8.4} {:>7} {:>7}  {}",
                shown_values(row.value, &row.values),
                f(row.j),
                f(row.j_std),
                f(row.rms_u),
                class(row.class),
                if row.class_preserved { "yes" } else { "no" },
                row.margins.decay_rate,
                margin(row.margins.gain_margin_db),
                margin(row.margins.phase_margin_deg),
                match &row.violation {
                    None => "yes".to_string(),
                    Some(v) => format!("no ({v})"),
                }
            ),
        );
    }
}

/// The constraints and where the linearised loop changes stability.
fn constraints(s: &mut String, st: &StudyResult) {
    let c = &st.constraints;
    line(
        s,
        format_args!(
            "  constraints: decay rate >= {:.4} 1/s, gain margin >= {:.2} dB, phase margin >= {:.1} deg",
            c.min_decay_rate, c.min_gain_margin_db, c.min_phase_margin_deg
        ),
    );
    if !st.stability_boundaries.is_empty() {
        line(
            s,
            format_args!(
                "  linearised loop changes stability at {:?}",
                st.stability_boundaries
                    .iter()
                    .map(|b| (b * 1e4).round() / 1e4)
                    .collect::<Vec<_>>()
            ),
        );
    }
}

/// The optimum with its margins, the fixed-gain optimum, the acceptable range, verification.
fn outcome(s: &mut String, st: &StudyResult) {
    match &st.optimum {
        Some(o) => {
            line(
                s,
                format_args!(
                    "  optimum {} = {}: J = {:.4} ({:.1}% lower), RMS u {:.4} ({:.1}% lower), class {} [{}]",
                    st.parameter,
                    shown_values(o.value, &o.values),
                    o.j,
                    o.reduction_pct,
                    o.rms_u,
                    o.rms_u_reduction_pct,
                    class(o.class),
                    o.method
                ),
            );
            let m = &o.margins;
            line(
                s,
                format_args!(
                    "  at the optimum: decay rate {:.4} 1/s, gain margin {} dB, phase margin {} deg, delay margin {} s; active constraint: {}",
                    m.decay_rate,
                    margin(m.gain_margin_db),
                    margin(m.phase_margin_deg),
                    margin(m.delay_margin_s),
                    o.active_constraint
                        .as_ref()
                        .map_or_else(|| "none (interior)".into(), ToString::to_string)
                ),
            );
        }
        None => line(
            s,
            format_args!("  no admissible candidate improves on the baseline"),
        ),
    }
    if let Some(o) = &st.fixed_gain_optimum {
        line(
            s,
            format_args!(
                "  with the controller held fixed: {} = {:.4}, J = {:.4} ({:.1}% lower)",
                st.parameter, o.value, o.j, o.reduction_pct
            ),
        );
    }
    if let Some([a, b]) = st.acceptable_range {
        line(s, format_args!("  acceptable range: [{a:.4}, {b:.4}]"));
    }
    for r in &st.regions {
        let at = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let limits: Vec<String> = r.limits.iter().map(ToString::to_string).collect();
        line(
            s,
            format_args!(
                "  region [{}] to [{}] ({}): best {}, J = {}",
                at(&r.lo),
                at(&r.hi),
                limits.join(" / "),
                r.best
                    .as_deref()
                    .map_or_else(|| "none".into(), |b| format!("[{}]", at(b))),
                r.j.map_or_else(|| "N/A".into(), |j| format!("{j:.4}"))
            ),
        );
    }
    line(s, format_args!("  verified: {}", st.verified));
}

/// The exploration's designs, one line each, then the winner in one line.
fn explore(s: &mut String, designs: &[Design]) {
    line(
        s,
        format_args!("\nexplore: {} designs, best first", designs.len()),
    );
    line(
        s,
        format_args!(
            "  {:>4} {:>12} {:>30} {:>28} {:>12} {:>9}  {}",
            "rank", "DoF", "component", "tuned", "J", "red. %", "status"
        ),
    );
    for d in designs {
        let status = match &d.reason {
            None => d.status.name().to_string(),
            Some(r) => format!("{}: {r}", d.status.name()),
        };
        line(
            s,
            format_args!(
                "  {:>4} {:>12} {:>30} {:>28} {:>12} {:>9}  {}",
                d.rank,
                d.dof,
                d.component,
                tuned(d),
                f(d.j),
                d.reduction_pct
                    .map_or_else(|| format::NA.into(), |v| fixed(v, 1)),
                status
            ),
        );
    }
    match designs.first().filter(|d| d.improves()) {
        Some(d) => line(
            s,
            format_args!(
                "best design: {} at {}, {}: J = {} ({:.1}% lower than {} without it)",
                d.component,
                d.dof,
                tuned(d),
                f(d.j),
                d.reduction_pct.unwrap_or(0.0),
                f(d.j_baseline)
            ),
        ),
        None => line(
            s,
            format_args!("best design: none improves on the unadapted loop"),
        ),
    }
}

/// The tuned values of a design (`k = 1.234`), `-` where none was tuned.
fn tuned(d: &Design) -> String {
    match &d.values {
        Some(v) => super::figures::param_label(&d.parameters.join(","), v),
        None => "-".into(),
    }
}
