//! `codesign merge DIR`: check the shards of a batch folder and reduce them into
//! `DIR/summary.json` and `DIR/summary.csv` ([`codesign::api::merge`]), then say how many
//! temporary files it removed and how many are left.
//!
//! `codesign missing DIR --shards N`: print the shards without a valid file as a SLURM
//! `--array=` list (`2`, `1,3`, `0-2,5`); an empty line when none is missing
//! ([`codesign::api::missing`]).

use std::path::PathBuf;

use codesign::api::{self, MergeOptions, MissingOptions};
use codesign::batch::shard::Tidy;

use crate::error::CliResult;

/// Arguments of `codesign merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The batch folder (the `--out` of `codesign batch`).
    pub dir: PathBuf,
    /// No table.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `codesign missing`.
#[derive(Debug, clap::Args)]
pub struct MissingArgs {
    /// The batch folder (the `--out` of `codesign batch`).
    pub dir: PathBuf,
    /// Number of shards N of the batch.
    #[arg(long, value_name = "N")]
    pub shards: usize,
}

/// Runs `codesign merge`.
pub fn run_merge(args: &MergeArgs) -> CliResult {
    let r = api::merge(&MergeOptions {
        dir: args.dir.clone(),
    })?;
    if !args.quiet {
        print!("{}", r.summary.table);
        eprintln!(
            "merge: {} shards, {} jobs -> {} and {}; {}",
            r.shards,
            r.jobs,
            r.json.display(),
            r.csv.display(),
            tidy_text(r.tidy)
        );
    }
    Ok(())
}

/// What a merge did about temporary files.
fn tidy_text(t: Tidy) -> String {
    let removed = match t.removed {
        0 => String::new(),
        1 => "1 stale temporary file removed, ".into(),
        n => format!("{n} stale temporary files removed, "),
    };
    let left = match t.left {
        0 => "no temporary files left".into(),
        1 => "1 temporary file left (of a process still running)".into(),
        n => format!("{n} temporary files left (of processes still running)"),
    };
    format!("{removed}{left}")
}

/// Runs `codesign missing`.
pub fn run_missing(args: &MissingArgs) -> CliResult {
    let r = api::missing(&MissingOptions {
        dir: args.dir.clone(),
        shards: args.shards,
    })?;
    println!("{}", r.array_list());
    Ok(())
}
