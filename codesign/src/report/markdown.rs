//! `report.md`: the controller, then per study the fit-cost table of the baseline (the paper's
//! Table 4), the component suggestions, the sweep table (Table 5, `N/A` where trials failed),
//! the stability boundaries, admissible interval, optimum, acceptable range, verification and
//! links to the figures.

use std::fmt::Write as _;

use num_complex::Complex64;

use super::{SIG_DIGITS, num, num_or_na};
use crate::fit::Family;
use crate::study::{IntervalLimit, RunResult, StudyOutput, StudyResult};

/// A table cell: `|` escaped, line breaks flattened.
pub(super) fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

pub(super) fn class(c: Option<Family>) -> String {
    c.map_or_else(|| "N/A".into(), |f| f.name().to_string())
}

pub(super) fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn complex(re: f64, im: f64) -> String {
    crate::format::complex_sig(re, im, SIG_DIGITS)
}

fn eigen_pair(e: &[Complex64; 2]) -> String {
    crate::format::eigen_pair_sig(e, SIG_DIGITS)
}

/// A margin: the number, `inf`, or `N/A`.
pub(super) fn margin(m: crate::control::MarginValue) -> String {
    crate::format::margin(m.value(), num)
}

/// Decay rate, gain, phase and delay margins in words.
pub(super) fn margins_text(m: &crate::control::Margins) -> String {
    format!(
        "decay rate {} 1/s, gain margin {} dB, phase margin {} deg, delay margin {} s",
        num(m.decay_rate),
        margin(m.gain_margin_db),
        margin(m.phase_margin_deg),
        margin(m.delay_margin_s)
    )
}

pub(super) fn interval(r: Option<[f64; 2]>) -> String {
    r.map_or_else(
        || "none".into(),
        |[a, b]| format!("[{}, {}]", num(a), num(b)),
    )
}

pub(super) fn table(out: &mut String, header: &[String], rows: &[Vec<String>]) {
    let _ = writeln!(
        out,
        "| {} |",
        header
            .iter()
            .map(|h| cell(h))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(out, "|{}", " --- |".repeat(header.len()));
    for r in rows {
        let _ = writeln!(
            out,
            "| {} |",
            r.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")
        );
    }
    out.push('\n');
}

/// The report text. With `figures`, it links the figures [`super::write_report`] writes (the
/// ones [`super::figures::study_figures`] produces). Pure and deterministic; timings are left
/// out.
pub fn render_markdown(
    problem_name: &str,
    result: &RunResult,
    outputs: &[StudyOutput],
    figures: bool,
) -> String {
    let links = if figures {
        super::Figures::of(result, outputs).links()
    } else {
        super::FigureLinks::default()
    };
    render_with_links(problem_name, result, outputs, &links)
}

/// [`render_markdown`] with the figures given as `(file, caption)` (see [`super::FigureLinks`]).
pub fn render_with_links(
    problem_name: &str,
    result: &RunResult,
    outputs: &[StudyOutput],
    links: &super::FigureLinks,
) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Co-design report: {problem_name}\n");
    let _ = writeln!(
        out,
        "Problem `{}`, {}. Numbers are shown to {SIG_DIGITS} significant digits; `N/A` marks a value \
         where some trial failed.\n",
        result.problem,
        contents(result)
    );
    controller(&mut out, result);
    for (i, s) in result.studies.iter().enumerate() {
        let heading = format!("## Study {i}");
        study(
            &mut out,
            &heading,
            s,
            outputs.get(i),
            links.studies.get(i).map(Vec::as_slice).unwrap_or(&[]),
        );
    }
    super::explore::section(&mut out, result, outputs, links);
    out
}

/// What the report holds: "2 studies", "an exploration of 9 designs", or both.
fn contents(r: &RunResult) -> String {
    let plural =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let studies = plural(r.studies.len(), "study", "studies");
    match &r.designs {
        None => studies,
        Some(d) => {
            let explore = format!("an exploration of {}", plural(d.len(), "design", "designs"));
            if r.studies.is_empty() {
                explore
            } else {
                format!("{studies} and {explore}")
            }
        }
    }
}

