//! [`batch`]: run many problems and their `[batch]` variants, resumably, optionally one shard of
//! N (`codesign batch`); [`merge`]: reduce the shards of a batch folder (`codesign merge`);
//! [`missing`]: the shards without a result (`codesign missing`). See [`crate::batch`].
//!
//! Without a shard, a batch runs everything and writes `DIR/summary.json` and
//! `DIR/summary.csv`. With shard `I` of `N` it runs only the jobs `j` with `j mod N = I` and
//! writes `DIR/shards/shard-I-of-N.jsonl`, which [`merge`] reduces. Every job's result is kept
//! in `DIR/jobs/<hash>.json`, so a rerun (after a crash, a kill or a failed array task) only
//! runs what is not there yet.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::{Error, validate_jobs, with_jobs};
use crate::batch::explore::SecondPhase;
use crate::batch::runner::RunOutcome;
use crate::batch::shard::{self, Tidy};
use crate::batch::summary::{self, Summary};
use crate::batch::{self as b, ShardSpec};
use crate::options::{Field, OptionError};
use crate::progress::{Observer, Unit};

/// Options of [`batch`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BatchOptions {
    /// Problem files (TOML) or folders (every `*.toml` in them, sorted). Default none.
    pub paths: Vec<PathBuf>,
    /// Output folder (default [`crate::batch::slurm::DEFAULT_OUT`]): job results in DIR/jobs/,
    /// shards in DIR/shards/, the summary in DIR.
    pub out: PathBuf,
    /// Worker threads (default `None`: all cores, or `RAYON_NUM_THREADS`). Results do not
    /// depend on it.
    pub jobs: Option<usize>,
    /// Run only this shard (default: everything).
    pub shard: Option<ShardSpec>,
    /// Which phases to run (default [`Phase::All`]).
    pub phase: Phase,
}

/// Which jobs a batch runs. A file with `explore.combine` above 1 has two phases: its singles
/// (known up front, with every other job of the batch), then its combinations (known once
/// every single of the file has a result in the folder).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Phase {
    /// Only the jobs known up front; no shard file and no summary is written (the job results
    /// are in `DIR/jobs/`). The first array of a two-phase SLURM batch.
    First,
    /// Every job: the jobs known up front, then the combinations (a shard runs those it owns
    /// once every single of the batch has a result in the folder).
    #[default]
    All,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions {
            paths: Vec::new(),
            out: PathBuf::from(crate::batch::slurm::DEFAULT_OUT),
            jobs: None,
            shard: None,
            phase: Phase::All,
        }
    }
}

impl BatchOptions {
    /// Checks the options before any file is read (a positive thread count).
    pub fn validate(&self) -> Result<(), Error> {
        validate_jobs(self.jobs)?;
        Ok(())
    }
}

/// What a batch wrote.
#[derive(Debug, Clone)]
pub enum BatchWritten {
    /// A shard's file.
    Shard(PathBuf),
    /// The summary of the whole batch.
    Summary {
        /// Its documents and table.
        summary: Summary,
        /// `summary.json`.
        json: PathBuf,
        /// `summary.csv`.
        csv: PathBuf,
    },
    /// Nothing: only the first phase ran ([`Phase::First`]).
    FirstPhase,
    /// Nothing: the combination phase waits for singles without a result in the folder (other
    /// shards own them, or they failed); rerun this shard once they are there.
    Waiting {
        /// The singles without a result (job ids, ascending).
        singles: Vec<usize>,
        /// The shards that own them, ascending.
        shards: Vec<usize>,
    },
}

/// What [`batch`] returns.
#[derive(Debug, Clone)]
pub struct BatchReport {
    /// Jobs of the whole batch (without the combinations when they were not expanded).
    pub jobs: usize,
    /// Jobs of this shard (all without a shard).
    pub owned: usize,
    /// The combination jobs, once expanded (`None`: not expanded, or the batch has none to
    /// expand).
    pub combinations: Option<usize>,
    /// The shard run, if any.
    pub shard: Option<ShardSpec>,
    /// What ran and what was re-used.
    pub outcome: RunOutcome,
    /// What was written.
    pub written: BatchWritten,
}

