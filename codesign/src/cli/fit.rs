//! `codesign fit DATA...`: classify one DoF's recorded or simulated trajectory (steps 1-2).
//!
//! Reads each recording through [`crate::data::read`] (delimited text, MATLAB v5, ROS 2 bag
//! folder or `.mcap`), selects the time, position and (optionally) velocity channels, prepares
//! them ([`crate::data::prepare()`]: degrees, unwrap, equilibrium, `--to`, repeated samples),
//! and classifies each record with [`crate::fit::classify_record`] (without a velocity the
//! templates are fitted to the position alone, and eq (5)'s C uses a noise-aware
//! Savitzky-Golay derivative); prints a table like the paper's Table 4 or, with `--json`, a JSON
//! object with sorted keys. With several files each is fitted; `--average` adds the
//! trial-averaged portrait ([`crate::data::average_trials`]).

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::{CliError, CliResult};
use crate::data::{
    self, AngleUnit, Averaged, ColumnRef, Equilibrium, LoadSettings, PrepareSettings, ReadOptions,
    Selection,
};
use crate::fit::{Classification, DecisionRule, FitSettings, RecordClassification};
use crate::recorded::{self, FileFit as Fitted, RecordedError, RecordedSettings, Start, Velocity};

/// Arguments of `codesign fit`.
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// Recordings: CSV or other delimited text, MATLAB v5 `.mat`, a ROS 2 bag folder or `.mcap`.
    #[arg(required = true)]
    pub data: Vec<PathBuf>,
    /// With several files: also fit the trial-averaged portrait (each file aligned at its
    /// window start, resampled on a common grid).
    #[arg(long)]
    pub average: bool,
    /// Time column or variable, by name or 1-based index (default: `t`, `time` or `timestamp`;
    /// column 1 without a header).
    #[arg(long)]
    pub time: Option<String>,
    /// Position column or variable, by name or 1-based index; a matrix column as `NAME:J`
    /// (default `q`; column 2 without a header).
    #[arg(long)]
    pub q: Option<String>,
    /// Velocity column (default `qdot` if present; otherwise the templates are fitted to the
    /// position alone, and eq (5)'s C uses a Savitzky-Golay derivative of the position).
    #[arg(long)]
    pub qdot: Option<String>,
    /// ROS 2 bags: the `sensor_msgs/msg/JointState` topic (default `/joint_states`).
    #[arg(long)]
    pub topic: Option<String>,
    /// ROS 2 bags: the joint (default: the only one).
    #[arg(long)]
    pub joint: Option<String>,
    /// The position is in degrees (default: when its unit or name says `deg`).
    #[arg(long, conflicts_with = "radians")]
    pub degrees: bool,
    /// The position is not in degrees, whatever its name says.
    #[arg(long)]
    pub radians: bool,
    /// Remove wraps of the angle at +-pi (+-180 degrees when the position is in degrees).
    #[arg(long)]
    pub unwrap: bool,
    /// Subtract the equilibrium: a value in the file's unit, or `auto` (the settled tail).
    #[arg(long, value_name = "VALUE|auto")]
    pub equilibrium: Option<String>,
    /// Fit from the sample of peak |velocity| on (the paper's rule for experiments).
    #[arg(long, conflicts_with = "from")]
    pub from_peak_velocity: bool,
    /// Fit from this many seconds after the record's start.
    #[arg(long)]
    pub from: Option<f64>,
    /// Use the record up to this many seconds after its start.
    #[arg(long)]
    pub to: Option<f64>,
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

fn input(path: &Path, msg: impl std::fmt::Display) -> CliError {
    CliError::input(format!("{}: {msg}", path.display()))
}

