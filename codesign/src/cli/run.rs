//! `codesign run [PROBLEM.toml] [--out DIR] [--json] [--jobs N] [--quiet]`: the whole method on
//! a problem file (the embedded paper simulation study by default), a readable summary, and the
//! report folder (report.md, result.json, CSV, SVG figures), written atomically.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use super::{CliError, CliResult};
use crate::engine::run_problem;
use crate::problem::{self, DEFAULT_PROBLEM, Problem, Source};
use crate::study::{RunResult, StudyOutput};

/// Arguments of `codesign run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Problem file (TOML); without it, the embedded paper simulation study.
    pub problem: Option<PathBuf>,
    /// Output folder for report.md, result.json, CSV and figures (default: out/ and the problem
    /// name as a safe folder name: ASCII letters, digits, -, _ and . kept, others and leading
    /// dots replaced by _).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the result document as JSON instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Do not write the report folder.
    #[arg(long)]
    pub no_write: bool,
    /// Keep simulations in this folder across runs (content-hash keyed): a rerun that changes
    /// only the cost or fit settings re-uses them.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Stop after this stage (simulate, portrait, fit, classify, suggest, optimise, verify,
    /// report); before `report` no files are written.
    #[arg(long, value_enum, default_value = "report")]
    pub until: crate::study::Stage,
}

/// Loads the problem given, or the embedded default.
pub fn load_problem(path: Option<&PathBuf>) -> Result<(Problem, String), CliError> {
    match path {
        Some(p) => {
            let prob = problem::load(p).map_err(|e| CliError::input(e.to_string()))?;
            Ok((prob, p.display().to_string()))
        }
        None => {
            let name = "<embedded paper-simulation.toml>";
            let src = Source {
                name,
                text: DEFAULT_PROBLEM,
            };
            let prob = Problem::from_source(&src, "paper-simulation", None)
                .map_err(|e| CliError::input(e.to_string()))?;
            Ok((prob, name.to_string()))
        }
    }
}

/// Sets the global thread count.
pub fn set_jobs(jobs: Option<usize>) -> Result<(), CliError> {
    if let Some(n) = jobs {
        if n == 0 {
            return Err(CliError::input(
                "--jobs: expected a positive number of threads",
            ));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| CliError::Internal(anyhow::anyhow!("cannot set up {n} threads: {e}")))?;
    }
    Ok(())
}

fn margin(m: crate::control::MarginValue) -> String {
    match m.value() {
        Some(v) if v.is_infinite() => "inf".into(),
        Some(v) => format!("{v:.2}"),
        None => "N/A".into(),
    }
}

fn f(v: Option<f64>) -> String {
    match v {
        Some(x) => format!("{x:.4}"),
        None => "N/A".into(),
    }
}

