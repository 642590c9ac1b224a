//! The shard merge (`codesign merge`) on corrupted shard files, and the batch resume on
//! corrupted job files: a real batch of 6 small jobs in 3 shards, then bytes and lines of its
//! files mutated. A merge either writes a whole summary (the intact batch's where the files are
//! intact: a corrupted number that still reads as a result cannot be told apart) or fails with
//! a one-line input error and writes no summary; a resume re-runs every job file the summary
//! could not read, and the re-run gives the intact result.

use std::path::{Path, PathBuf};

use codesign::batch::{self, BatchError, ShardSpec, shard, summary};
use proptest::prelude::*;
use proptest::test_runner::TestCaseResult;

use crate::harness::{ByteEdit, Edit, apply, apply_bytes, byte_edit, check, edit, one_line, root};

const PROBLEM: &str = r#"name = "merge-fuzz"
[plant]
kind = "state_space"
a = [[0.0, 1.0], [0.0, 0.0]]
b = [[0.0], [1.0]]
[controller]
kind = "lqr"
q = [1.0, 1.0]
r = [[1.0]]
[simulation]
horizon = 0.5
[batch]
vary = { "controller.r" = [[[0.5]], [[1.0]], [[2.0]]], "controller.q" = [[1.0, 1.0], [2.0, 1.0]] }
"#;

const SHARDS: usize = 3;

