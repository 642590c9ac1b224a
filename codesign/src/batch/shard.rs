//! Shards: job `j` belongs to shard `j mod n`. Shard `i` of `n` writes
//! `DIR/shards/shard-i-of-n.jsonl` atomically: a header line ([`ShardHeader`]), then the result
//! line of every job it owns, in job order. [`collect`] checks a folder of shards (all `n`
//! there, one `n`, one study hash, every job exactly once, each in its own shard) and returns
//! the result lines in job order; [`missing`] lists the shards without a valid file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::runner::RecordId;
use super::{BatchError, VERSION};

/// Why a shard cannot be named or read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    /// Zero shards.
    #[error("the number of shards must be at least 1")]
    NoShards,
    /// An index past the count.
    #[error("shard {index} does not exist among {count} shard(s) (expected 0 to {})", count - 1)]
    OutOfRange {
        /// The index.
        index: usize,
        /// The count.
        count: usize,
    },
    /// `--shard` not in the `I/N` form.
    #[error("--shard {given:?}: expected I/N with 0 <= I < N, e.g. 0/4")]
    Syntax {
        /// What was given.
        given: String,
    },
    /// `--shard I/N` out of range.
    #[error("--shard {given}: {source}")]
    Given {
        /// What was given.
        given: String,
        /// Why.
        #[source]
        source: Box<ShardError>,
    },
    /// `--shards 0`.
    #[error("--shards 0: the number of shards must be at least 1")]
    ShardsZero,
    /// `--shards N` outside a SLURM array task.
    #[error(
        "--shards {count} takes the shard index from SLURM_ARRAY_TASK_ID, which is not set \
         (run it as a SLURM array task, or give --shard I/{count})"
    )]
    NoTaskId {
        /// The count.
        count: usize,
    },
    /// `SLURM_ARRAY_TASK_ID` is not a number.
    #[error("SLURM_ARRAY_TASK_ID={raw:?} is not a shard index (a number >= 0)")]
    BadTaskId {
        /// Its value.
        raw: String,
    },
    /// `SLURM_ARRAY_TASK_ID` out of range.
    #[error("SLURM_ARRAY_TASK_ID={raw} with --shards {count}: {source}")]
    TaskOutOfRange {
        /// Its value.
        raw: String,
        /// The count.
        count: usize,
        /// Why.
        #[source]
        source: Box<ShardError>,
    },
    /// A shard file's first line is not a header.
    #[error("line 1: not a shard header: {reason}")]
    Header {
        /// The JSON parser's reason.
        reason: String,
    },
}

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    /// 0-based shard index, below `count`.
    pub index: usize,
    /// Number of shards, at least 1.
    pub count: usize,
}

impl ShardSpec {
    /// A checked shard spec.
    pub fn new(index: usize, count: usize) -> Result<ShardSpec, ShardError> {
        if count == 0 {
            return Err(ShardError::NoShards);
        }
        if index >= count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(ShardSpec { index, count })
    }

    /// Parses `I/N` (0-based I).
    pub fn parse(s: &str) -> Result<ShardSpec, ShardError> {
        let bad = || ShardError::Syntax {
            given: s.to_string(),
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let i = i.trim().parse::<usize>().map_err(|_| bad())?;
        let n = n.trim().parse::<usize>().map_err(|_| bad())?;
        ShardSpec::new(i, n).map_err(|e| ShardError::Given {
            given: s.to_string(),
            source: Box::new(e),
        })
    }

    /// Shard `SLURM_ARRAY_TASK_ID` of `count` (`task_id` is the variable's value, if set).
    pub fn from_task_id(count: usize, task_id: Option<&str>) -> Result<ShardSpec, ShardError> {
        if count == 0 {
            // named as typed (`--shards`), and before the task id, which cannot help
            return Err(ShardError::ShardsZero);
        }
        let Some(raw) = task_id else {
            return Err(ShardError::NoTaskId { count });
        };
        let i = raw
            .trim()
            .parse::<usize>()
            .map_err(|_| ShardError::BadTaskId {
                raw: raw.to_string(),
            })?;
        ShardSpec::new(i, count).map_err(|e| ShardError::TaskOutOfRange {
            raw: raw.to_string(),
            count,
            source: Box::new(e),
        })
    }

    /// Does this shard own job `j`?
    pub fn owns(&self, j: usize) -> bool {
        j % self.count == self.index
    }

    /// The shard file's name.
    pub fn file_name(&self) -> String {
        format!("shard-{}-of-{}.jsonl", self.index, self.count)
    }
}

/// The first line of a shard file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardHeader {
    /// Hash over every job of the batch ([`super::study_hash`]).
    pub study_hash: String,
    /// Shard index.
    pub shard: usize,
    /// Number of shards.
    pub shards: usize,
    /// Version of the tool that wrote it.
    pub version: String,
    /// Jobs in the whole batch.
    pub jobs: usize,
}

