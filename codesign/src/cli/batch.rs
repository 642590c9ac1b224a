//! `codesign batch PATH... [--out DIR] [--jobs N] [--shard I/N | --shards N] [--quiet]`: run
//! every problem file given (or found in a folder) and the variants of their `[batch]` tables.
//!
//! Without shard flags it runs everything and writes `DIR/summary.json` and `DIR/summary.csv`,
//! and prints one table row per job. With `--shard I/N` (or `--shards N`, the index taken from
//! `SLURM_ARRAY_TASK_ID`) it runs only the jobs `j` with `j mod N = I` and writes
//! `DIR/shards/shard-I-of-N.jsonl`; `codesign merge DIR` reduces the shards. Every job's result
//! is kept in `DIR/jobs/<hash>.json`, so a rerun (after a crash, a kill or a failed array task)
//! only runs what is not there yet.

use std::io::IsTerminal;
use std::path::PathBuf;

use super::run::set_jobs;
use super::{CliError, CliResult};
use crate::batch::{self, BatchError, ShardSpec, summary};

/// Arguments of `codesign batch`.
#[derive(Debug, clap::Args)]
pub struct BatchArgs {
    /// Problem files (TOML) or folders (every `*.toml` in them, sorted).
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Output folder: job results in DIR/jobs/, shards in DIR/shards/, the summary in DIR.
    #[arg(long, default_value = super::slurm_script::DEFAULT_OUT)]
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
    /// No progress bar and no table.
    #[arg(long)]
    pub quiet: bool,
}

/// Maps a batch error to the CLI's: user-fixable input exits 2.
pub fn cli_error(e: BatchError) -> CliError {
    match e {
        BatchError::Input(m) => CliError::input(m),
        other => CliError::Internal(anyhow::anyhow!("{other}")),
    }
}

/// The shard to run, if any.
fn shard_of(args: &BatchArgs) -> Result<Option<ShardSpec>, CliError> {
    match (&args.shard, args.shards) {
        (Some(s), _) => ShardSpec::parse(s)
            .map(Some)
            .map_err(|e| CliError::input(e.to_string())),
        (None, Some(n)) => {
            let id = std::env::var("SLURM_ARRAY_TASK_ID").ok();
            ShardSpec::from_task_id(n, id.as_deref())
                .map(Some)
                .map_err(|e| CliError::input(e.to_string()))
        }
        (None, None) => Ok(None),
    }
}

/// Runs `codesign batch`.
pub fn run(args: &BatchArgs) -> CliResult {
    let shard = shard_of(args)?;
    set_jobs(args.jobs)?;
    let files = batch::collect_files(&args.paths).map_err(cli_error)?;
    let jobs = batch::expand_files(&files).map_err(cli_error)?;
    for j in &jobs {
        j.problem
            .check_simulated()
            .map_err(|e| CliError::input(e.to_string()))?;
    }
    let study_hash = batch::study_hash(jobs.iter().map(|j| j.hash.as_str()));
    let dir = &args.out;
    if dir.exists() && !dir.is_dir() {
        return Err(CliError::input(format!(
            "--out {}: exists and is not a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::Internal(anyhow::anyhow!("{}: {e}", dir.display())))?;
    let owned: Vec<&batch::Job> = jobs
        .iter()
        .filter(|j| shard.is_none_or(|s| s.owns(j.id)))
        .collect();
    let show = !args.quiet && std::io::stderr().is_terminal();
    let bar = show.then(|| {
        let b = indicatif::ProgressBar::new(owned.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} jobs {pos}/{len} [{elapsed_precise}] {wide_bar} eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(100));
        b
    });
    let outcome = batch::run_jobs(
        &owned,
        dir,
        |reused| {
            if let Some(b) = &bar {
                b.set_position(reused as u64);
                b.reset_eta();
            }
        },
        || {
            if let Some(b) = &bar {
                b.inc(1);
            }
        },
    );
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let outcome = outcome.map_err(cli_error)?;
    let what = match shard {
        Some(s) => format!(
            "shard {} of {}: {} of {} jobs",
            s.index,
            s.count,
            owned.len(),
            jobs.len()
        ),
        None => format!("{} jobs", jobs.len()),
    };
    if !args.quiet {
        let stale = match outcome.stale_removed {
            0 => String::new(),
            n => format!(", {n} stale temporary files removed"),
        };
        eprintln!(
            "batch: {what} ({} run, {} already done{stale})",
            outcome.ran, outcome.reused
        );
    }
    match shard {
        Some(s) => {
            let path = batch::shard::write_shard(dir, s, &study_hash, jobs.len(), &outcome.lines)
                .map_err(cli_error)?;
            if !args.quiet {
                eprintln!("batch: wrote {}", path.display());
            }
        }
        None => {
            let sum =
                summary::build(batch::VERSION, &study_hash, &outcome.lines).map_err(cli_error)?;
            let [j, c] = summary::write(dir, &sum).map_err(cli_error)?;
            if !args.quiet {
                print!("{}", sum.table);
                eprintln!("batch: wrote {} and {}", j.display(), c.display());
            }
        }
    }
    Ok(())
}