/// Arguments resolved once, before any file is read.
fn resolve(args: &FitArgs) -> Result<RecordedSettings, CliError> {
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
    for (flag, v) in [("--from", args.from), ("--to", args.to)] {
        if let Some(t) = v
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(CliError::input(format!(
                "{flag}: must be a finite number of seconds from the record's start, not {t}"
            )));
        }
    }
    if let (Some(f), Some(t)) = (args.from, args.to)
        && t <= f
    {
        return Err(CliError::input(format!(
            "--to {t} must come after --from {f}"
        )));
    }
    if args.sg_half_width == Some(0) {
        return Err(CliError::input("--sg-half-width: must be at least 1"));
    }
    if args.average && args.data.len() < 2 {
        return Err(CliError::input("--average: needs at least two files"));
    }
    let equilibrium = match args.equilibrium.as_deref() {
        None => None,
        Some("auto") => Some(Equilibrium::Auto),
        Some(v) => match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Some(Equilibrium::Value(x)),
            _ => {
                return Err(CliError::input(format!(
                    "--equilibrium: '{v}' is neither a number nor 'auto'"
                )));
            }
        },
    };
    let col = |s: &Option<String>| {
        s.as_ref()
            .map(|s| s.parse::<ColumnRef>().unwrap_or_else(|e| match e {}))
    };
    Ok(RecordedSettings {
        fit: FitSettings {
            normalise: args.normalise,
            include_unstable: args.unstable,
            rule,
            ..FitSettings::default()
        },
        start: match (args.from_peak_velocity, args.from) {
            (true, _) => Start::FromPeakVelocity,
            (false, Some(from)) => Start::From(from),
            (false, None) => Start::Whole,
        },
        sg_half_width: args.sg_half_width,
        start_key: "--from".into(),
        load: LoadSettings {
            selection: Selection {
                time: col(&args.time),
                q: col(&args.q),
                qdot: col(&args.qdot),
            },
            read: ReadOptions {
                topic: args.topic.clone(),
                joint: args.joint.clone(),
            },
            prepare: PrepareSettings {
                angle_unit: match (args.degrees, args.radians) {
                    (true, _) => AngleUnit::Degrees,
                    (_, true) => AngleUnit::Radians,
                    _ => AngleUnit::Auto,
                },
                unwrap: args.unwrap,
                equilibrium,
                to: args.to,
            },
        },
    })
}

fn cli_error(e: RecordedError) -> CliError {
    match e {
        RecordedError::Average(m) => CliError::input(format!("--average: {m}")),
        other => CliError::input(other.to_string()),
    }
}

/// Checks the arguments of `codesign fit` as [`run`] does before it reads any file (the
/// decision rule, `--from`/`--to`, `--equilibrium`, ...).
pub fn check_args(args: &FitArgs) -> Result<(), CliError> {
    resolve(args).map(|_| ())
}

/// One series fitted from memory ([`fit_series`]): the JSON document and what was fitted.
pub struct SeriesFit {
    /// The document `codesign fit --json` prints for one file, with `input.file` the source
    /// name given and `input.format` `"arrays"`.
    pub json: Value,
    /// Time after preparation.
    pub t: Vec<f64>,
    /// Position after preparation (radians where converted, equilibrium subtracted).
    pub q: Vec<f64>,
    /// Velocity: measured, or the Savitzky-Golay estimate.
    pub qdot: Vec<f64>,
    /// The classification.
    pub classification: RecordClassification,
}

/// `codesign fit` on a series already in memory (the Python binding's `fit`): the steps after
/// reading a file (preparation, velocity, fit and classification) with `args` as the flags
/// (`args.data` is not read). The series must be valid as [`crate::data::Recording::select`]
/// leaves it: equal lengths, finite values, time not going back.
pub fn fit_series(
    args: &FitArgs,
    source: &str,
    series: data::Series,
) -> Result<SeriesFit, CliError> {
    let r = resolve(args)?;
    let path = Path::new(source);
    let (time_name, q_name) = (series.time_name.clone(), series.q_name.clone());
    let (q_unit, qdot_name) = (series.q_unit.clone(), series.qdot_name.clone());
    let prepared = data::prepare(series, &r.load.prepare).map_err(|e| input(path, e))?;
    let data = data::Loaded {
        prepared,
        time_name,
        q_name,
        q_unit,
        qdot_name,
        format: "arrays",
        notes: Vec::new(),
    };
    let f = recorded::fit_loaded(path, data, &r).map_err(cli_error)?;
    Ok(SeriesFit {
        json: file_json(&f),
        t: f.data.prepared.t,
        q: f.data.prepared.q,
        qdot: f.qdot,
        classification: f.c,
    })
}

/// Runs `codesign fit`.
pub fn run(args: &FitArgs) -> CliResult {
    let r = resolve(args)?;
    let mut fits = Vec::with_capacity(args.data.len());
    for path in &args.data {
        fits.push(recorded::fit_file(path, &r).map_err(cli_error)?);
    }
    let avg = if args.average {
        Some(recorded::average(&fits, &r.fit).map_err(cli_error)?)
    } else {
        None
    };
    if args.json {
        let v = if fits.len() == 1 {
            file_json(&fits[0])
        } else {
            let mut o = json!({"files": fits.iter().map(file_json).collect::<Vec<_>>()});
            if let Some((m, c)) = &avg {
                o["average"] = average_json(m, c, &fits, args);
            }
            o
        };
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(anyhow::Error::from)?
        );
    } else {
        let many = fits.len() > 1;
        for f in &fits {
            if many {
                println!("== {} ==", f.path.display());
            }
            print!("{}", human(f));
            if many {
                println!();
            }
        }
        if many {
            print!("{}", summary(&fits));
        }
        if let Some((m, c)) = &avg {
            print!("{}", human_average(m, c, &fits, args));
        }
    }
    Ok(())
}

