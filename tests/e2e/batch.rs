//! Batch runs: `codesign batch` (variants, resume, SIGKILL), shards as subprocesses merged by
//! `codesign merge` byte-identically to the unsharded batch, the merge's error cases, and
//! `codesign missing`. The fixture set `tests/fixtures/batch_set/` holds 7 jobs: 6 variants of
//! the paper's simulation study and one plain file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

/// The fixture folder of 7 jobs.
fn set() -> String {
    fixture("batch_set").to_str().unwrap().to_string()
}

/// `codesign ARGS` from the repository root, outside any SLURM array task.
fn cmd(args: &[&str]) -> Command {
    let mut c = Command::new(bin());
    c.args(args)
        .current_dir(root())
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT");
    c
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        stdout(&o),
        stderr(&o)
    );
    o
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs the unsharded batch of `paths` into `dir`.
fn batch(paths: &[&str], dir: &Path, extra: &[&str]) -> Output {
    let mut a = vec!["batch"];
    a.extend(paths);
    a.extend(["--out", s(dir)]);
    a.extend(extra);
    cmd(&a).output().unwrap()
}

/// `summary.json` and `summary.csv` of a batch folder.
fn summaries(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(dir.join("summary.json")).unwrap(),
        std::fs::read(dir.join("summary.csv")).unwrap(),
    )
}

/// The result files in `dir/jobs` (name -> bytes), temporary files left out.
fn job_files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir.join("jobs"))
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json") && !n.starts_with('.'))
        .map(|n| {
            let b = std::fs::read(dir.join("jobs").join(&n)).unwrap();
            (n, b)
        })
        .collect()
}

/// The unsharded reference run of the fixture set (computed once per test that needs it).
fn reference(name: &str) -> PathBuf {
    let d = temp_dir(name).join("local");
    ok(batch(&[&set()], &d, &["--quiet"]));
    d
}

