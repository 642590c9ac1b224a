//! `codesign slurm-script PROBLEM... --shards N --cpus-per-task C`: print a bash script that runs
//! a batch on a SLURM cluster ([`codesign::batch::slurm`]).

use std::io::Write as _;
use std::path::PathBuf;

use codesign::api::{self, SlurmOptions};
use codesign::batch::slurm::{DEFAULT_JOB_NAME, DEFAULT_OUT};

use crate::error::{CliError, CliResult};

/// Arguments of `codesign slurm-script`.
#[derive(Debug, clap::Args)]
pub struct SlurmScriptArgs {
    /// Problem files of the batch (TOML); they must exist and are written as absolute paths.
    #[arg(required = true, value_name = "PROBLEM")]
    pub problems: Vec<PathBuf>,

    /// Number of shards N: the job array runs tasks 0..N-1, one shard each.
    #[arg(long, value_name = "N")]
    pub shards: u32,

    /// CPUs per array task; the task runs with RAYON_NUM_THREADS set to it.
    #[arg(long, value_name = "C")]
    pub cpus_per_task: u32,

    /// Output directory of the batch: shards go to DIR/shards/, the merged summary to
    /// DIR/summary.json and DIR/summary.csv, SLURM logs to DIR/slurm-logs/.
    #[arg(long, value_name = "DIR", default_value = DEFAULT_OUT)]
    pub out: PathBuf,

    /// The codesign binary the jobs run (default: this binary).
    #[arg(long, value_name = "PATH")]
    pub bin: Option<PathBuf>,

    /// SLURM partition (or comma-separated partitions) for all jobs (default: the cluster's).
    #[arg(long, value_name = "P")]
    pub partition: Option<String>,

    /// Time limit of each job, HH:MM:SS or D-HH:MM:SS (default: the partition's).
    #[arg(long, value_name = "HH:MM:SS")]
    pub time: Option<String>,

    /// SLURM job name of the array; the merge job is NAME-merge.
    #[arg(long, value_name = "NAME", default_value = DEFAULT_JOB_NAME)]
    pub job_name: String,
}

/// Runs `codesign slurm-script`: prints the submit script on standard output.
pub fn run(args: &SlurmScriptArgs) -> CliResult {
    let bin = match &args.bin {
        Some(b) => b.clone(),
        None => std::env::current_exe().map_err(|e| {
            CliError::Internal(anyhow::anyhow!(
                "cannot locate the codesign binary (pass --bin): {e}"
            ))
        })?,
    };
    let script = api::slurm_script(&SlurmOptions {
        problems: args.problems.clone(),
        shards: args.shards,
        cpus_per_task: args.cpus_per_task,
        out: args.out.clone(),
        bin,
        partition: args.partition.clone(),
        time: args.time.clone(),
        job_name: args.job_name.clone(),
    })?;
    let mut stdout = std::io::stdout().lock();
    stdout.write_all(script.as_bytes())?;
    stdout.flush()?;
    Ok(())
}