fn controller(out: &mut String, r: &RunResult) {
    let c = &r.controller;
    let _ = writeln!(out, "## Controller\n");
    let _ = write!(out, "Kind: `{}`.", c.kind);
    if let Some(res) = c.residual_rel {
        let _ = write!(out, " Relative Riccati residual: {}.", num(res));
    }
    if let Some(u0) = &c.u0 {
        let v: Vec<String> = u0.iter().map(|x| num(*x)).collect();
        let _ = write!(
            out,
            " Feed-forward u0 = [{}] (the input that holds the operating point).",
            v.join(", ")
        );
    }
    out.push_str("\n\n");
    let cols = c.gain.iter().map(Vec::len).max().unwrap_or(0);
    if cols > 0 {
        let _ = writeln!(out, "Gain K (`u = -K (x - x_ref)`):\n");
        let mut header = vec!["K".to_string()];
        header.extend((1..=cols).map(|j| format!("x{j}")));
        let rows: Vec<Vec<String>> = c
            .gain
            .iter()
            .enumerate()
            .map(|(i, row)| {
                let mut v = vec![format!("u{}", i + 1)];
                v.extend((0..cols).map(|j| row.get(j).map_or_else(String::new, |x| num(*x))));
                v
            })
            .collect();
        table(out, &header, &rows);
    }
    if !c.closed_loop_eigenvalues.is_empty() {
        let ev: Vec<String> = c
            .closed_loop_eigenvalues
            .iter()
            .map(|[re, im]| complex(*re, *im))
            .collect();
        let _ = writeln!(
            out,
            "Closed-loop eigenvalues (nominal linearisation): {}.\n",
            ev.join(", ")
        );
    }
}

/// Disturbance names of a study, from the sweep rows or the baseline evaluation.
fn disturbance_names(s: &StudyResult, o: Option<&StudyOutput>) -> Vec<String> {
    if let Some(r) = s.sweep.iter().max_by_key(|r| r.per_disturbance.len())
        && !r.per_disturbance.is_empty()
    {
        return r.per_disturbance.iter().map(|d| d.name.clone()).collect();
    }
    o.map(|o| {
        o.baseline
            .per_disturbance
            .iter()
            .map(|d| d.name.clone())
            .collect()
    })
    .unwrap_or_default()
}

/// One study's block under `heading` (`## Study 0`, `## Design 1`).
pub(super) fn study(
    out: &mut String,
    heading: &str,
    s: &StudyResult,
    o: Option<&StudyOutput>,
    links: &[(String, String)],
) {
    let params: Vec<String> = s
        .parameter
        .split(',')
        .map(|p| p.trim().to_string())
        .collect();
    let _ = writeln!(
        out,
        "{heading}: DoF `{}`, component `{}`, parameter `{}`\n",
        s.dof, s.component, s.parameter
    );
    let names = disturbance_names(s, o);
    baseline_section(out, s, o, &params, &names);
    suggestions_section(out, s);
    sweep_section(out, s, &params, &names);
    outcome_section(out, s, &params);
    super::environments::environments_section(out, s);
    if !links.is_empty() {
        let _ = writeln!(out, "### Figures\n");
        for (file, caption) in links {
            let _ = writeln!(out, "![{caption}]({file})\n");
        }
    }
}

/// The paper's Table 4: the baseline portrait's fit costs, and the decided class.
fn baseline_section(
    out: &mut String,
    s: &StudyResult,
    o: Option<&StudyOutput>,
    params: &[String],
    names: &[String],
) {
    let _ = writeln!(out, "### Baseline classification (cf. Table 4)\n");
    let b = &s.baseline;
    let bvals: Vec<String> = params
        .iter()
        .zip(&b.value)
        .map(|(p, v)| format!("{p} = {}", num(*v)))
        .collect();
    let _ = writeln!(
        out,
        "Baseline: {}; J = {}, RMS u = {}.\n",
        bvals.join(", "),
        num_or_na(b.j),
        num_or_na(b.rms_u)
    );
    for p in &b.portraits {
        let _ = writeln!(
            out,
            "Portrait of `{}`: {} trial(s) averaged, {} samples over {} s, peak |q| = {}, peak |qdot| = {}.",
            p.disturbance,
            p.trials,
            p.samples,
            num(p.duration),
            num(p.q_peak),
            num(p.qdot_peak)
        );
    }
    if !b.portraits.is_empty() {
        out.push('\n');
    }
    fit_table(out, b, o);
    let _ = writeln!(
        out,
        "Decided class: **{}** (rule `{}`); the paper's rule (argmin C): {}.",
        class(b.class),
        b.rule.map_or("N/A", |r| r.name()),
        class(b.paper_argmin)
    );
    if !b.classes.is_empty() {
        let per: Vec<String> = b
            .classes
            .iter()
            .enumerate()
            .map(|(k, c)| {
                format!(
                    "{}: {}",
                    names.get(k).cloned().unwrap_or_else(|| format!("#{k}")),
                    class(*c)
                )
            })
            .collect();
        let _ = writeln!(out, "Class per disturbance: {}.", per.join(", "));
    }
    out.push('\n');
    if let Some(r) = &s.recorded_baseline {
        recorded_section(out, r, names);
    }
}