/// Runs all `n` shards of the fixture set into `dir` as concurrent subprocesses.
fn run_shards(dir: &Path, n: usize) {
    let children: Vec<_> = (0..n)
        .map(|i| {
            let spec = format!("{i}/{n}");
            cmd(&[
                "batch",
                &set(),
                "--out",
                s(dir),
                "--shard",
                &spec,
                "--quiet",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
        })
        .collect();
    for c in children {
        ok(c.wait_with_output().unwrap());
    }
}

fn merge(dir: &Path) -> Output {
    cmd(&["merge", s(dir)]).output().unwrap()
}

#[test]
fn batch_expands_variants_and_writes_summaries() {
    let d = temp_dir("batch_summary").join("out");
    let o = ok(batch(&[&set()], &d, &[]));
    let table = stdout(&o);
    // Header plus one row per job.
    assert_eq!(table.lines().count(), 8, "{table}");
    assert!(table.contains("a_paper[5]") && table.contains("double-integrator"));
    assert!(
        stderr(&o).contains("7 jobs (7 run, 0 already done)"),
        "{}",
        stderr(&o)
    );
    let (json, csv) = summaries(&d);
    let csv = String::from_utf8(csv).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 8);
    assert!(rows[0].starts_with("job,name,source,hash,controller.r,disturbance[0].initial.theta,"));
    // Grid in key order, the last key fastest: (R, theta) = (0.05, 0.1), (0.05, 0.3), ...
    assert!(
        rows[2].starts_with("1,a_paper[1],a_paper.toml,"),
        "{}",
        rows[2]
    );
    assert!(
        rows[2].contains(",[[0.05]],0.3,0,pendulum,matrix,k,"),
        "{}",
        rows[2]
    );
    assert!(rows[7].starts_with("6,double-integrator,b_plain.toml,"));
    let v: serde_json::Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(v["jobs"], 7);
    assert!(v.get("timing").is_none());
    let r0 = &v["results"][0];
    assert_eq!(r0["variant"]["disturbance[0].initial.theta"], 0.1);
    let red = r0["studies"][0]["J_reduction_pct"].as_f64().unwrap();
    assert!(red > 10.0 && red < 90.0, "J reduction {red}");
    assert_eq!(r0["result"]["studies"][0]["verified"], true);
    // A larger R gives a different controller, hence a different J.
    assert_ne!(
        v["results"][0]["studies"][0]["baseline_J"],
        v["results"][4]["studies"][0]["baseline_J"]
    );
    assert_eq!(job_files(&d).len(), 7);
}

#[test]
fn sharded_merges_are_byte_identical_to_the_unsharded_batch() {
    let local = reference("batch_shards");
    let want = summaries(&local);
    for n in [1, 2, 3, 7] {
        let d = root()
            .join("target/e2e-tmp/batch_shards")
            .join(format!("n{n}"));
        // Entries a SLURM submit script makes beforehand must not disturb batch or merge.
        std::fs::create_dir_all(d.join("shards")).unwrap();
        std::fs::create_dir_all(d.join("slurm-logs")).unwrap();
        std::fs::write(d.join("slurm-logs/shard-0-of-1.1.out"), "log\n").unwrap();
        run_shards(&d, n);
        for i in 0..n {
            let f = d.join(format!("shards/shard-{i}-of-{n}.jsonl"));
            let text = std::fs::read_to_string(&f).unwrap();
            let head: serde_json::Value =
                serde_json::from_str(text.lines().next().unwrap()).unwrap();
            assert_eq!(head["shard"], i);
            assert_eq!(head["shards"], n);
            assert_eq!(head["jobs"], 7);
            assert_eq!(head["version"], env!("CARGO_PKG_VERSION"));
            assert_eq!(text.lines().count() - 1, (i..7).step_by(n).count());
        }
        let o = ok(merge(&d));
        assert!(stdout(&o).contains("a_paper[3]"));
        assert!(
            summaries(&d) == want,
            "n = {n}: merge differs from the unsharded batch"
        );
        assert_eq!(job_files(&d), job_files(&local), "n = {n}");
    }
}

#[test]
fn shards_from_slurm_array_task_id() {
    let local = reference("batch_slurm_env");
    let d = root().join("target/e2e-tmp/batch_slurm_env/array");
    for i in 0..3 {
        // SLURM_ARRAY_TASK_COUNT is wrong when only failed tasks are resubmitted: ignored.
        ok(
            cmd(&["batch", &set(), "--out", s(&d), "--shards", "3", "--quiet"])
                .env("SLURM_ARRAY_TASK_ID", i.to_string())
                .env("SLURM_ARRAY_TASK_COUNT", "1")
                .output()
                .unwrap(),
        );
    }
    ok(merge(&d));
    assert!(summaries(&d) == summaries(&local));
    let o = cmd(&["batch", &set(), "--out", s(&d), "--shards", "3"])
        .output()
        .unwrap();
    assert_input_error(&o, &["SLURM_ARRAY_TASK_ID", "--shard I/3"]);
    let o = cmd(&["batch", &set(), "--out", s(&d), "--shards", "3"])
        .env("SLURM_ARRAY_TASK_ID", "3")
        .output()
        .unwrap();
    assert_input_error(&o, &["SLURM_ARRAY_TASK_ID=3", "does not exist"]);
    let o = cmd(&["batch", &set(), "--out", s(&d), "--shard", "3/3"])
        .output()
        .unwrap();
    assert_input_error(&o, &["--shard 3/3", "does not exist"]);
    let o = cmd(&["batch", &set(), "--out", s(&d), "--shard", "x"])
        .output()
        .unwrap();
    assert_input_error(&o, &["--shard", "I/N"]);
    let o = cmd(&[
        "batch",
        &set(),
        "--out",
        s(&d),
        "--shard",
        "0/2",
        "--shards",
        "2",
    ])
    .output()
    .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// A fresh copy of a complete 3-shard folder for one error case.
fn shard_copy(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to.join("shards")).unwrap();
    for e in std::fs::read_dir(from.join("shards")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join("shards").join(e.file_name())).unwrap();
    }
}