fn velocity_json(v: &Velocity, q: &str) -> Value {
    match v {
        Velocity::Column(n) => json!({"source": "column", "column": n}),
        Velocity::Estimated { half_width, degree } => json!({
            "source": "savitzky_golay", "of": q, "half_width": half_width, "degree": degree
        }),
        Velocity::Averaged => json!({"source": "trial_average"}),
    }
}

fn file_json(f: &Fitted) -> Value {
    let mut v = f.c.to_json();
    let n = &f.data;
    if let Some(o) = v.as_object_mut() {
        o.insert(
            "input".to_string(),
            json!({
                "file": f.path.display().to_string(),
                "format": n.format,
                "time": n.time_name,
                "q": n.q_name,
                "q_unit": n.q_unit,
                "qdot": velocity_json(&f.velocity, &n.q_name),
                "notes": n.notes,
                "preparation": n.prepared.report.to_json(),
            }),
        );
    }
    v
}

fn average_json(m: &Averaged, c: &Classification, fits: &[Fitted], args: &FitArgs) -> Value {
    let mut v = c.to_json();
    if let Some(o) = v.as_object_mut() {
        o.insert(
            "input".to_string(),
            json!({
                "files": fits.iter().map(|f| f.path.display().to_string()).collect::<Vec<_>>(),
                "trials": m.trials,
                "alignment": alignment(args),
                "starts": m.starts,
                "grid": {"dt": m.dt, "samples": m.t.len(), "duration": m.duration},
                "spread": m.spread,
                "qdot": if recorded::average_velocity_measured(fits) {
                    velocity_json(&Velocity::Averaged, "")
                } else {
                    json!({"source": "none", "note": "templates fitted to the mean position"})
                },
            }),
        );
    }
    v
}

fn alignment(args: &FitArgs) -> String {
    match (args.from_peak_velocity, args.from) {
        (true, _) => Start::FromPeakVelocity,
        (false, Some(f)) => Start::From(f),
        (false, None) => Start::Whole,
    }
    .to_string()
}

fn eig(e: &[num_complex::Complex64; 2]) -> String {
    if e[0].im != 0.0 {
        format!("{:.4} ± {:.4}i", e[0].re, e[0].im.abs())
    } else {
        format!("{:.4}, {:.4}", e[0].re, e[1].re)
    }
}

fn human(f: &Fitted) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let vel = match &f.velocity {
        Velocity::Column(n) => format!("column '{n}'"),
        Velocity::Estimated { half_width, degree } => format!(
            "none: the templates are fitted to '{}' alone; C uses a Savitzky-Golay derivative \
             (degree {degree}, {} samples)",
            f.data.q_name,
            2 * half_width + 1
        ),
        Velocity::Averaged => "the trials' mean velocity".into(),
    };
    let _ = writeln!(
        s,
        "data:     {} ({}; time '{}', q '{}')",
        f.path.display(),
        f.data.format,
        f.data.time_name,
        f.data.q_name
    );
    for n in &f.data.notes {
        let _ = writeln!(s, "read:     {n}");
    }
    for n in f.data.prepared.report.lines() {
        let _ = writeln!(s, "prepared: {n}");
    }
    let _ = writeln!(s, "velocity: {vel}");
    s.push_str(&f.c.to_text());
    s
}

fn human_average(m: &Averaged, c: &Classification, fits: &[Fitted], args: &FitArgs) -> String {
    let mut s = format!(
        "== average of {} trials (aligned at {}; grid dt = {:.6} s, {} samples, {:.4} s; spread {:.4}) ==\n",
        m.trials,
        alignment(args),
        m.dt,
        m.t.len(),
        m.duration,
        m.spread
    );
    s.push_str(if recorded::average_velocity_measured(fits) {
        "velocity: the trials' mean measured velocity\n"
    } else {
        "velocity: none measured: the templates are fitted to the mean position\n"
    });
    s.push_str(&table(c));
    s
}

fn summary(fits: &[Fitted]) -> String {
    use std::fmt::Write;
    let mut s = String::from("file                                      class     chi        w\n");
    for f in fits {
        let b = f.c.classification.best_fit();
        let p = |n| {
            b.param(n)
                .map(|v| format!("{v:.5}"))
                .unwrap_or_else(|| "-".into())
        };
        let _ = writeln!(
            s,
            "{:<41} {:<9} {:<10} {}",
            f.path.display(),
            f.c.best().name(),
            p("chi"),
            p("w")
        );
    }
    s.push('\n');
    s
}

/// The fit window, the table like the paper's Table 4, the decision and the linear model.
fn table(c: &Classification) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let w = &c.window;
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
