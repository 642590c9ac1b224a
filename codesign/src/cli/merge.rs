//! `codesign merge DIR`: check the shards in `DIR/shards/` (all N there, one N, one study hash,
//! every job exactly once) and reduce them in job order into `DIR/summary.json` and
//! `DIR/summary.csv`, byte-identical to those of the unsharded batch. Then it removes the
//! temporary files that killed runs left for the merged jobs, shards and summary, and says how
//! many it removed and how many are left.
//!
//! `codesign missing DIR --shards N`: print the shards without a valid file as a SLURM
//! `--array=` list (`2`, `1,3`, `0-2,5`); an empty line when none is missing.

use std::path::PathBuf;

use super::batch::cli_error;
use super::{CliError, CliResult};
use crate::batch::{shard, summary};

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
    let got = shard::collect(&args.dir).map_err(cli_error)?;
    let sum = summary::build(&got.header.version, &got.header.study_hash, &got.lines)
        .map_err(cli_error)?;
    let [j, c] = summary::write(&args.dir, &sum).map_err(cli_error)?;
    let tidy = shard::remove_stale_merged(&args.dir, &got).map_err(cli_error)?;
    if !args.quiet {
        print!("{}", sum.table);
        eprintln!(
            "merge: {} shards, {} jobs -> {} and {}; {}",
            got.header.shards,
            got.lines.len(),
            j.display(),
            c.display(),
            tidy_text(tidy)
        );
    }
    Ok(())
}

/// What a merge did about temporary files.
fn tidy_text(t: shard::Tidy) -> String {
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
    if args.shards == 0 {
        return Err(CliError::input("--shards must be at least 1"));
    }
    if !args.dir.is_dir() {
        return Err(CliError::input(format!(
            "{}: no such batch folder",
            args.dir.display()
        )));
    }
    let ids = shard::missing(&args.dir, args.shards);
    println!("{}", shard::array_list(&ids));
    Ok(())
}
