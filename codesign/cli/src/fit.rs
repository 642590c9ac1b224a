//! `codesign fit DATA...`: classify one DoF's recorded or simulated trajectory (steps 1-2;
//! [`codesign::api::fit`]); prints a table like the paper's Table 4 or, with `--json`, a JSON
//! object with sorted keys.

use std::path::PathBuf;

use codesign::api::{self, FitOptions, parse_equilibrium, parse_rule};
use codesign::data::ColumnRef;

use crate::error::CliResult;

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

fn column(s: &Option<String>) -> Option<ColumnRef> {
    s.as_ref()
        .map(|s| s.parse::<ColumnRef>().unwrap_or_else(|e| match e {}))
}

impl FitArgs {
    /// The library's options.
    fn options(&self) -> CliResult<FitOptions> {
        let rule = parse_rule(&self.rule)?;
        Ok(FitOptions {
            average: self.average,
            time: column(&self.time),
            q: column(&self.q),
            qdot: column(&self.qdot),
            topic: self.topic.clone(),
            joint: self.joint.clone(),
            degrees: self.degrees,
            radians: self.radians,
            unwrap: self.unwrap,
            equilibrium: self
                .equilibrium
                .as_deref()
                .map(parse_equilibrium)
                .transpose()?,
            from_peak_velocity: self.from_peak_velocity,
            window_from: self.from,
            window_to: self.to,
            normalise: self.normalise,
            unstable: self.unstable,
            rule,
            sg_half_width: self.sg_half_width,
        })
    }
}

/// Runs `codesign fit`.
pub fn run(args: &FitArgs) -> CliResult {
    let report = api::fit(&args.data, &args.options()?)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(anyhow::Error::from)?
        );
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}
