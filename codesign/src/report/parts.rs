//! A multi-component study's combined design in the report and the summary: each part's
//! parameters and values at the optimum, and J of the combined design against the baseline and
//! against each part alone (the optimum with only that part fitted).

use std::fmt::Write as _;

use super::markdown::{cell, class, table};
use super::{num, num_or_na};
use crate::study::StudyResult;
use crate::study::parts::PartResult;

/// `J (r % lower)` or N/A.
fn j_text(j: Option<f64>, pct: Option<f64>) -> String {
    match (j, pct) {
        (Some(j), Some(p)) => format!("{} ({} % lower)", num(j), num(p)),
        (j, _) => num_or_na(j),
    }
}

/// The values of a part, `name = v` joined by `, `.
fn values(p: &PartResult) -> String {
    match &p.values {
        Some(v) => p
            .parameters
            .iter()
            .zip(v)
            .map(|(n, x)| format!("{n} = {}", num(*x)))
            .collect::<Vec<_>>()
            .join(", "),
        None => "N/A".into(),
    }
}

/// The Markdown block (nothing for a one-component study).
pub(super) fn markdown(out: &mut String, s: &StudyResult) {
    if s.components.is_empty() {
        return;
    }
    let _ = writeln!(out, "### Components designed together\n");
    let _ = writeln!(
        out,
        "Parameters (in the order of every `values` list): {}.\n",
        s.parameters
            .iter()
            .map(|p| format!("`{p}`"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let header = [
        "design",
        "DoF",
        "component",
        "values at the optimum",
        "J",
        "class",
        "admissible",
    ]
    .map(String::from);
    let mut rows = vec![vec![
        "baseline".into(),
        "".into(),
        "none".into(),
        "".into(),
        num_or_na(s.baseline.j),
        class(s.baseline.class),
        "yes".into(),
    ]];
    for p in &s.components {
        let a = p.alone.as_ref();
        rows.push(vec![
            format!("{} alone", cell(&p.dof)),
            format!("`{}`", cell(&p.dof)),
            format!("`{}`", cell(&p.component)),
            values(p),
            j_text(a.and_then(|a| a.j), a.and_then(|a| a.reduction_pct)),
            class(a.and_then(|a| a.class)),
            match a.map(|a| &a.violation) {
                Some(None) => "yes".into(),
                Some(Some(v)) => format!("no ({})", cell(&v.to_string())),
                None => "N/A".into(),
            },
        ]);
    }
    if let Some(o) = &s.optimum {
        rows.push(vec![
            "**combined**".into(),
            format!("`{}`", cell(&s.dof)),
            "".into(),
            "all of the above".into(),
            j_text(Some(o.j), Some(o.reduction_pct)),
            class(o.class),
            "yes".into(),
        ]);
    }
    table(out, &header, &rows);
    let best_alone = s
        .components
        .iter()
        .filter_map(|p| {
            let a = p.alone.as_ref()?;
            a.j.filter(|_| a.violation.is_none()).map(|j| (p, j))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let (Some(o), Some((p, j))) = (&s.optimum, best_alone) {
        let _ = writeln!(
            out,
            "The combination's J is {} against {} for its best admissible part alone (`{}` at `{}`): {} % lower.\n",
            num(o.j),
            num(j),
            cell(&p.component),
            cell(&p.dof),
            num(100.0 * (j - o.j) / j)
        );
    }
    let _ = writeln!(
        out,
        "\"Alone\" is the combined optimum with every other part at its baseline value (not re-optimised); its class is the first DoF's, its admissibility checks every adapted DoF.\n"
    );
}

/// The summary's lines (nothing for a one-component study).
pub(super) fn summary(s: &mut String, st: &StudyResult) {
    if st.components.is_empty() {
        return;
    }
    let _ = writeln!(s, "  components designed together:");
    for p in &st.components {
        let a = p.alone.as_ref();
        let _ = writeln!(
            s,
            "    {} at {}: {}; alone J = {}{}",
            p.component,
            p.dof,
            values(p),
            j_text(a.and_then(|a| a.j), a.and_then(|a| a.reduction_pct)),
            match a.and_then(|a| a.violation.as_ref()) {
                Some(v) => format!(" (not admissible: {v})"),
                None => String::new(),
            }
        );
    }
    if let Some(o) = &st.optimum {
        let _ = writeln!(
            s,
            "    combined: J = {} ({} % lower than the baseline's {})",
            num(o.j),
            num(o.reduction_pct),
            num_or_na(st.baseline.j)
        );
    }
}