#[test]
fn merge_errors_exit_2_with_a_clear_message() {
    let base = temp_dir("batch_merge_errors");
    let good = base.join("good");
    run_shards(&good, 3);
    ok(merge(&good));
    let sh = |d: &Path, i: usize| d.join(format!("shards/shard-{i}-of-3.jsonl"));

    let d = base.join("missing");
    shard_copy(&good, &d);
    std::fs::remove_file(sh(&d, 1)).unwrap();
    assert_input_error(&merge(&d), &["shard(s) 1 of 3 missing"]);
    assert!(!d.join("summary.json").exists());

    let d = base.join("duplicate");
    shard_copy(&good, &d);
    let line = std::fs::read_to_string(sh(&d, 0))
        .unwrap()
        .lines()
        .nth(1)
        .unwrap()
        .to_string();
    let mut t = std::fs::read_to_string(sh(&d, 1)).unwrap();
    t.push_str(&line);
    t.push('\n');
    std::fs::write(sh(&d, 1), t).unwrap();
    assert_input_error(&merge(&d), &["job 0 appears twice", "shard-1-of-3.jsonl"]);

    let d = base.join("hash");
    shard_copy(&good, &d);
    let t = std::fs::read_to_string(sh(&d, 2)).unwrap();
    let head: serde_json::Value = serde_json::from_str(t.lines().next().unwrap()).unwrap();
    let old = head["study_hash"].as_str().unwrap();
    std::fs::write(sh(&d, 2), t.replacen(old, &"0".repeat(32), 1)).unwrap();
    assert_input_error(
        &merge(&d),
        &["shard-2-of-3.jsonl", "study hash", "different batches"],
    );

    let d = base.join("mixed");
    shard_copy(&good, &d);
    std::fs::copy(sh(&good, 0), d.join("shards/shard-0-of-2.jsonl")).unwrap();
    assert_input_error(&merge(&d), &["mixed", "N = 2 and N = 3"]);

    let d = base.join("lost_job");
    shard_copy(&good, &d);
    let t = std::fs::read_to_string(sh(&d, 1)).unwrap();
    let kept: Vec<&str> = t.lines().take(2).collect();
    std::fs::write(sh(&d, 1), kept.join("\n") + "\n").unwrap();
    assert_input_error(&merge(&d), &["job 4 is missing", "shard-1-of-3.jsonl"]);

    assert_input_error(&merge(&base.join("nowhere")), &["no such batch folder"]);
}

#[test]
fn missing_lists_the_shards_to_resubmit() {
    let d = temp_dir("batch_missing").join("out");
    for i in [0, 2] {
        ok(cmd(&[
            "batch",
            &set(),
            "--out",
            s(&d),
            "--shard",
            &format!("{i}/4"),
            "--quiet",
        ])
        .output()
        .unwrap());
    }
    let m = |n: &str| ok(cmd(&["missing", s(&d), "--shards", n]).output().unwrap());
    assert_eq!(stdout(&m("4")), "1,3\n");
    assert_eq!(stdout(&m("5")), "0-4\n");
    // A truncated shard file counts as missing.
    std::fs::write(d.join("shards/shard-2-of-4.jsonl"), "").unwrap();
    assert_eq!(stdout(&m("4")), "1-3\n");
    for i in 1..4 {
        ok(cmd(&[
            "batch",
            &set(),
            "--out",
            s(&d),
            "--shard",
            &format!("{i}/4"),
            "--quiet",
        ])
        .output()
        .unwrap());
    }
    assert_eq!(stdout(&m("4")), "\n");
    let o = cmd(&["missing", s(&d.join("nope")), "--shards", "4"])
        .output()
        .unwrap();
    assert_input_error(&o, &["no such batch folder"]);
}

#[test]
fn resume_after_deleting_results_gives_identical_output() {
    let d = temp_dir("batch_resume").join("out");
    ok(batch(&[&set()], &d, &["--quiet"]));
    let want = summaries(&d);
    let files = job_files(&d);
    for (k, name) in files.keys().enumerate() {
        let p = d.join("jobs").join(name);
        match k {
            0 | 3 => std::fs::remove_file(p).unwrap(),
            5 => std::fs::write(p, "{\"job\": 0, \"trunc").unwrap(),
            _ => {}
        }
    }
    std::fs::remove_file(d.join("summary.json")).unwrap();
    let o = ok(batch(&[&set()], &d, &[]));
    assert!(
        stderr(&o).contains("(3 run, 4 already done)"),
        "{}",
        stderr(&o)
    );
    assert!(summaries(&d) == want);
    assert_eq!(job_files(&d), files);
}

