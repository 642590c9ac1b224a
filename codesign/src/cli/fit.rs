//! `codesign fit DATA.csv`: classify one DoF's recorded or simulated trajectory (steps 1-2).
//!
//! Reads a CSV with a header row, takes the time, position and (optionally) velocity columns,
//! estimates the velocity with a Savitzky-Golay derivative when there is no velocity column,
//! fits the six template families and prints a table like the paper's Table 4 or, with
//! `--json`, a JSON object with sorted keys.

use std::path::PathBuf;

use serde_json::json;

use super::{CliError, CliResult};
use crate::data::Table;
use crate::fit::{
    Classification, DecisionRule, FitError, FitSettings, Portrait, SavitzkyGolay, Window, classify,
    derivative,
};

/// Arguments of `codesign fit`.
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// CSV file with a header row.
    pub data: PathBuf,
    /// Time column (s).
    #[arg(long, default_value = "t")]
    pub time: String,
    /// Position column.
    #[arg(long, default_value = "q")]
    pub q: String,
    /// Velocity column (default `qdot` if present; otherwise the velocity is estimated by a
    /// Savitzky-Golay derivative of the position).
    #[arg(long)]
    pub qdot: Option<String>,
    /// Fit from the sample of peak |velocity| on (the paper's rule for experiments).
    #[arg(long, conflicts_with = "from")]
    pub from_peak_velocity: bool,
    /// Fit from this time (s) on.
    #[arg(long)]
    pub from: Option<f64>,
    /// Divide q and qdot by the peak |q| in the window before fitting.
    #[arg(long)]
    pub normalise: bool,
    /// Also fit the growing variants of spiral, star, improper and node.
    #[arg(long)]
    pub unstable: bool,
    /// Decision rule: bic (default), aic or argmin (the paper's plain argmin C).
    #[arg(long, default_value = "bic")]
    pub rule: String,
    /// Half-width in samples of the Savitzky-Golay window (default: from the data).
    #[arg(long)]
    pub sg_half_width: Option<usize>,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Where the velocity came from.
enum Velocity {
    Column(String),
    Estimated { half_width: usize, degree: usize },
}

fn input(path: &std::path::Path, msg: impl std::fmt::Display) -> CliError {
    CliError::input(format!("{}: {msg}", path.display()))
}

/// Runs `codesign fit`.
pub fn run(args: &FitArgs) -> CliResult {
    let path = args.data.as_path();
    let rule = match args.rule.as_str() {
        "bic" => DecisionRule::Bic,
        "aic" => DecisionRule::Aic,
        "argmin" => DecisionRule::Argmin,
        other => {
            return Err(CliError::input(format!(
                "--rule: unknown rule '{other}' (expected bic, aic or argmin)"
            )));
        }
    };
    if let Some(t) = args.from
        && !t.is_finite()
    {
        return Err(CliError::input("--from: the start time must be finite"));
    }
    if args.sg_half_width == Some(0) {
        return Err(CliError::input("--sg-half-width: must be at least 1"));
    }
    let table = Table::read(path).map_err(|e| input(path, e))?;
    let t = table.time_column(&args.time).map_err(|e| input(path, e))?;
    let q = table.column(&args.q).map_err(|e| input(path, e))?;
    let settings = FitSettings {
        window: match (args.from_peak_velocity, args.from) {
            (true, _) => Window::FromPeakVelocity,
            (false, Some(t0)) => Window::From(t0),
            (false, None) => Window::Whole,
        },
        normalise: args.normalise,
        include_unstable: args.unstable,
        rule,
        ..FitSettings::default()
    };
    if table.rows() < settings.min_samples {
        return Err(input(
            path,
            format!(
                "only {} data rows in column '{}', at least {} are needed",
                table.rows(),
                args.q,
                settings.min_samples
            ),
        ));
    }
    let qdot_name = args
        .qdot
        .clone()
        .or_else(|| table.has("qdot").then(|| "qdot".to_string()));
    let (qdot, velocity): (Vec<f64>, Velocity) = match &qdot_name {
        Some(name) => (
            table.column(name).map_err(|e| input(path, e))?.to_vec(),
            Velocity::Column(name.clone()),
        ),
        None => {
            let sg = SavitzkyGolay {
                half_width: Some(
                    args.sg_half_width
                        .unwrap_or_else(|| crate::fit::derivative::auto_half_width(q)),
                ),
                degree: 3,
            };
            let d = derivative(t, q, &sg)
                .map_err(|e| input(path, format!("column '{}': {e}", args.q)))?;
            (
                d,
                Velocity::Estimated {
                    half_width: sg.half_width.unwrap_or(0),
                    degree: sg.degree,
                },
            )
        }
    };
    let portrait = Portrait::new(t, q, &qdot);
    let c = classify(&portrait, &settings).map_err(|e| {
        let msg = match e {
            FitError::ConstantSignal { .. } => {
                format!(
                    "column '{}' is constant in the fit window: nothing to fit",
                    args.q
                )
            }
            FitError::TooFewSamples { found, needed } => format!(
                "column '{}': the fit window has {found} rows, at least {needed} are needed",
                args.q
            ),
            FitError::WindowOutside { start, first, last } => format!(
                "--from {start}: outside column '{}' ({first} to {last})",
                args.time
            ),
            other => other.to_string(),
        };
        input(path, msg)
    })?;
    if args.json {
        let mut v = c.to_json();
        let vel = match &velocity {
            Velocity::Column(n) => json!({"source": "column", "column": n}),
            Velocity::Estimated { half_width, degree } => json!({
                "source": "savitzky_golay", "of": args.q, "half_width": half_width, "degree": degree
            }),
        };
        if let Some(o) = v.as_object_mut() {
            o.insert(
                "input".to_string(),
                json!({"file": path.display().to_string(), "time": args.time, "q": args.q, "qdot": vel}),
            );
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(anyhow::Error::from)?
        );
    } else {
        print!("{}", human(path, args, &velocity, &c));
    }
    Ok(())
}