/// Runs a batch ([`crate::batch`]). Without a shard it runs everything and writes
/// `DIR/summary.json` and `DIR/summary.csv`. With shard `I` of `N` it runs only the jobs `j`
/// with `j mod N = I` and writes `DIR/shards/shard-I-of-N.jsonl`, which [`merge`] reduces.
/// Every job's result is kept in `DIR/jobs/<hash>.json`, so a rerun (after a crash, a kill or
/// a failed array task) only runs what is not there yet. The observer hears of each job done
/// ([`Unit::Jobs`]), once per phase.
///
/// Explorations with `combine` above 1 run in two phases ([`Phase`]): the jobs known up front,
/// then the combinations, expanded from the singles' results in the folder. A shard that finds
/// singles of other shards without a result writes nothing but its job results
/// ([`BatchWritten::Waiting`]).
pub fn batch(options: &BatchOptions, observer: &dyn Observer) -> Result<BatchReport, Error> {
    options.validate()?;
    let files = b::collect_files(&options.paths)?;
    let expanded = b::expand_batch(&files)?;
    for j in &expanded.jobs {
        j.problem.check_simulated()?;
    }
    let dir = &options.out;
    if dir.exists() && !dir.is_dir() {
        return Err(OptionError::at(Field::Out)
            .text(format!(" {}: exists and is not a folder", dir.display()))
            .into());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let (owned, mut outcome) = run_owned(&expanded.jobs, options, observer)?;
    let mut report = BatchReport {
        jobs: expanded.jobs.len(),
        owned,
        combinations: None,
        shard: options.shard,
        outcome: outcome.clone(),
        written: BatchWritten::FirstPhase,
    };
    if options.phase == Phase::First {
        return Ok(report);
    }
    let combos = match b::explore::second_phase(&expanded, dir)? {
        SecondPhase::Jobs(c) => c,
        SecondPhase::Waiting(singles) => {
            let mut shards: Vec<usize> = singles
                .iter()
                .map(|&j| options.shard.map_or(0, |s| j % s.count))
                .collect();
            shards.sort_unstable();
            shards.dedup();
            report.written = BatchWritten::Waiting { singles, shards };
            return Ok(report);
        }
    };
    if !expanded.combining.is_empty() {
        for j in &combos {
            j.problem.check_simulated()?;
        }
        let (n, second) = run_owned(&combos, options, observer)?;
        outcome.lines.extend(second.lines);
        outcome.ran += second.ran;
        outcome.reused += second.reused;
        outcome.stale_removed += second.stale_removed;
        report.owned += n;
        report.jobs += combos.len();
        report.combinations = Some(combos.len());
    }
    let all = expanded.jobs.iter().chain(&combos);
    let study_hash = b::study_hash(all.map(|j| j.hash.as_str()));
    report.written = match options.shard {
        Some(s) => BatchWritten::Shard(shard::write_shard(
            dir,
            s,
            &study_hash,
            report.jobs,
            &outcome.lines,
        )?),
        None => {
            let summary = summary::build(b::VERSION, &study_hash, &outcome.lines)?;
            let [json, csv] = summary::write(dir, &summary)?;
            BatchWritten::Summary { summary, json, csv }
        }
    };
    report.outcome = outcome;
    Ok(report)
}

/// Runs the jobs of `jobs` that the shard of `options` owns (all without one) on its thread
/// pool; returns how many it owns and what ran.
fn run_owned(
    jobs: &[b::Job],
    options: &BatchOptions,
    observer: &dyn Observer,
) -> Result<(usize, RunOutcome), Error> {
    let owned: Vec<&b::Job> = jobs
        .iter()
        .filter(|j| options.shard.is_none_or(|s| s.owns(j.id)))
        .collect();
    let done = AtomicUsize::new(0);
    let outcome = with_jobs(options.jobs, || {
        b::run_jobs(
            &owned,
            &options.out,
            |reused| {
                done.store(reused, Ordering::Relaxed);
                observer.start(Unit::Jobs, owned.len(), reused);
            },
            || observer.advance(done.fetch_add(1, Ordering::Relaxed) + 1),
        )
    });
    observer.finish();
    Ok((owned.len(), outcome??))
}

/// Options of [`merge`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MergeOptions {
    /// The batch folder (the `out` of [`batch`]).
    pub dir: PathBuf,
}

/// What [`merge`] returns.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// Shards merged.
    pub shards: usize,
    /// Jobs merged.
    pub jobs: usize,
    /// The summary.
    pub summary: Summary,
    /// `summary.json`.
    pub json: PathBuf,
    /// `summary.csv`.
    pub csv: PathBuf,
    /// Temporary files removed and left.
    pub tidy: Tidy,
}

/// Checks the shards in `DIR/shards/` (all N there, one N, one study hash, every job exactly
/// once) and reduces them in job order into `DIR/summary.json` and `DIR/summary.csv`,
/// byte-identical to those of the unsharded batch; then removes the temporary files that
/// killed runs left for the merged jobs, shards and summary.
pub fn merge(options: &MergeOptions) -> Result<MergeReport, Error> {
    let got = shard::collect(&options.dir)?;
    let summary = summary::build(&got.header.version, &got.header.study_hash, &got.lines)?;
    let [json, csv] = summary::write(&options.dir, &summary)?;
    let tidy = shard::remove_stale_merged(&options.dir, &got)?;
    Ok(MergeReport {
        shards: got.header.shards,
        jobs: got.lines.len(),
        summary,
        json,
        csv,
        tidy,
    })
}

/// Options of [`missing`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MissingOptions {
    /// The batch folder.
    pub dir: PathBuf,
    /// Number of shards N of the batch (at least 1).
    pub shards: usize,
}

impl MissingOptions {
    /// Checks the options: at least one shard, an existing folder.
    pub fn validate(&self) -> Result<(), Error> {
        if self.shards == 0 {
            return Err(OptionError::at(Field::Shards)
                .text(" must be at least 1")
                .into());
        }
        if !self.dir.is_dir() {
            return Err(Error::Input(format!(
                "{}: no such batch folder",
                self.dir.display()
            )));
        }
        Ok(())
    }
}

/// What [`missing`] returns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingReport {
    /// The shards without a valid file, ascending.
    pub shards: Vec<usize>,
}

impl MissingReport {
    /// The shards as a SLURM `--array=` list (`2`, `1,3`, `0-2,5`; empty when none is
    /// missing).
    pub fn array_list(&self) -> String {
        shard::array_list(&self.shards)
    }
}

/// The shards of a batch folder that have no valid result file.
pub fn missing(options: &MissingOptions) -> Result<MissingReport, Error> {
    options.validate()?;
    Ok(MissingReport {
        shards: shard::missing(&options.dir, options.shards),
    })
}
