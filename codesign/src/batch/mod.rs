//! Batch runs: many problems and their variants, resumable, sharded over a job array.
//!
//! 1. [`expand`]: every problem file given (or every `*.toml` in a folder, sorted) becomes one
//!    job, or, with a `[batch]` table, one job per variant (`mode = "grid"`: the Cartesian
//!    product in key order, the last key fastest; `mode = "list"`: the lists zipped). A job's
//!    resolved input is the file's TOML with the varied keys set, `[batch]` removed, its seed
//!    replaced by [`expand::mix_seed`]`(seed, job id)` and serialised deterministically; its
//!    content hash covers that text, the tool version and the bytes of every file its problem
//!    reads (recordings, URDF, component libraries and their tables: [`expand::job_hash`]).
//!    The study hash covers every job's hash in order, so two runs of the same batch agree on
//!    it and nothing else does.
//!    A file with `[explore]` becomes one job per (DoF, component) pair that runs
//!    ([`explore`]): the file with `[explore]` replaced by that pair's `[[study]]`, its seed
//!    kept (every pair sees the same noise, as in `codesign run`), plus one job with the file's
//!    own studies if it has any. With `explore.combine` above 1 the file has a second phase:
//!    once its singles have results, one job per combination ([`explore::second_phase`]),
//!    numbered after every first-phase job; a shard runs the combinations it owns once every
//!    single of the batch has a result in the folder.
//! 2. [`runner`]: each job's result goes to `DIR/jobs/<hash>.json` atomically; a rerun re-uses
//!    every valid result file, so a killed batch resumes where it stopped.
//! 3. [`shard`]: job `j` belongs to shard `j mod n`; a shard writes one JSON Lines file (a
//!    header, then one line per job it owns) and [`shard::collect`] checks and reduces them.
//! 4. [`summary`]: `summary.json`, `summary.csv` and the table, built from the job lines in job
//!    order, so a merge of shards writes the same bytes as the unsharded batch.
//! 5. [`slurm`]: the bash script that runs a sharded batch as a SLURM job array, then merges.

use std::path::PathBuf;

pub mod expand;
pub mod explore;
pub mod runner;
pub mod shard;
pub mod slurm;
pub mod summary;

pub use expand::{
    Expanded, Job, KeyPathError, collect_files, expand_batch, expand_files, study_hash,
};
pub use runner::run_jobs;
pub use shard::{ShardError, ShardHeader, ShardSpec};

/// The tool version written into shard headers and summaries, and hashed into every job.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Errors of a batch, a merge or a missing-shard listing.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// Bad input the user can fix: a problem file, a `[batch]` table, a shard folder.
    #[error("{0}")]
    Input(String),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// A job could not be run or its result not be encoded.
    #[error("{0}")]
    Internal(String),
}

impl BatchError {
    /// An I/O error at `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        BatchError::Io {
            path: path.into(),
            source,
        }
    }
}
