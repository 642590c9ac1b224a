//! `codesign lqr PROBLEM.toml [--json]`: the LQR design of a problem file
//! ([`codesign::api::lqr`]).

use std::path::PathBuf;

use codesign::api::{self, LqrOptions, ProblemInput};

use crate::error::{CliError, CliResult};

/// Arguments of `codesign lqr`.
#[derive(Debug, clap::Args)]
pub struct LqrArgs {
    /// Problem file (TOML) with `[plant]` and an lqr `[controller]`.
    pub problem: PathBuf,
    /// Print JSON: {"K", "X", "closed_loop_eigenvalues", "residual_rel", "equation",
    /// "ill_conditioned", "u0"} (`u0`: the feed-forward, one per input).
    #[arg(long)]
    pub json: bool,
}

/// Runs `codesign lqr`.
pub fn run(args: &LqrArgs) -> CliResult {
    let report = api::lqr(&LqrOptions {
        problem: ProblemInput::File(args.problem.clone()),
    })?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| CliError::Internal(e.into()))?
        );
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}
