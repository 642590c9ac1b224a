//! `codesign fit DATA.csv`: classify one DoF's recorded or simulated trajectory (steps 1-2).
//!
//! Reads a CSV with a header row, takes the time, position and (optionally) velocity columns,
//! and classifies the record with [`crate::fit::classify_record`] (without a velocity column
//! the templates are fitted to the position alone); prints a table like the paper's Table 4 or,
//! with `--json`, a JSON object with sorted keys.

use std::path::PathBuf;

use serde_json::json;

use super::{CliError, CliResult};
use crate::data::Table;
use crate::fit::{
    DecisionRule, FitError, FitSettings, Record, RecordClassification, RecordSettings,
    SavitzkyGolay, VelocitySource, Window, classify_record,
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
    /// Velocity column (default `qdot` if present; otherwise the templates are fitted to the
    /// position alone, and eq (5)'s C uses a Savitzky-Golay derivative of the position).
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
    /// Half-width in samples of the Savitzky-Golay window (default: from the noise level).
    #[arg(long)]
    pub sg_half_width: Option<usize>,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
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
    let qdot = match &qdot_name {
        Some(name) => Some(table.column(name).map_err(|e| input(path, e))?),
        None => None,
    };
    let record = Record { t, q, qdot };
    let rs = RecordSettings {
        fit: settings,
        derivative: SavitzkyGolay {
            half_width: args.sg_half_width,
            ..SavitzkyGolay::default()
        },
        ..RecordSettings::default()
    };
    let c = classify_record(&record, &rs).map_err(|e| {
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
        let vel = match (&qdot_name, c.velocity) {
            (Some(n), _) => json!({"source": "column", "column": n}),
            (
                None,
                VelocitySource::SavitzkyGolay {
                    half_width, degree, ..
                },
            ) => json!({
                "source": "savitzky_golay", "of": args.q, "half_width": half_width, "degree": degree
            }),
            (None, VelocitySource::Measured) => json!({"source": "column"}),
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
        print!("{}", human(path, args, qdot_name.as_deref(), &c));
    }
    Ok(())
}

/// The human-readable report: the input, then the library's text (a table like Table 4).
fn human(
    path: &std::path::Path,
    args: &FitArgs,
    qdot: Option<&str>,
    c: &RecordClassification,
) -> String {
    let vel = match qdot {
        Some(n) => format!("column '{n}'"),
        None => format!("none: the templates are fitted to '{}' alone", args.q),
    };
    format!(
        "data:     {} (time '{}', q '{}')\nvelocity: {vel}\n{}",
        path.display(),
        args.time,
        args.q,
        c.to_text()
    )
}
