//! `codesign batch PATH... [--out DIR] [--jobs N] [--shard I/N | --shards N] [--phase P]
//! [--quiet]`: run every problem file given (or found in a folder), the variants of their
//! `[batch]` tables and the pairs (and combinations) of their `[explore]` tables
//! ([`codesign::api::batch`]).
//!
//! Without shard flags it runs everything, writes `DIR/summary.json` and `DIR/summary.csv`,
//! and prints one table row per job. With `--shard I/N` (or `--shards N`, the index taken from
//! `SLURM_ARRAY_TASK_ID`) it runs only the jobs `j` with `j mod N = I` and writes
//! `DIR/shards/shard-I-of-N.jsonl`; `codesign merge DIR` reduces the shards. A shard whose
//! combinations wait for singles of other shards writes no shard file and exits with code 3;
//! `--phase first` runs only the jobs known up front (exit 0, no shard file, no summary).

use std::path::PathBuf;

use codesign::api::{self, BatchOptions, BatchWritten, Phase};
use codesign::batch::ShardSpec;
use codesign::batch::slurm::DEFAULT_OUT;

use crate::error::{CliError, CliResult};
use crate::progress::Progress;

/// Arguments of `codesign batch`.
#[derive(Debug, clap::Args)]
pub struct BatchArgs {
    /// Problem files (TOML) or folders (every `*.toml` in them, sorted).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Output folder: job results in DIR/jobs/, shards in DIR/shards/, the summary in DIR.
    #[arg(long, default_value = DEFAULT_OUT)]
    pub out: PathBuf,
    /// Worker threads (default: all cores, or RAYON_NUM_THREADS). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only shard I of N (0-based): the jobs j with j mod N = I.
    #[arg(long, value_name = "I/N", conflicts_with = "shards")]
    pub shard: Option<String>,
    /// Run shard SLURM_ARRAY_TASK_ID of N (for SLURM job arrays).
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// `first`: only the jobs known up front (not the combinations of an exploration with
    /// combine > 1), writing no shard file or summary; `all` (default): every job.
    #[arg(long, value_name = "PHASE", default_value = "all", value_parser = ["first", "all"])]
    pub phase: String,
    /// No progress bar and no table.
    #[arg(long)]
    pub quiet: bool,
}

/// The shard to run, if any.
fn shard_of(args: &BatchArgs) -> Result<Option<ShardSpec>, CliError> {
    let spec = match (&args.shard, args.shards) {
        (Some(s), _) => ShardSpec::parse(s).map(Some),
        (None, Some(n)) => {
            let id = std::env::var("SLURM_ARRAY_TASK_ID").ok();
            ShardSpec::from_task_id(n, id.as_deref()).map(Some)
        }
        (None, None) => Ok(None),
    };
    spec.map_err(|e| api::Error::from(e).into())
}

/// Runs `codesign batch`.
pub fn run(args: &BatchArgs) -> CliResult {
    let options = BatchOptions {
        paths: args.paths.clone(),
        out: args.out.clone(),
        jobs: args.jobs,
        shard: shard_of(args)?,
        phase: if args.phase == "first" {
            Phase::First
        } else {
            Phase::All
        },
    };
    let progress = Progress::new(!args.quiet);
    let report = api::batch(&options, &progress)?;
    drop(progress);
    let what = match report.shard {
        Some(s) => format!(
            "shard {} of {}: {} of {} jobs",
            s.index, s.count, report.owned, report.jobs
        ),
        None => format!("{} jobs", report.jobs),
    };
    let combinations = match report.combinations {
        Some(n) => format!(", {n} of them combinations"),
        None => String::new(),
    };
    let stale = match report.outcome.stale_removed {
        0 => String::new(),
        n => format!(", {n} stale temporary files removed"),
    };
    let counts = format!(
        "batch: {what}{combinations} ({} run, {} already done{stale})",
        report.outcome.ran, report.outcome.reused
    );
    if let BatchWritten::Waiting { singles, shards } = &report.written {
        let list: Vec<String> = shards.iter().map(|s| s.to_string()).collect();
        return Err(CliError::Incomplete(format!(
            "{counts}\nbatch: the combinations wait for {} single(s) without a result in {} \
             (of shard(s) {}): ran the jobs this shard owns and wrote no shard file; rerun \
             this shard once every shard has run (exit 3)",
            singles.len(),
            args.out.join("jobs").display(),
            list.join(", ")
        )));
    }
    if args.quiet {
        return Ok(());
    }
    eprintln!("{counts}");
    match &report.written {
        BatchWritten::Shard(path) => eprintln!("batch: wrote {}", path.display()),
        BatchWritten::Summary { summary, json, csv } => {
            print!("{}", summary.table);
            eprintln!("batch: wrote {} and {}", json.display(), csv.display());
        }
        BatchWritten::FirstPhase => eprintln!(
            "batch: --phase first: the results are in {}; no shard file or summary written",
            args.out.join("jobs").display()
        ),
        BatchWritten::Waiting { .. } => {}
    }
    Ok(())
}
