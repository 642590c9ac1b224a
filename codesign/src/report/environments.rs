//! The per-environment table of a study with `[[environment]]` (report and terminal summary):
//! J of the baseline and of the optimum in each environment, and whether the optimum is
//! admissible there. Nothing is written for a problem without environments.

use std::fmt::Write;

use super::num_or_na;
use crate::study::result::{EnvironmentJ, StudyResult};

/// One environment's line: `(name, J baseline, J optimum, admissible at the optimum)`.
type Row = (String, Option<f64>, Option<f64>, Option<bool>);

/// One row per environment.
fn rows(s: &StudyResult) -> Vec<Row> {
    let opt: &[EnvironmentJ] = s.optimum.as_ref().map_or(&[], |o| &o.environments);
    s.baseline
        .environments
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let o = opt.get(i);
            (
                b.name.clone(),
                b.j,
                o.and_then(|o| o.j),
                o.and_then(|o| o.admissible),
            )
        })
        .collect()
}

fn change(b: Option<f64>, o: Option<f64>) -> String {
    match (b, o) {
        (Some(b), Some(o)) if b.abs() > 0.0 => format!("{:+.1} %", 100.0 * (o - b) / b),
        _ => "N/A".into(),
    }
}

fn yes_no(a: Option<bool>) -> &'static str {
    match a {
        Some(true) => "yes",
        Some(false) => "no",
        None => "N/A",
    }
}

/// The Markdown section (`### Environments`).
pub fn environments_section(out: &mut String, s: &StudyResult) {
    let rows = rows(s);
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "### Environments\n\nEvery trial runs in every environment with the controller designed on \
         the nominal problem; J is the mean over environments x disturbances x trials, and a \
         candidate is admissible when it is in every environment.\n"
    );
    let _ = writeln!(
        out,
        "| environment | J baseline | J optimum | change | admissible at the optimum |\n|---|---|---|---|---|"
    );
    for (name, b, o, a) in &rows {
        let _ = writeln!(
            out,
            "| {name} | {} | {} | {} | {} |",
            num_or_na(*b),
            num_or_na(*o),
            change(*b, *o),
            yes_no(*a)
        );
    }
    out.push('\n');
}

/// The terminal summary's lines.
pub fn environments_lines(out: &mut String, s: &StudyResult) {
    let rows = rows(s);
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(out, "  environments (J baseline -> optimum):");
    for (name, b, o, a) in &rows {
        let _ = writeln!(
            out,
            "    {name}: {} -> {} ({}; admissible: {})",
            num_or_na(*b),
            num_or_na(*o),
            change(*b, *o),
            yes_no(*a)
        );
    }
}