/// The shard folder of a batch folder.
pub fn shards_dir(dir: &Path) -> PathBuf {
    dir.join("shards")
}

/// Writes shard `spec`'s file (header, then `lines`) atomically, after removing the temporary
/// files of it that a killed run left; returns its path.
pub fn write_shard(
    dir: &Path,
    spec: ShardSpec,
    study_hash: &str,
    jobs: usize,
    lines: &[String],
) -> Result<PathBuf, BatchError> {
    let header = ShardHeader {
        study_hash: study_hash.to_string(),
        shard: spec.index,
        shards: spec.count,
        version: VERSION.to_string(),
        jobs,
    };
    let mut text = serde_json::to_string(&header)
        .map_err(|e| BatchError::Internal(format!("cannot encode the shard header: {e}")))?;
    text.push('\n');
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    let sd = shards_dir(dir);
    let name = spec.file_name();
    crate::atomic::remove_stale(&sd, |n| n == name).map_err(|e| BatchError::io(&sd, e))?;
    let path = sd.join(&name);
    crate::atomic::write(&path, text.as_bytes()).map_err(|e| BatchError::io(&path, e))?;
    Ok(path)
}

/// `(i, n)` of a file named `shard-i-of-n.jsonl`.
pub fn parse_file_name(name: &str) -> Option<(usize, usize)> {
    let rest = name.strip_prefix("shard-")?.strip_suffix(".jsonl")?;
    let (i, n) = rest.split_once("-of-")?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !digits(i) || !digits(n) {
        return None;
    }
    Some((i.parse().ok()?, n.parse().ok()?))
}

/// A header that the first line of `text` holds, if valid.
fn header_of(text: &str) -> Result<ShardHeader, ShardError> {
    let first = text.lines().next().unwrap_or("");
    serde_json::from_str::<ShardHeader>(first).map_err(|e| ShardError::Header {
        reason: e.to_string(),
    })
}

/// Shards of `0..n` without a valid file in `dir/shards` (a file whose header names another
/// shard, or none, counts as missing).
pub fn missing(dir: &Path, n: usize) -> Vec<usize> {
    let sd = shards_dir(dir);
    (0..n)
        .filter(|&i| {
            let spec = ShardSpec { index: i, count: n };
            match std::fs::read_to_string(sd.join(spec.file_name())) {
                Ok(t) => !header_of(&t).is_ok_and(|h| h.shard == i && h.shards == n),
                Err(_) => true,
            }
        })
        .collect()
}