fn params_text(p: &std::collections::BTreeMap<String, f64>) -> String {
    p.iter()
        .map(|(n, v)| format!("{n} = {}", num(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Steps 1-2 from recordings: each file's class, the average, and whether the model agrees.
fn recorded_section(out: &mut String, r: &crate::recorded::RecordedSummary, names: &[String]) {
    let _ = writeln!(
        out,
        "### Baseline from recordings (steps 1-2 from the experiment)\n"
    );
    let header: Vec<String> = [
        "File",
        "Format",
        "Window samples",
        "Class",
        "Confidence",
        "Template",
        "Velocity",
    ]
    .map(String::from)
    .to_vec();
    let rows: Vec<Vec<String>> = r
        .files
        .iter()
        .map(|f| {
            vec![
                format!("`{}`", f.file),
                f.format.clone(),
                f.samples.to_string(),
                f.class.to_string(),
                format!("{:.3}", f.confidence),
                params_text(&f.params),
                f.velocity.to_string(),
            ]
        })
        .collect();
    table(out, &header, &rows);
    if let Some(a) = &r.average {
        let _ = writeln!(
            out,
            "Trial average of {} recordings (aligned {}; grid dt = {} s, {} samples, {} s; spread {}): **{}**.\n",
            a.trials,
            r.alignment,
            num(a.dt),
            a.samples,
            num(a.duration),
            num(a.spread),
            a.class
        );
    }
    let _ = writeln!(
        out,
        "The study goes by the recorded class, **{}** ({}; rule `{}`): step 3's ranking and \
         step 5's class constraint use it.",
        r.class,
        params_text(&r.params),
        r.rule
    );
    let model: Vec<String> = r
        .model_classes
        .iter()
        .enumerate()
        .map(|(k, c)| {
            format!(
                "{}: {}",
                names.get(k).cloned().unwrap_or_else(|| format!("#{k}")),
                class(*c)
            )
        })
        .collect();
    if r.model_agrees {
        let _ = writeln!(
            out,
            "The model's simulated baseline has the same class at every disturbance ({}).\n",
            model.join(", ")
        );
    } else {
        let _ = writeln!(
            out,
            "**The model's simulated baseline does not have the recorded class** ({}): the model \
             does not reproduce the experiment, and no candidate is admissible where it keeps \
             the model's class instead.\n",
            model.join(", ")
        );
    }
}

/// Every family's fit of the baseline portrait (from the full classification when kept).
fn fit_table(out: &mut String, b: &crate::study::result::Baseline, o: Option<&StudyOutput>) {
    let header: Vec<String> = ["Family", "C", "Parameters", "Eigenvalues"]
        .map(String::from)
        .to_vec();
    match o.and_then(|o| o.baseline.classification.as_ref()) {
        Some(c) => {
            let rows: Vec<Vec<String>> = c
                .fits
                .iter()
                .map(|f| {
                    let name = if Some(f.family) == b.class {
                        format!("**{}**", f.family)
                    } else {
                        f.family.to_string()
                    };
                    let ps: Vec<String> = f
                        .params
                        .iter()
                        .map(|(n, v)| format!("{n} = {}", num(*v)))
                        .collect();
                    vec![name, num(f.cost), ps.join(", "), eigen_pair(&f.eigenvalues)]
                })
                .collect();
            table(out, &header, &rows);
        }
        None if !b.costs.is_empty() => {
            let rows: Vec<Vec<String>> = b
                .costs
                .iter()
                .map(|(f, c)| vec![f.clone(), num(*c), String::new(), String::new()])
                .collect();
            table(out, &header, &rows);
        }
        None => out.push_str(
            "No fit of the baseline portrait (every trial failed or the portrait was not kept).\n\n",
        ),
    }
}

/// Step 3's ranking.
fn suggestions_section(out: &mut String, s: &StudyResult) {
    let _ = writeln!(out, "### Component suggestions\n");
    if s.suggestions.is_empty() {
        out.push_str("No component in the library suits the baseline class.\n\n");
        return;
    }
    let rows: Vec<Vec<String>> = s
        .suggestions
        .iter()
        .enumerate()
        .map(|(k, g)| {
            vec![
                (k + 1).to_string(),
                format!("`{}`", g.component),
                num(g.score),
                g.reason.clone(),
            ]
        })
        .collect();
    table(
        out,
        &["Rank", "Component", "Score", "Reason"].map(String::from),
        &rows,
    );
}

/// The paper's Table 5: the sweep, the failed trials, the best grid value per disturbance.
fn sweep_section(out: &mut String, s: &StudyResult, params: &[String], names: &[String]) {
    let _ = writeln!(out, "### Sweep (cf. Table 5)\n");
    if s.sweep.is_empty() {
        out.push_str("No sweep rows.\n\n");
    } else {
        sweep_table(out, s, params, names);
        failed_notes(out, s);
    }
    if !s.per_disturbance_optimum.is_empty() {
        let _ = writeln!(out, "Best grid value per disturbance:\n");
        let rows: Vec<Vec<String>> = s
            .per_disturbance_optimum
            .iter()
            .map(|d| vec![d.disturbance.clone(), num_or_na(d.value), num_or_na(d.j)])
            .collect();
        table(
            out,
            &["Disturbance".to_string(), params[0].clone(), "J".into()],
            &rows,
        );
    }
}

fn sweep_table(out: &mut String, s: &StudyResult, params: &[String], names: &[String]) {
    let codesign = s.sweep.iter().any(|r| r.j_codesign.is_some());
    let mut header = params.to_vec();
    header.extend(
        [
            "J",
            "J std",
            "RMS u",
            "class",
            "feasible",
            "class preserved",
            "decay rate",
            "GM (dB)",
            "PM (deg)",
            "admissible",
        ]
        .map(String::from),
    );
    header.extend(names.iter().map(|n| format!("J {n}")));
    let envs: Vec<&str> = s
        .baseline
        .environments
        .iter()
        .map(|e| e.name.as_str())
        .collect();
    header.extend(envs.iter().map(|n| format!("J {n}")));
    if codesign {
        header.push("J co-design".into());
    }
    let rows: Vec<Vec<String>> = s
        .sweep
        .iter()
        .map(|r| {
            let mut v: Vec<String> = (0..params.len())
                .map(|k| r.values.get(k).map_or_else(String::new, |x| num(*x)))
                .collect();
            v.extend([
                num_or_na(r.j),
                num_or_na(r.j_std),
                num_or_na(r.rms_u),
                class(r.class),
                yes(r.feasible).to_string(),
                yes(r.class_preserved).to_string(),
                num(r.margins.decay_rate),
                margin(r.margins.gain_margin_db),
                margin(r.margins.phase_margin_deg),
                match &r.violation {
                    None => "yes".to_string(),
                    Some(v) => format!("no: {v}"),
                },
            ]);
            v.extend(
                (0..names.len())
                    .map(|k| num_or_na(r.per_disturbance.get(k).and_then(|d| d.j_mean))),
            );
            v.extend((0..envs.len()).map(|k| num_or_na(r.environments.get(k).and_then(|e| e.j))));
            if codesign {
                v.push(num_or_na(r.j_codesign));
            }
            v
        })
        .collect();
    table(out, &header, &rows);
}

fn failed_notes(out: &mut String, s: &StudyResult) {
    let mut notes = Vec::new();
    for r in &s.sweep {
        for d in r.per_disturbance.iter().filter(|d| d.failures > 0) {
            let why = if d.reasons.is_empty() {
                String::new()
            } else {
                let r: Vec<String> = d.reasons.iter().map(ToString::to_string).collect();
                format!(" ({})", r.join("; "))
            };
            notes.push(format!(
                "- {}: `{}`: {}/{} trials failed{why}",
                super::figures::param_label(&s.parameter, &r.values),
                d.name,
                d.failures,
                d.trials
            ));
        }
    }
    if !notes.is_empty() {
        let _ = writeln!(out, "Failed trials:\n\n{}\n", notes.join("\n"));
    }
}

/// Boundaries, interval, optimum, acceptable range, verification.
fn outcome_section(out: &mut String, s: &StudyResult, params: &[String]) {
    let _ = writeln!(out, "### Outcome\n");
    let bounds = if s.stability_boundaries.is_empty() {
        "none found".to_string()
    } else {
        s.stability_boundaries
            .iter()
            .map(|v| format!("{} = {}", params[0], num(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(out, "- Stability boundaries: {bounds}");
    let c = &s.constraints;
    let _ = writeln!(
        out,
        "- Constraints: decay rate >= {} 1/s, gain margin >= {} dB, phase margin >= {} deg{}{}{}",
        num(c.min_decay_rate),
        num(c.min_gain_margin_db),
        num(c.min_phase_margin_deg),
        if c.settle_within_horizon {
            ", settle within the horizon"
        } else {
            ""
        },
        c.max_rms_u
            .map(|v| format!(", RMS u <= {}", num(v)))
            .unwrap_or_default(),
        c.max_peak
            .iter()
            .map(|(k, v)| format!(", peak |{k}| <= {}", num(*v)))
            .collect::<String>()
    );
    let _ = writeln!(
        out,
        "- Baseline margins: {}",
        margins_text(&s.baseline.margins)
    );
    let limits =
        |l: &Option<IntervalLimit>| l.as_ref().map_or_else(|| "-".into(), ToString::to_string);
    let _ = writeln!(
        out,
        "- Admissible interval: {} (ends: {} / {})",
        interval(s.admissible_interval),
        limits(&s.admissible_interval_limits[0]),
        limits(&s.admissible_interval_limits[1])
    );
    match &s.optimum {
        Some(opt) => {
            let _ = write!(
                out,
                "- Optimum: {}, J = {} (reduction {} %), RMS u = {} (reduction {} %), class {}, method `{}`",
                super::figures::param_label(&s.parameter, &opt.values),
                num(opt.j),
                num(opt.reduction_pct),
                num(opt.rms_u),
                num(opt.rms_u_reduction_pct),
                class(opt.class),
                opt.method
            );
            if let Some(jc) = opt.j_codesign {
                let _ = write!(out, ", J with the LQR re-designed = {}", num(jc));
            }
            out.push('\n');
            let _ = writeln!(out, "  - margins: {}", margins_text(&opt.margins));
            let _ = writeln!(
                out,
                "  - active constraint: {}",
                opt.active_constraint
                    .as_ref()
                    .map_or_else(|| "none (an interior optimum)".into(), ToString::to_string)
            );
        }
        None => out.push_str("- Optimum: none (no admissible candidate)\n"),
    }
    if let Some(f) = &s.fixed_gain_optimum {
        let _ = writeln!(
            out,
            "- Optimum with the controller held fixed (beside the co-design one): {}, J = {} (reduction {} %), active constraint {}",
            super::figures::param_label(&s.parameter, &f.values),
            num(f.j),
            num(f.reduction_pct),
            f.active_constraint
                .as_ref()
                .map_or_else(|| "none".into(), ToString::to_string)
        );
    }
    let _ = writeln!(out, "- Acceptable range: {}", interval(s.acceptable_range));
    let _ = writeln!(out, "- Verified: {}", yes(s.verified));
    if let Some(v) = &s.verification {
        verification_lines(out, v);
    }
    let _ = writeln!(
        out,
        "- Evaluations: {} (classified: {})\n",
        s.evaluations, s.classifications
    );
    regions_table(out, s);
}

/// The global phase's admissible regions, one row each (nothing without them).
fn regions_table(out: &mut String, s: &StudyResult) {
    if s.regions.is_empty() {
        return;
    }
    let point = |v: &[f64]| match v {
        [x] => num(*x),
        _ => format!(
            "({})",
            v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
        ),
    };
    let rows: Vec<Vec<String>> = s
        .regions
        .iter()
        .map(|r| {
            let limits: Vec<String> = r.limits.iter().map(ToString::to_string).collect();
            vec![
                format!("{} to {}", point(&r.lo), point(&r.hi)),
                limits.join(" / "),
                r.points.to_string(),
                r.best.as_deref().map_or_else(|| "none".into(), point),
                num_or_na(r.j),
                r.method.map_or_else(|| "-".into(), |m| m.to_string()),
            ]
        })
        .collect();
    let _ = writeln!(
        out,
        "Admissible regions of the global search over the bounds (the best point of any wins):\n"
    );
    let header = [
        "region",
        "bounded by",
        "points",
        "best",
        "J",
        "local search",
    ];
    table(out, &header.map(String::from), &rows);
}

fn verification_lines(out: &mut String, v: &crate::study::verify::Verification) {
    let _ = writeln!(
        out,
        "  - re-simulated without the cache: J = {} (relative difference {})",
        num_or_na(v.j_resimulated),
        num_or_na(v.resimulation_rel_diff)
    );
    let o = &v.out_of_sample;
    let _ = writeln!(
        out,
        "  - out of sample ({} trials; {}): J = {} against the baseline's {}",
        o.trials,
        o.seeds,
        num_or_na(o.j),
        num_or_na(o.j_baseline)
    );
    let _ = writeln!(
        out,
        "  - second integration route ({}): J = {} (relative difference {})",
        v.integration.route,
        num_or_na(v.integration.j),
        num_or_na(v.integration.rel_diff)
    );
    for f in &v.failures {
        let _ = writeln!(out, "  - failed: {f}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contains_the_tables_and_na() {
        let (r, o) = crate::report::tests::sample();
        let md = render_markdown("toy", &r, &o, true);
        assert!(md.starts_with("# Co-design report: toy"));
        assert!(
            md.contains("| K | x1 | x2 |") && md.contains("| u1 | 3.000 | 1.500 |"),
            "{md}"
        );
        assert!(md.contains("-1.000 + 2.000i, -1.000 - 2.000i"));
        // Table 4: every family with its C
        assert!(md.contains("| Family | C | Parameters | Eigenvalues |"));
        for f in Family::ALL {
            assert!(
                md.contains(&format!("| {f} |")) || md.contains(&format!("| **{f}** |")),
                "{f} row"
            );
        }
        assert!(md.contains("| **spiral** |"));
        assert!(md.contains("Decided class: **spiral**"));
        // Table 5 with N/A for the failed row
        assert!(md.contains("| k | J | J std | RMS u | class | feasible | class preserved | decay rate | GM (dB) | PM (deg) | admissible | J impulse | J step |"), "{md}");
        assert!(md.contains("| 1.000 | 1.200 | 0.1200 |"));
        let failed = md
            .lines()
            .find(|l| l.starts_with("| 1.500 |"))
            .expect("failed row");
        assert!(
            failed.contains("| N/A | N/A | N/A | spiral | no |"),
            "{failed}"
        );
        assert!(md.contains("- k = 1.500: `impulse`: 1/2 trials failed (diverged)"));
        // reason with a pipe is escaped
        assert!(md.contains("stiffness \\| for a spiral"));
        assert!(md.contains("- Stability boundaries: k = 1.400"));
        assert!(md.contains("- Admissible interval: [0, 1.400] (ends: bounds / min_decay_rate)"));
        assert!(md.contains("- Constraints: decay rate >= 0.1250 1/s, gain margin >= 6.000 dB, phase margin >= 30.00 deg"));
        assert!(md.contains("  - margins: decay rate 0.4000 1/s, gain margin 8.000 dB, phase margin 55.00 deg, delay margin inf s"));
        assert!(md.contains("  - active constraint: min_decay_rate"));
        assert!(
            failed.contains("| no: trial failed: diverged |"),
            "{failed}"
        );
        assert!(md.contains(
            "- Optimum: k = 1.000, J = 1.200 (reduction 40.00 %), RMS u = 1.095 (reduction 22.54 %)"
        ));
        assert!(md.contains("- Acceptable range: [0.1000, 1.300]"));
        assert!(md.contains("- Verified: yes"));
        assert!(md.contains("| step | N/A | N/A |"));
        assert!(md.contains("![Baseline trial-averaged portrait"));
        assert!(
            md.contains("(cost_vs_p_0_knee.svg)") && md.contains("(portraits_by_p_0_knee.svg)")
        );
        assert_eq!(md, render_markdown("toy", &r, &o, true), "deterministic");
        assert!(!md.contains("NaN"));
    }

    #[test]
    fn without_outputs_uses_the_baseline_costs() {
        let (r, _) = crate::report::tests::sample();
        let md = render_markdown("toy", &r, &[], false);
        assert!(md.contains("| spiral |"));
        assert!(!md.contains("### Figures"));
        assert!(md.contains("| 1.500 |"));
    }
}