/// A folder of the fuzz runs under the target folder.
fn scratch(name: &str) -> PathBuf {
    let d = root()
        .join("target")
        .join("fuzz-tmp")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The batch: its problem file, jobs, study hash.
fn jobs(dir: &Path) -> (Vec<batch::Job>, String) {
    let f = dir.join("merge-fuzz.toml");
    std::fs::write(&f, PROBLEM).unwrap();
    let jobs = batch::expand_files(&[f]).unwrap();
    assert_eq!(jobs.len(), 6);
    let hash = batch::study_hash(jobs.iter().map(|j| j.hash.as_str()));
    (jobs, hash)
}

/// Runs the shards into `dir`; returns the summary of the merge.
fn run_shards(dir: &Path, jobs: &[batch::Job], hash: &str) -> summary::Summary {
    for i in 0..SHARDS {
        let spec = ShardSpec::new(i, SHARDS).unwrap();
        let owned: Vec<&batch::Job> = jobs.iter().filter(|j| spec.owns(j.id)).collect();
        let out = batch::run_jobs(&owned, dir, |_| {}, || {}).unwrap();
        shard::write_shard(dir, spec, hash, jobs.len(), &out.lines).unwrap();
    }
    merge(dir).unwrap()
}

/// What `codesign merge` does before printing.
fn merge(dir: &Path) -> Result<summary::Summary, BatchError> {
    let got = shard::collect(dir)?;
    let sum = summary::build(&got.header.version, &got.header.study_hash, &got.lines)?;
    summary::write(dir, &sum)?;
    Ok(sum)
}

fn input_error(e: BatchError) -> TestCaseResult {
    prop_assert!(
        matches!(e, BatchError::Input(_)),
        "not an input error: {e:?}"
    );
    one_line(&e.to_string())
}

#[test]
fn corrupted_shards_merge_to_the_intact_summary_or_fail_cleanly() {
    let base = scratch("merge");
    let (jobs, hash) = jobs(&base);
    let good = base.join("good");
    let want = run_shards(&good, &jobs, &hash);
    let files: Vec<(String, String)> = (0..SHARDS)
        .map(|i| {
            let name = ShardSpec::new(i, SHARDS).unwrap().file_name();
            let text = std::fs::read_to_string(good.join("shards").join(&name)).unwrap();
            (name, text)
        })
        .collect();
    let header = files[0].1.lines().next().unwrap().to_string();
    let lines: Vec<String> = vec![
        header.replace("\"jobs\":6", "\"jobs\":18446744073709551615"),
        header.replace("\"jobs\":6", "\"jobs\":1000000000000"),
        header.replace("\"shards\":3", "\"shards\":0"),
        "{\"job\": 99999999999999, \"hash\": \"x\"}".into(),
        "{\"job\": 0}".into(),
        "{}".into(),
        "null".into(),
        "[".into(),
    ];
    let d = base.join("case");
    let strategy = (
        0..SHARDS,
        proptest::collection::vec(edit(lines), 0..3),
        proptest::collection::vec(byte_edit(), 0..3),
        proptest::option::of(0..1_000_000_000_000usize),
    );
    check(
        600,
        strategy,
        |(k, edits, bytes, extra): (usize, Vec<Edit>, Vec<ByteEdit>, Option<usize>)| {
            let _ = std::fs::remove_dir_all(&d);
            std::fs::create_dir_all(d.join("shards")).unwrap();
            for (i, (name, text)) in files.iter().enumerate() {
                let text = if i == k {
                    apply_bytes(apply(text, &edits).as_bytes(), &bytes)
                } else {
                    text.as_bytes().to_vec()
                };
                std::fs::write(d.join("shards").join(name), text).unwrap();
            }
            if let Some(n) = extra {
                // A stray file naming an absurd shard count.
                std::fs::write(d.join("shards").join(format!("shard-0-of-{n}.jsonl")), "").unwrap();
            }
            let intact = (0..SHARDS).all(|i| {
                std::fs::read_to_string(d.join("shards").join(&files[i].0))
                    .ok()
                    .as_ref()
                    == Some(&files[i].1)
            }) && extra.is_none();
            match merge(&d) {
                Ok(sum) => {
                    crate::harness::valid();
                    // A corrupted number that is still a valid result cannot be told apart.
                    prop_assert!(
                        !intact || sum == want,
                        "an intact merge gave another summary"
                    );
                    let json = std::fs::read_to_string(d.join("summary.json")).unwrap();
                    let csv = std::fs::read_to_string(d.join("summary.csv")).unwrap();
                    prop_assert!(json == sum.json && csv == sum.csv, "partial summary");
                    Ok(())
                }
                Err(e) => {
                    prop_assert!(!d.join("summary.json").exists(), "a failed merge wrote");
                    prop_assert!(!d.join("summary.csv").exists(), "a failed merge wrote");
                    input_error(e)
                }
            }
        },
    );
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn corrupted_job_files_are_run_again() {
    let base = scratch("resume");
    let (jobs, hash) = jobs(&base);
    let good = base.join("good");
    let want = run_shards(&good, &jobs, &hash);
    let all: Vec<&batch::Job> = jobs.iter().collect();
    let d = base.join("case");
    let names: Vec<String> = jobs.iter().map(|j| format!("{}.json", j.hash)).collect();
    let strategy = (0..jobs.len(), proptest::collection::vec(byte_edit(), 1..4));
    check(40, strategy, |(k, bytes): (usize, Vec<ByteEdit>)| {
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("jobs")).unwrap();
        for (i, n) in names.iter().enumerate() {
            let b = std::fs::read(good.join("jobs").join(n)).unwrap();
            let b = if i == k { apply_bytes(&b, &bytes) } else { b };
            std::fs::write(d.join("jobs").join(n), b).unwrap();
        }
        let out = batch::run_jobs(&all, &d, |_| {}, || {}).unwrap();
        prop_assert!(out.ran <= 1);
        if out.ran == 0 {
            crate::harness::valid();
        }
        // What the resume kept, the summary can read; what it ran again is the intact result.
        let sum = summary::build(batch::VERSION, &hash, &out.lines);
        prop_assert!(
            sum.is_ok(),
            "a kept job file the summary cannot read: {:?}",
            sum.err()
        );
        if out.ran == 1 {
            let sum = sum.unwrap();
            prop_assert!(sum.json == want.json && sum.csv == want.csv);
        }
        Ok(())
    });
    let _ = std::fs::remove_dir_all(&base);
}