#[test]
fn sigkill_then_rerun_matches_an_uninterrupted_run() {
    let paper = root().join("problems/batch-paper-variants.toml");
    let paper = s(&paper).to_string();
    let base = temp_dir("batch_sigkill");
    let full = base.join("full");
    ok(batch(&[&paper], &full, &["--quiet"]));
    let d = base.join("killed");
    let mut child = cmd(&["batch", &paper, "--out", s(&d), "--jobs", "1", "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it as soon as the first result is on disk, mid-batch.
    let t0 = Instant::now();
    let jobs = d.join("jobs");
    while t0.elapsed() < Duration::from_secs(60) {
        let n = std::fs::read_dir(&jobs)
            .map(|r| {
                r.filter_map(|e| e.ok())
                    .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
                    .count()
            })
            .unwrap_or(0);
        if n > 0 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    assert!(
        !d.join("summary.json").exists(),
        "the batch finished before it could be killed"
    );
    let o = ok(batch(&[&paper], &d, &["--jobs", "1"]));
    let err = stderr(&o);
    let done: usize = err
        .split(" run, ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no job count in {err}"));
    assert!((1..8).contains(&done), "{err}");
    assert!(summaries(&d) == summaries(&full));
    assert_eq!(job_files(&d), job_files(&full));
}

#[test]
fn check_counts_and_validates_the_batch_variants() {
    let o = ok(cmd(&["check", "problems/batch-paper-variants.toml"])
        .output()
        .unwrap());
    assert!(
        stdout(&o).contains("; batch of 8 variants)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn bad_batch_tables_exit_2_naming_the_file_and_key() {
    let d = temp_dir("batch_bad");
    let cases: &[(&str, &[&str])] = &[
        (
            "batch_bad_key.toml",
            &[
                "batch_bad_key.toml:",
                "controller.gain_scale",
                "unknown field",
            ],
        ),
        (
            "batch_bad_value.toml",
            &[
                "batch_bad_value.toml:",
                "controller.r",
                "variant 1",
                "positive definite",
            ],
        ),
        (
            "batch_bad_index.toml",
            &["batch_bad_index.toml:", "disturbance[1]", "1 element"],
        ),
        (
            "batch_list_mismatch.toml",
            &["batch_list_mismatch.toml:", "controller.r", "equal lengths"],
        ),
    ];
    for (file, needles) in cases {
        let o = batch(&[s(&fixture(file))], &d.join("out"), &[]);
        assert_input_error(&o, needles);
        assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
        // `codesign check` expands the variants too, with the same message.
        let c = cmd(&["check", s(&fixture(file))]).output().unwrap();
        assert_input_error(&c, needles);
        assert_eq!(stderr(&c), stderr(&o), "check and batch agree on {file}");
    }
    assert!(
        !d.join("out").exists(),
        "nothing is written for a bad batch"
    );
    let o = batch(&["no/such/dir"], &d.join("out"), &[]);
    assert_input_error(&o, &["no/such/dir", "no such problem file or folder"]);
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = batch(&[s(&empty)], &d.join("out"), &[]);
    assert_input_error(&o, &["no .toml problem files"]);
}

/// A reduced `problems/three-mass-chain-combine.toml` (a damper at each mass, a 3-point grid,
/// a small search, `combine = 2`: 3 singles, then the 3 pairs of them) in a fresh folder.
fn combine_problem(name: &str) -> PathBuf {
    let text =
        std::fs::read_to_string(root().join("problems/three-mass-chain-combine.toml")).unwrap();
    let head = &text[..text.find("\n[explore]").unwrap() + 1];
    let p = temp_dir(name).join("chain.toml");
    std::fs::write(
        &p,
        format!(
            "{head}[explore]\ndofs = \"all\"\ncomponents = [\"linear_damper\"]\ngrid = 3\n\
             combine = 2\nsearch = {{ samples = 8, max_evals = 20 }}\n\n\
             [explore.bounds]\nlinear_damper = {{ c = [0.0, 10.0] }}\n"
        ),
    )
    .unwrap();
    p
}

/// The result files of the combination jobs of a batch folder (from its summary).
fn combination_files(dir: &Path) -> Vec<PathBuf> {
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    v["results"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["variant"]["explore.singles"].is_array())
        .map(|r| {
            dir.join("jobs")
                .join(format!("{}.json", r["hash"].as_str().unwrap()))
        })
        .collect()
}

#[test]
fn a_combining_exploration_batches_as_codesign_run_designs_it() {
    let p = combine_problem("batch_combine");
    let dir = p.parent().unwrap();
    let run = run_file_json(s(&p), &[]);
    let one = dir.join("j1");
    let o = ok(batch(&[s(&p)], &one, &["--jobs", "1"]));
    // 3 singles, then the 3 pairs of them at distinct masses
    assert!(
        stderr(&o).contains("batch: 6 jobs, 3 of them combinations (6 run, 0 already done)"),
        "{}",
        stderr(&o)
    );
    let sum: serde_json::Value =
        serde_json::from_slice(&std::fs::read(one.join("summary.json")).unwrap()).unwrap();
    let (a, b) = (
        run["designs"].as_array().unwrap(),
        sum["designs"].as_array().unwrap(),
    );
    assert_eq!(a.len(), 6);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        for key in [
            "rank",
            "dof",
            "component",
            "status",
            "parameters",
            "values",
            "J",
            "J_baseline",
            "components",
            "over_best_part",
            "study",
        ] {
            // bit-identical: the same JSON numbers
            assert_eq!(
                x.get(key),
                y.get(key),
                "{key} of {} {}",
                x["dof"],
                x["component"]
            );
        }
    }
    assert!(a.iter().filter(|d| d.get("components").is_some()).count() == 3);
    // each combination's job is the multi-component [[study]] with its singles' optima
    let combos = combination_files(&one);
    assert_eq!(combos.len(), 3);
    // --jobs 2: the same bytes
    let two = dir.join("j2");
    ok(batch(&[s(&p)], &two, &["--jobs", "2", "--quiet"]));
    assert!(summaries(&one) == summaries(&two), "--jobs 1 and 2 differ");
    // resumable: only the deleted combination runs again
    std::fs::remove_file(&combos[1]).unwrap();
    let o = ok(batch(&[s(&p)], &one, &[]));
    assert!(
        stderr(&o).contains("(1 run, 5 already done)"),
        "{}",
        stderr(&o)
    );
    assert!(summaries(&one) == summaries(&two));
    assert_eq!(job_files(&one), job_files(&two));
    // A single whose optimum changes (its result edited: still a valid result of its job)
    // re-runs the two combinations it enters, which start from its optimum; the third is kept.
    let sum: serde_json::Value =
        serde_json::from_slice(&std::fs::read(one.join("summary.json")).unwrap()).unwrap();
    let first = &sum["results"][0];
    let path = one
        .join("jobs")
        .join(format!("{}.json", first["hash"].as_str().unwrap()));
    let mut rec: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let v = &mut rec["result"]["studies"][0]["optimum"]["values"][0];
    *v = serde_json::json!(f(v) * 0.9);
    std::fs::write(&path, format!("{rec}\n")).unwrap();
    let o = ok(batch(&[s(&p)], &one, &[]));
    assert!(
        stderr(&o).contains("(2 run, 4 already done)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn combining_shards_wait_for_the_singles_then_merge_as_the_unsharded_batch() {
    let p = combine_problem("batch_combine_shards");
    let dir = p.parent().unwrap();
    let local = dir.join("local");
    ok(batch(&[s(&p)], &local, &["--quiet"]));
    // Shards run one after the other: shard 0 finds shard 1's singles missing.
    let a = dir.join("seq");
    let shard = |i: usize, d: &Path| {
        cmd(&[
            "batch",
            s(&p),
            "--out",
            s(d),
            "--shard",
            &format!("{i}/2"),
            "--quiet",
        ])
        .output()
        .unwrap()
    };
    let o = shard(0, &a);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    for needle in ["wait for 1 single(s)", "of shard(s) 1", "rerun this shard"] {
        assert!(stderr(&o).contains(needle), "{needle}: {}", stderr(&o));
    }
    assert!(!a.join("shards/shard-0-of-2.jsonl").exists());
    let m = ok(cmd(&["missing", s(&a), "--shards", "2"]).output().unwrap());
    assert_eq!(stdout(&m), "0-1\n");
    ok(shard(1, &a));
    ok(shard(0, &a));
    ok(merge(&a));
    assert!(
        summaries(&a) == summaries(&local),
        "sequential shards differ"
    );
    // As the SLURM script runs them: every shard's first phase, then every shard.
    let b = dir.join("array");
    for phase in [&["--phase", "first"][..], &[]] {
        for i in 0..2 {
            let mut args = vec!["batch", s(&p), "--out", s(&b), "--shards", "2", "--quiet"];
            args.extend(phase);
            ok(cmd(&args)
                .env("SLURM_ARRAY_TASK_ID", i.to_string())
                .output()
                .unwrap());
            let written = b.join(format!("shards/shard-{i}-of-2.jsonl")).exists();
            assert_eq!(written, phase.is_empty(), "shard {i} {phase:?}");
        }
    }
    ok(merge(&b));
    assert!(
        summaries(&b) == summaries(&local),
        "two-phase shards differ"
    );
    assert_eq!(job_files(&b), job_files(&local));
    // The submit script of such a batch runs the two phases as two arrays, the second after
    // the first: run here through a stand-in for sbatch that runs each job at once.
    let c = dir.join("slurm");
    let o = ok(cmd(&[
        "slurm-script",
        s(&p),
        "--shards",
        "2",
        "--cpus-per-task",
        "1",
        "--out",
        s(&c),
    ])
    .output()
    .unwrap());
    let script = stdout(&o);
    assert!(script.contains("--shards 2 --phase first\n"), "{script}");
    assert!(
        script.contains("--dependency=\"afterok:$first_id\""),
        "{script}"
    );
    let fake = dir.join("fake-bin");
    std::fs::create_dir_all(&fake).unwrap();
    std::fs::write(fake.join("sbatch"), FAKE_SBATCH).unwrap();
    {
        use std::os::unix::fs::PermissionsExt as _;
        let mode = std::fs::Permissions::from_mode(0o755);
        std::fs::set_permissions(fake.join("sbatch"), mode).unwrap();
    }
    std::fs::write(dir.join("submit.sh"), &script).unwrap();
    let path = format!("{}:{}", s(&fake), std::env::var("PATH").unwrap());
    let o = ok(Command::new("bash")
        .args([s(&dir.join("submit.sh")), "--wait"])
        .env("PATH", path)
        .env("FAKE_SBATCH_LOG", dir.join("sbatch.log"))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap());
    let log = std::fs::read_to_string(dir.join("sbatch.log")).unwrap();
    let jobs: Vec<&str> = log.lines().collect();
    assert_eq!(jobs.len(), 3, "{log}");
    assert!(jobs[0].contains("--job-name=codesign-first"), "{log}");
    assert!(jobs[1].contains("--dependency=afterok:101"), "{log}");
    assert!(jobs[2].contains("--dependency=afterok:102"), "{log}");
    assert!(stdout(&o).contains("merge job 103 done"), "{}", stdout(&o));
    assert!(
        summaries(&c) == summaries(&local),
        "the SLURM batch differs"
    );
}

/// A stand-in for `sbatch` (bash, on PATH): logs its arguments to `$FAKE_SBATCH_LOG`, numbers
/// jobs from 101, and runs the job script from standard input at once (an array's tasks one
/// after the other, with SLURM_ARRAY_TASK_ID), in `--chdir`; a job whose dependency failed is
/// not run and counts as failed; prints the job id (`--parsable`). The jobs' output goes to
/// `$FAKE_SBATCH_LOG.out`.
const FAKE_SBATCH: &str = r#"#!/usr/bin/env bash
set -uo pipefail
log=$FAKE_SBATCH_LOG
array="" dep="" dir=$PWD
for a in "$@"; do
    case $a in
        --array=*) array=${a#--array=0-} ;;
        --dependency=*) dep=${a#--dependency=afterok:} ;;
        --chdir=*) dir=${a#--chdir=} ;;
    esac
done
job=$(mktemp)
cat >"$job"
id=$(($(cat "$log.count" 2>/dev/null || echo 100) + 1))
echo "$id" >"$log.count"
echo "$*" >>"$log"
if [[ -n $dep && -e $log.failed.$dep ]]; then
    touch "$log.failed.$id"
elif [[ -n $array ]]; then
    for ((i = 0; i <= array; i++)); do
        (cd "$dir" && SLURM_JOB_ID=$id SLURM_ARRAY_TASK_ID=$i bash "$job" >>"$log.out" 2>&1) || touch "$log.failed.$id"
    done
else
    (cd "$dir" && SLURM_JOB_ID=$id bash "$job" >>"$log.out" 2>&1) || touch "$log.failed.$id"
fi
echo "$id"
"#;