fn eig(e: &[num_complex::Complex64; 2]) -> String {
    if e[0].im != 0.0 {
        format!("{:.4} ± {:.4}i", e[0].re, e[0].im.abs())
    } else {
        format!("{:.4}, {:.4}", e[0].re, e[1].re)
    }
}

/// The human-readable report (a table like the paper's Table 4).
fn human(
    path: &std::path::Path,
    args: &FitArgs,
    velocity: &Velocity,
    c: &Classification,
) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let vel = match velocity {
        Velocity::Column(n) => format!("column '{n}'"),
        Velocity::Estimated { half_width, degree } => format!(
            "estimated: Savitzky-Golay derivative of '{}' (degree {degree}, {} samples)",
            args.q,
            2 * half_width + 1
        ),
    };
    let w = &c.window;
    let _ = writeln!(
        s,
        "data:     {} (time '{}', q '{}')",
        path.display(),
        args.time,
        args.q
    );
    let _ = writeln!(s, "velocity: {vel}");
    let _ = writeln!(
        s,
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
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:<9} {:>14}  {:<62} eigenvalues",
        "family", "C (eq 5)", "parameters"
    );
    for f in &c.fits {
        let params: Vec<String> = f
            .params
            .iter()
            .map(|(n, v)| format!("{n} = {v:.5}"))
            .collect();
        let mark = if f.family == c.best { " <" } else { "" };
        let conv = if f.converged { "" } else { " (not converged)" };
        let _ = writeln!(
            s,
            "{:<9} {:>14.6}  {:<62} {}{}{}",
            f.family.name(),
            f.cost,
            params.join(", "),
            eig(&f.eigenvalues),
            conv,
            mark
        );
    }
    let _ = writeln!(s);
    let margin = c
        .runner_up
        .map(|(f, m)| format!(", margin {m:.2} over {f}"))
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "decision: {} ({}), rule {}{margin}; the paper's argmin C: {}",
        c.best,
        if c.stable { "stable" } else { "unstable" },
        c.rule,
        c.paper_argmin
    );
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
    let _ = writeln!(
        s,
        "linear model: {model}, eigenvalues {} -> {} ({})",
        eig(&lm.eigenvalues),
        lm.class,
        if c.agree { "agrees" } else { "disagrees" }
    );
    s
}