/// `0-2,5,7-8`: a SLURM `--array=` list.
pub fn array_list(ids: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut k = 0;
    while k < ids.len() {
        let start = ids[k];
        let mut end = start;
        while k + 1 < ids.len() && ids[k + 1] == end + 1 {
            k += 1;
            end = ids[k];
        }
        parts.push(if end == start {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        k += 1;
    }
    parts.join(",")
}

/// What [`collect`] found.
#[derive(Debug, Clone)]
pub struct Collected {
    /// The common header values (shard index of the first file).
    pub header: ShardHeader,
    /// Every job's result line, in job order.
    pub lines: Vec<String>,
}

fn input(msg: String) -> BatchError {
    BatchError::Input(msg)
}

/// Temporary files after a merge ([`remove_stale_merged`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tidy {
    /// Left by killed runs and removed.
    pub removed: usize,
    /// Still there (of a process running on this machine): under the folder, `jobs/` and
    /// `shards/`.
    pub left: usize,
}

/// After a merge of `got`: removes the temporary files that killed runs left for the merged
/// jobs (`jobs/`), the shards (`shards/`) and the summary, and counts what is left.
pub fn remove_stale_merged(dir: &Path, got: &Collected) -> Result<Tidy, BatchError> {
    let hashes: std::collections::HashSet<String> = got
        .lines
        .iter()
        .filter_map(|l| serde_json::from_str::<super::runner::RecordId>(l).ok())
        .map(|id| format!("{}.json", id.hash))
        .collect();
    let n = got.header.shards;
    let jd = dir.join("jobs");
    let sd = shards_dir(dir);
    let mut removed = crate::atomic::remove_stale(&jd, |name| hashes.contains(name))
        .map_err(|e| BatchError::io(&jd, e))?;
    removed += crate::atomic::remove_stale(&sd, |name| {
        parse_file_name(name).is_some_and(|(i, m)| m == n && i < n)
    })
    .map_err(|e| BatchError::io(&sd, e))?;
    removed += crate::atomic::remove_stale(dir, |name| super::summary::FILES.contains(&name))
        .map_err(|e| BatchError::io(dir, e))?;
    let left = [dir.to_path_buf(), jd, sd]
        .iter()
        .map(|d| crate::atomic::temp_files(d).len())
        .sum();
    Ok(Tidy { removed, left })
}

/// Reads and checks every shard in `dir/shards`; other entries there are ignored.
pub fn collect(dir: &Path) -> Result<Collected, BatchError> {
    let (sd, n, found) = shard_files(dir)?;
    let mut acc = Gathered::default();
    for (i, _, path) in &found {
        acc.add(path, *i, n)?;
    }
    acc.finish(&sd, n)
}

/// Shard files found: `(index, count, path)`.
type Found = Vec<(usize, usize, PathBuf)>;

/// The shards folder, the shard count and its files sorted: all of one count, none missing.
fn shard_files(dir: &Path) -> Result<(PathBuf, usize, Found), BatchError> {
    if !dir.is_dir() {
        return Err(input(format!("{}: no such batch folder", dir.display())));
    }
    let sd = shards_dir(dir);
    if !sd.is_dir() {
        return Err(input(format!(
            "{}: no shards folder: run `codesign batch ... --out {} --shard I/N` first",
            sd.display(),
            dir.display()
        )));
    }
    let mut found: Found = Vec::new();
    for e in std::fs::read_dir(&sd).map_err(|e| BatchError::io(&sd, e))? {
        let e = e.map_err(|e| BatchError::io(&sd, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if let Some((i, n)) = parse_file_name(&name) {
            found.push((i, n, e.path()));
        }
    }
    if found.is_empty() {
        return Err(input(format!(
            "{}: no shard files (shard-I-of-N.jsonl)",
            sd.display()
        )));
    }
    found.sort();
    let mut counts: Vec<usize> = found.iter().map(|f| f.1).collect();
    counts.sort_unstable();
    counts.dedup();
    if counts.len() > 1 {
        let list: Vec<String> = counts.iter().map(|c| c.to_string()).collect();
        return Err(input(format!(
            "{}: shards of different batches are mixed (N = {}): remove the stale shard files",
            sd.display(),
            list.join(" and N = ")
        )));
    }
    let n = counts[0];
    if let Some((i, _, p)) = found.iter().find(|f| f.0 >= n || n == 0) {
        return Err(input(format!(
            "{}: shard {i} does not exist among {n} shard(s)",
            p.display()
        )));
    }
    // `n` comes from a file name: list the first few absent shards, never walk all of 0..n.
    let have: std::collections::BTreeSet<usize> = found.iter().map(|f| f.0).collect();
    let absent: Vec<usize> = (0..n).filter(|i| !have.contains(i)).take(20).collect();
    if !absent.is_empty() {
        let all = n - have.len();
        let more = if all > absent.len() {
            format!(",... ({all} in all)")
        } else {
            String::new()
        };
        return Err(input(format!(
            "{}: shard(s) {}{more} of {n} missing: rerun them (`codesign missing {} --shards {n}` lists them)",
            sd.display(),
            array_list(&absent),
            dir.display()
        )));
    }
    Ok((sd, n, found))
}

/// The result lines gathered so far, by job: `(line, file name, line number)`.
#[derive(Default)]
struct Gathered {
    first: Option<(ShardHeader, String)>,
    /// Jobs in the batch (the first header's count: not trusted to size anything).
    jobs: usize,
    /// By job: `(line, hash, file name, line number)`.
    slots: BTreeMap<usize, (String, String, String, usize)>,
}

impl Gathered {
    /// Checks the header of shard `i` of `n` against the first shard's.
    fn header(
        &mut self,
        path: &Path,
        name: &str,
        text: &str,
        i: usize,
        n: usize,
    ) -> Result<(), BatchError> {
        let h = header_of(text).map_err(|e| input(format!("{}: {e}", path.display())))?;
        if h.shard != i || h.shards != n {
            return Err(input(format!(
                "{}: the header says shard {} of {}, the name shard {i} of {n}",
                path.display(),
                h.shard,
                h.shards
            )));
        }
        let Some((f, fname)) = &self.first else {
            self.jobs = h.jobs;
            self.first = Some((h, name.to_string()));
            return Ok(());
        };
        if h.study_hash != f.study_hash {
            return Err(input(format!(
                "{}: study hash {} differs from {fname}'s {}: the shards come from \
                 different batches (problem files or codesign versions)",
                path.display(),
                h.study_hash,
                f.study_hash
            )));
        }
        if h.version != f.version || h.jobs != f.jobs {
            return Err(input(format!(
                "{}: written by codesign {} for {} jobs, but {fname} by codesign {} for {} jobs",
                path.display(),
                h.version,
                h.jobs,
                f.version,
                f.jobs
            )));
        }
        Ok(())
    }

    /// Reads shard `i` of `n`: its header, then each job line into its slot.
    fn add(&mut self, path: &Path, i: usize, n: usize) -> Result<(), BatchError> {
        let name = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let bytes = std::fs::read(path).map_err(|e| BatchError::io(path, e))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            input(format!(
                "{}: not a shard file (not UTF-8 text at byte {}): remove it and rerun that shard",
                path.display(),
                e.utf8_error().valid_up_to()
            ))
        })?;
        self.header(path, &name, &text, i, n)?;
        for (ln, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            let at = format!("{}:{}", path.display(), ln + 1);
            let id: RecordId = serde_json::from_str(line)
                .map_err(|e| input(format!("{at}: not a job result line: {e}")))?;
            if id.job >= self.jobs {
                return Err(input(format!(
                    "{at}: job {} does not exist: the batch has {} jobs",
                    id.job, self.jobs
                )));
            }
            if let Some((_, _, other, oln)) = self.slots.get(&id.job) {
                return Err(input(format!(
                    "{at}: job {} appears twice (also in {other} line {oln}): remove the duplicate",
                    id.job
                )));
            }
            if id.job % n != i {
                return Err(input(format!(
                    "{at}: job {} belongs to shard {} of {n}, not shard {i}",
                    id.job,
                    id.job % n
                )));
            }
            self.slots
                .insert(id.job, (line.to_string(), id.hash, name.clone(), ln + 1));
        }
        Ok(())
    }

    /// Every job present once, and the study hash recomputed from the job hashes.
    fn finish(self, sd: &Path, n: usize) -> Result<Collected, BatchError> {
        let (header, _) = self
            .first
            .ok_or_else(|| input(format!("{}: no shards", sd.display())))?;
        // The first job without a line (the header's count may be absurd: stop at the first).
        if let Some(j) = (0..self.jobs).find(|j| !self.slots.contains_key(j)) {
            return Err(input(format!(
                "{}: job {j} is missing from shard-{}-of-{n}.jsonl: rerun that shard",
                sd.display(),
                j % n
            )));
        }
        let computed = super::study_hash(self.slots.values().map(|s| s.1.as_str()));
        if computed != header.study_hash {
            return Err(input(format!(
                "{}: the job hashes give study hash {computed}, the headers say {}: shard files were edited or mixed",
                sd.display(),
                header.study_hash
            )));
        }
        Ok(Collected {
            header,
            lines: self.slots.into_values().map(|s| s.0).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs_parse_and_check() {
        assert_eq!(
            ShardSpec::parse("1/3").unwrap(),
            ShardSpec { index: 1, count: 3 }
        );
        for bad in ["3/3", "0/0", "a/2", "1", "-1/2", "1/2/3"] {
            assert!(ShardSpec::parse(bad).is_err(), "{bad}");
        }
        assert!(
            ShardSpec::from_task_id(4, None)
                .unwrap_err()
                .to_string()
                .contains("SLURM_ARRAY_TASK_ID")
        );
        assert!(
            ShardSpec::from_task_id(4, Some("4"))
                .unwrap_err()
                .to_string()
                .contains("does not exist")
        );
        assert!(ShardSpec::from_task_id(4, Some("x")).is_err());
        // --shards 0 is named as typed, with or without a task id (not `--shard I/0`)
        for id in [None, Some("0")] {
            let e = ShardSpec::from_task_id(0, id).unwrap_err().to_string();
            assert_eq!(e, "--shards 0: the number of shards must be at least 1");
        }
        assert_eq!(ShardSpec::from_task_id(4, Some("3")).unwrap().index, 3);
        let s = ShardSpec::new(2, 3).unwrap();
        assert!(s.owns(2) && s.owns(5) && !s.owns(3));
        assert_eq!(s.file_name(), "shard-2-of-3.jsonl");
        assert_eq!(parse_file_name("shard-2-of-3.jsonl"), Some((2, 3)));
        assert_eq!(parse_file_name(".shard-2-of-3.jsonl.77.tmp"), None);
        assert_eq!(parse_file_name("shard-x-of-3.jsonl"), None);
    }

    #[test]
    fn array_lists_compress_runs() {
        assert_eq!(array_list(&[]), "");
        assert_eq!(array_list(&[2]), "2");
        assert_eq!(array_list(&[1, 3]), "1,3");
        assert_eq!(array_list(&[0, 1, 2, 5, 7, 8]), "0-2,5,7-8");
    }
}
