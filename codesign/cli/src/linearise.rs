//! `codesign linearise PROBLEM [--json]`: the plant of a problem file linearised at its
//! operating point ([`codesign::api::linearise`]).

use std::path::PathBuf;

use codesign::api::{self, LineariseOptions, ProblemInput};

use crate::error::{CliError, CliResult};

/// Arguments of `codesign linearise`.
#[derive(Debug, clap::Args)]
pub struct LineariseArgs {
    /// Problem file (TOML) with a `[plant]` table.
    pub problem: PathBuf,
    /// Print JSON: {"states", "inputs", "a", "b", "u0", "operating_point"}.
    #[arg(long)]
    pub json: bool,
}

/// Runs `codesign linearise`.
pub fn run(args: &LineariseArgs) -> CliResult {
    let report = api::linearise(&LineariseOptions {
        problem: ProblemInput::File(args.problem.clone()),
    })?;
    if args.json {
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::Internal(e.into()))?;
        println!("{text}");
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}
