//! Running jobs, resumably: each result is one JSON line written atomically to
//! `DIR/jobs/<hash>.json`; a job whose file already holds a valid result of that job is not run
//! again. Jobs run in parallel on the rayon pool (each also parallel inside); every job is
//! deterministic, so the results do not depend on the thread count or the finishing order.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{BatchError, Job};
use crate::cache::SimCache;
use crate::engine::run_problem;
use crate::study::RunResult;

/// A job's result line as written (field order fixed by this struct).
#[derive(Serialize)]
struct RecordOut<'a> {
    job: usize,
    hash: &'a str,
    name: &'a str,
    source: &'a str,
    variant: serde_json::Map<String, serde_json::Value>,
    result: &'a RunResult,
}

/// The identity of a result line, checked before a stored result is re-used.
#[derive(Deserialize)]
pub struct RecordId {
    /// Job id.
    pub job: usize,
    /// Job hash.
    pub hash: String,
}

/// Where job `hash`'s result lives under the batch folder.
pub fn job_path(dir: &Path, hash: &str) -> PathBuf {
    dir.join("jobs").join(format!("{hash}.json"))
}

/// The stored result line of `job`, if its file exists and holds a valid result of that job
/// (one line that parses as a whole result record of this job id and hash).
pub fn stored(dir: &Path, job: &Job) -> Option<String> {
    let text = std::fs::read_to_string(job_path(dir, &job.hash)).ok()?;
    let line = text.trim_end_matches('\n');
    if line.contains('\n') {
        return None;
    }
    // The whole record as the summary reads it: a file that is JSON but not a result (a
    // corrupted number, a missing field) is run again, not trusted until the summary fails.
    let rec: super::summary::Record = serde_json::from_str(line).ok()?;
    (rec.job == job.id && rec.hash == job.hash).then(|| line.to_string())
}

/// Runs one job and returns its result line (one line of JSON, no newline).
pub fn run_one(job: &Job) -> Result<String, BatchError> {
    let cache = SimCache::new(None);
    let (mut result, _) = run_problem(
        &job.problem,
        &cache,
        crate::study::Stage::Report,
        &crate::progress::Silent,
    )
    .map_err(|e| BatchError::Internal(e.to_string()))?;
    // Timings vary between runs; results must not.
    result.timing = None;
    let mut variant = serde_json::Map::new();
    for (k, v) in &job.variant {
        let v = serde_json::to_value(v)
            .map_err(|e| BatchError::Internal(format!("{}: {k}: {e}", job.file)))?;
        variant.insert(k.clone(), v);
    }
    let rec = RecordOut {
        job: job.id,
        hash: &job.hash,
        name: &job.name,
        source: &job.source,
        variant,
        result: &result,
    };
    serde_json::to_string(&rec)
        .map_err(|e| BatchError::Internal(format!("{}: cannot encode the result: {e}", job.file)))
}

/// What [`run_jobs`] did.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The result line of every job given, in the order given.
    pub lines: Vec<String>,
    /// Jobs whose stored result was re-used.
    pub reused: usize,
    /// Jobs run now.
    pub ran: usize,
    /// Temporary files of these jobs left by a killed run, removed before running.
    pub stale_removed: usize,
}

/// Removes the temporary job files that a killed run left in `dir/jobs/` for `jobs` (only
/// these: shards running at the same time own other jobs); returns how many.
pub fn remove_stale_jobs(dir: &Path, jobs: &[&Job]) -> Result<usize, BatchError> {
    let jd = dir.join("jobs");
    let names: std::collections::HashSet<String> =
        jobs.iter().map(|j| format!("{}.json", j.hash)).collect();
    crate::atomic::remove_stale(&jd, |n| names.contains(n)).map_err(|e| BatchError::io(&jd, e))
}

/// Runs `jobs` (re-using stored results) with their results under `dir/jobs/`, after removing
/// the temporary files of these jobs that a killed run left there. `started` is called once
/// with the number of stored results found, `done` after each job run now.
pub fn run_jobs(
    jobs: &[&Job],
    dir: &Path,
    started: impl FnOnce(usize),
    done: impl Fn() + Sync,
) -> Result<RunOutcome, BatchError> {
    let stale_removed = remove_stale_jobs(dir, jobs)?;
    let mut lines: Vec<Option<String>> = jobs.iter().map(|j| stored(dir, j)).collect();
    let reused = lines.iter().filter(|l| l.is_some()).count();
    started(reused);
    let todo: Vec<usize> = (0..jobs.len()).filter(|&i| lines[i].is_none()).collect();
    if !todo.is_empty() {
        let jd = dir.join("jobs");
        std::fs::create_dir_all(&jd).map_err(|e| BatchError::io(&jd, e))?;
    }
    let fresh: Vec<(usize, String)> = todo
        .par_iter()
        .map(|&i| {
            let job = jobs[i];
            let line = run_one(job)?;
            let path = job_path(dir, &job.hash);
            crate::atomic::write(&path, format!("{line}\n").as_bytes())
                .map_err(|e| BatchError::io(&path, e))?;
            done();
            Ok((i, line))
        })
        .collect::<Result<_, BatchError>>()?;
    let ran = fresh.len();
    for (i, l) in fresh {
        lines[i] = Some(l);
    }
    Ok(RunOutcome {
        lines: lines.into_iter().flatten().collect(),
        reused,
        ran,
        stale_removed,
    })
}