/// The readable summary.
pub fn summary(r: &RunResult) -> String {
    let mut s = String::new();
    s.push_str(&format!("problem: {}\n", r.problem));
    let gain: Vec<String> = r
        .controller
        .gain
        .iter()
        .map(|row| {
            row.iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    s.push_str(&format!(
        "controller ({}): K = [{}]\n",
        r.controller.kind,
        gain.join("; ")
    ));
    if let Some(u0) = &r.controller.u0 {
        let v: Vec<String> = u0.iter().map(|x| format!("{x:.4}")).collect();
        s.push_str(&format!("feed-forward u0 = [{}]\n", v.join(" ")));
    }
    for st in &r.studies {
        s.push_str(&format!(
            "\nstudy: DoF {} with {} (parameter {})\n",
            st.dof, st.component, st.parameter
        ));
        s.push_str(&format!(
            "  baseline class: {} (rule {}, paper's argmin {})\n",
            st.baseline
                .class
                .map(|c| c.to_string())
                .unwrap_or_else(|| "N/A".into()),
            st.baseline.rule.map_or("-", |r| r.name()),
            st.baseline
                .paper_argmin
                .map(|c| c.to_string())
                .unwrap_or_else(|| "-".into()),
        ));
        if let Some(r) = &st.recorded_baseline {
            s.push_str(&recorded_line(r));
        }
        if !st.baseline.costs.is_empty() {
            s.push_str("  fit costs C (Table 4):");
            let mut costs: Vec<_> = st.baseline.costs.iter().collect();
            costs.sort_by(|a, b| a.1.total_cmp(b.1));
            for (k, v) in costs {
                s.push_str(&format!(" {k} {v:.4};"));
            }
            s.push('\n');
        }
        if let Some(sg) = st.suggestions.first() {
            s.push_str(&format!(
                "  suggested components: {}\n",
                st.suggestions
                    .iter()
                    .take(4)
                    .map(|x| x.component.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            let _ = sg;
        }
        s.push_str(&format!(
            "  {:>10} {:>12} {:>10} {:>10} {:>10} {:>6} {:>8} {:>7} {:>7}  {}\n",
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
        ));
        for row in &st.sweep {
            s.push_str(&format!(
                "  {:>10.4} {:>12} {:>10} {:>10} {:>10} {:>6} {:>8.4} {:>7} {:>7}  {}\n",
                row.value,
                f(row.j),
                f(row.j_std),
                f(row.rms_u),
                row.class
                    .map(|c| c.to_string())
                    .unwrap_or_else(|| "N/A".into()),
                if row.class_preserved { "yes" } else { "no" },
                row.margins.decay_rate,
                margin(row.margins.gain_margin_db),
                margin(row.margins.phase_margin_deg),
                match &row.violation {
                    None => "yes".to_string(),
                    Some(v) => format!("no ({v})"),
                }
            ));
        }
        let c = &st.constraints;
        s.push_str(&format!(
            "  constraints: decay rate >= {:.4} 1/s, gain margin >= {:.2} dB, phase margin >= {:.1} deg\n",
            c.min_decay_rate, c.min_gain_margin_db, c.min_phase_margin_deg
        ));
        if !st.stability_boundaries.is_empty() {
            s.push_str(&format!(
                "  linearised loop changes stability at {:?}\n",
                st.stability_boundaries
                    .iter()
                    .map(|b| (b * 1e4).round() / 1e4)
                    .collect::<Vec<_>>()
            ));
        }
        match &st.optimum {
            Some(o) => s.push_str(&format!(
                "  optimum {} = {:.4}: J = {:.4} ({:.1}% lower), RMS u {:.4} ({:.1}% lower), class {} [{}]\n",
                st.parameter,
                o.value,
                o.j,
                o.reduction_pct,
                o.rms_u,
                o.rms_u_reduction_pct,
                o.class.map(|c| c.to_string()).unwrap_or_else(|| "N/A".into()),
                o.method
            )),
            None => s.push_str("  no admissible candidate improves on the baseline\n"),
        }
        if let Some(o) = &st.optimum {
            let m = &o.margins;
            s.push_str(&format!(
                "  at the optimum: decay rate {:.4} 1/s, gain margin {} dB, phase margin {} deg, delay margin {} s; active constraint: {}\n",
                m.decay_rate,
                margin(m.gain_margin_db),
                margin(m.phase_margin_deg),
                margin(m.delay_margin_s),
                o.active_constraint
                    .as_ref()
                    .map_or_else(|| "none (interior)".into(), ToString::to_string)
            ));
        }
        if let Some(o) = &st.fixed_gain_optimum {
            s.push_str(&format!(
                "  with the controller held fixed: {} = {:.4}, J = {:.4} ({:.1}% lower)\n",
                st.parameter, o.value, o.j, o.reduction_pct
            ));
        }
        if let Some([a, b]) = st.acceptable_range {
            s.push_str(&format!("  acceptable range: [{a:.4}, {b:.4}]\n"));
        }
        s.push_str(&format!("  verified: {}\n", st.verified));
    }
    if let Some(designs) = &r.designs {
        explore_summary(&mut s, designs);
    }
    s
}

/// The exploration's designs, one line each, then the winner in one line.
fn explore_summary(s: &mut String, designs: &[crate::explore::Design]) {
    s.push_str(&format!(
        "\nexplore: {} designs, best first\n",
        designs.len()
    ));
    s.push_str(&format!(
        "  {:>4} {:>12} {:>30} {:>28} {:>12} {:>9}  {}\n",
        "rank", "DoF", "component", "tuned", "J", "red. %", "status"
    ));
    let tuned = |d: &crate::explore::Design| match &d.values {
        Some(v) => crate::report::figures::param_label(&d.parameters.join(","), v),
        None => "-".into(),
    };
    for d in designs {
        let status = match &d.reason {
            None => d.status.name().to_string(),
            Some(r) => format!("{}: {r}", d.status.name()),
        };
        s.push_str(&format!(
            "  {:>4} {:>12} {:>30} {:>28} {:>12} {:>9}  {}\n",
            d.rank,
            d.dof,
            d.component,
            tuned(d),
            f(d.j),
            d.reduction_pct
                .map_or_else(|| "N/A".into(), |v| format!("{v:.1}")),
            status
        ));
    }
    match designs.first().filter(|d| d.improves()) {
        Some(d) => s.push_str(&format!(
            "best design: {} at {}, {}: J = {} ({:.1}% lower than {} without it)\n",
            d.component,
            d.dof,
            tuned(d),
            f(d.j),
            d.reduction_pct.unwrap_or(0.0),
            f(d.j_baseline)
        )),
        None => s.push_str("best design: none improves on the unadapted loop\n"),
    }
}

/// Writes the report folder of a run into `dir`: `result.json` (the `--json` document), then
/// the report ([`crate::report::write_report`]: report.md, CSV, figures as the problem asks).
/// Each file is written atomically, so a killed run leaves whole files (of this run or the one
/// before) and perhaps temporary files, which the next run into `dir` removes first.
/// Used by `codesign run` and the Python binding.
pub fn write_outputs(
    dir: &Path,
    prob: &Problem,
    result: &RunResult,
    outputs: &[StudyOutput],
) -> Result<(), CliError> {
    crate::report::remove_stale(dir)
        .map_err(|e| CliError::Internal(anyhow::anyhow!("{}: {e}", dir.display())))?;
    let mut doc = serde_json::to_string_pretty(result).map_err(|e| CliError::Internal(e.into()))?;
    doc.push('\n');
    crate::atomic::write(&dir.join("result.json"), doc.as_bytes())
        .map_err(|e| CliError::Internal(anyhow::anyhow!("{}: {e}", dir.display())))?;
    crate::report::write_report(
        dir,
        &prob.name,
        result,
        outputs,
        prob.figures,
        prob.per_trial_csv,
    )
    .map_err(|e| CliError::Internal(anyhow::anyhow!("{}: {e}", dir.display())))?;
    Ok(())
}

/// Runs `codesign run`.
pub fn run(args: &RunArgs) -> CliResult {
    set_jobs(args.jobs)?;
    let (prob, _file) = load_problem(args.problem.as_ref())?;
    prob.check_simulated()
        .map_err(|e| CliError::input(e.to_string()))?;
    let show = !args.quiet && !args.json && std::io::stderr().is_terminal();
    let bar = if show {
        let b = indicatif::ProgressBar::new(prob.studies.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} studies {pos}/{len} [{elapsed_precise}] {wide_bar} eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(100));
        Some(b)
    } else {
        None
    };
    let cache = crate::cache::SimCache::new(args.cache.clone());
    let (result, outputs) = run_problem(&prob, &cache, args.until, |done, _| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if !args.no_write && args.until == crate::study::Stage::Report {
        let dir = args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(crate::slug::slug(&prob.name)));
        write_outputs(&dir, &prob, &result, &outputs)?;
        if !args.json && !args.quiet {
            eprintln!("report written to {}", dir.display());
        }
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&result).map_err(|e| CliError::Internal(e.into()))?
        );
    } else {
        print!("{}", summary(&result));
    }
    Ok(())
}

/// The summary's line for a recorded baseline.
fn recorded_line(r: &crate::recorded::RecordedSummary) -> String {
    let model: Vec<String> = r
        .model_classes
        .iter()
        .map(|c| c.map(|c| c.to_string()).unwrap_or_else(|| "N/A".into()))
        .collect();
    format!(
        "  recorded baseline: {} ({} file{}{}); the study goes by it; the model's baseline: {} ({})\n",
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
    )
}
