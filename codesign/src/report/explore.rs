//! The exploration's part of `report.md`: "Where to add what" — the ranked designs as a table,
//! the chart of J reduction by DoF and component ([`super::bars`]), the skipped pairs with
//! their reasons, then the full study block of the best few designs.

use std::fmt::Write as _;

use super::figures::{Figure, param_label};
use super::markdown::{class, margin, study, table, yes};
use super::num;
use super::{FigureLinks, num_or_na};
use crate::explore::{Design, DesignStatus};
use crate::study::{RunResult, StudyOutput, StudyResult};

/// Designs given a full block in the report.
pub const BEST_BLOCKS: usize = 3;

/// File name of the overview chart.
pub const CHART_FILE: &str = "explore_reduction.svg";

/// A design with its study and evaluation, for a block.
pub struct Block<'a> {
    /// The design.
    pub design: &'a Design,
    /// Its study.
    pub study: &'a StudyResult,
    /// Its evaluation (figures need it).
    pub output: Option<&'a StudyOutput>,
}

/// The best designs that improve on the unadapted loop (at most [`BEST_BLOCKS`]), with their
/// evaluations: `outputs` as [`crate::engine::run_problem`] returns them (the studies', then
/// one per design with a study, in the designs' order).
pub fn blocks<'a>(result: &'a RunResult, outputs: &'a [StudyOutput]) -> Vec<Block<'a>> {
    let Some(designs) = &result.designs else {
        return Vec::new();
    };
    let mut next = result.studies.len();
    let mut out = Vec::new();
    for d in designs {
        let Some(s) = &d.study else {
            continue;
        };
        let output = outputs.get(next);
        next += 1;
        if d.improves() && out.len() < BEST_BLOCKS {
            out.push(Block {
                design: d,
                study: s,
                output,
            });
        }
    }
    out
}

/// The overview chart, when there are designs.
pub fn overview_figures(result: &RunResult) -> Vec<Figure> {
    let Some(designs) = result.designs.as_ref().filter(|d| !d.is_empty()) else {
        return Vec::new();
    };
    vec![Figure {
        file: CHART_FILE.into(),
        caption: "Reduction of J against the unadapted loop, by DoF and component (0 where \
                  nothing improves; n/a where inadmissible or skipped)"
            .into(),
        svg: super::bars::reduction_chart(designs),
    }]
}

fn status(d: &Design) -> String {
    match &d.reason {
        None => d.status.name().into(),
        Some(r) => format!("{}: {r}", d.status.name()),
    }
}

fn row(d: &Design) -> Vec<String> {
    let values = match &d.values {
        Some(v) => param_label(&d.parameters.join(","), v),
        None => "-".into(),
    };
    let m = d.margins.as_ref();
    vec![
        d.rank.to_string(),
        format!("`{}`", d.dof),
        format!("`{}`", d.component),
        class(d.baseline_class),
        values,
        num_or_na(d.j),
        num_or_na(d.reduction_pct),
        if d.status == DesignStatus::Skipped {
            "-".into()
        } else {
            yes(d.class_preserved).into()
        },
        m.map_or_else(|| "-".into(), |m| num(m.decay_rate)),
        m.map_or_else(|| "-".into(), |m| margin(m.gain_margin_db)),
        m.map_or_else(|| "-".into(), |m| margin(m.phase_margin_deg)),
        d.acceptable_range
            .map_or_else(|| "-".into(), |[a, b]| format!("[{}, {}]", num(a), num(b))),
        status(d),
    ]
}

fn winner_line(out: &mut String, designs: &[Design]) {
    match designs.first().filter(|d| d.improves()) {
        Some(d) => {
            let _ = writeln!(
                out,
                "**Best: `{}` at `{}`**, {}: J = {} against {} without it ({} % lower).\n",
                d.component,
                d.dof,
                param_label(&d.parameters.join(","), d.values.as_deref().unwrap_or(&[])),
                num_or_na(d.j),
                num_or_na(d.j_baseline),
                num_or_na(d.reduction_pct)
            );
        }
        None => out.push_str("No design improves on the unadapted loop.\n\n"),
    }
}

/// What each combination adds over its best part (nothing without combinations).
fn combinations(out: &mut String, designs: &[Design]) {
    let combos: Vec<&Design> = designs
        .iter()
        .filter(|d| !d.components.is_empty())
        .collect();
    if combos.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "Combinations: the best admissible singles at distinct DoFs designed together ({} \
         of them), each as a multi-component study started from its singles' optima and the \
         global sample of the whole box.\n",
        combos.len()
    );
    for d in combos {
        let parts: Vec<String> = d
            .components
            .iter()
            .map(|p| format!("`{}` at `{}`", p.component, p.dof))
            .collect();
        let gain = match &d.over_best_part {
            Some(b) => format!(
                "J = {} against {} with its best part alone (`{}` at `{}`, tuned on its own): \
                 {} % {}",
                num_or_na(d.j),
                num(b.j),
                b.component,
                b.dof,
                num(b.further_reduction_pct.abs()),
                if b.further_reduction_pct >= 0.0 {
                    "lower"
                } else {
                    "higher"
                }
            ),
            None => status(d),
        };
        let _ = writeln!(out, "- Rank {}: {}: {gain}.", d.rank, parts.join(" + "));
    }
    out.push('\n');
}

/// The section, when the run explored.
pub fn section(out: &mut String, result: &RunResult, outputs: &[StudyOutput], links: &FigureLinks) {
    let Some(designs) = &result.designs else {
        return;
    };
    let _ = writeln!(out, "## Where to add what\n");
    let ran = designs
        .iter()
        .filter(|d| d.study.is_some() && d.components.is_empty())
        .count();
    let singles = designs.iter().filter(|d| d.components.is_empty()).count();
    let _ = writeln!(
        out,
        "The exploration tried {ran} (DoF, component) pair{} ({} skipped), each tuned by the \
         same constrained search as a study, with the same disturbances, trials, cost and \
         constraints, against the unadapted loop (simulated once for every pair). Ranked by J, \
         lowest first; inadmissible and skipped pairs last, with the reason.\n",
        if ran == 1 { "" } else { "s" },
        singles - ran
    );
    winner_line(out, designs);
    combinations(out, designs);
    let header = [
        "Rank",
        "DoF",
        "Component",
        "baseline class",
        "tuned",
        "J",
        "reduction (%)",
        "class preserved",
        "decay rate",
        "GM (dB)",
        "PM (deg)",
        "acceptable range",
        "status",
    ]
    .map(String::from);
    let rows: Vec<Vec<String>> = designs.iter().map(row).collect();
    table(out, &header, &rows);
    for (file, caption) in &links.explore {
        let _ = writeln!(out, "![{caption}]({file})\n");
    }
    for (k, b) in blocks(result, outputs).iter().enumerate() {
        let heading = format!("## Design {}", b.design.rank);
        let l = links.designs.get(k).map(Vec::as_slice).unwrap_or(&[]);
        study(out, &heading, b.study, b.output, l);
    }
}
