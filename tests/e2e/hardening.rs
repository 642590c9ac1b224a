//! Hostile and careless inputs through the real binary: problem names that would steer the
//! output folder, runs and batches killed with SIGKILL (then resumed), inputs past the
//! resource limits, and corrupted files, each an exit code 2 with a one-line message.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use crate::common::*;

/// A small problem that runs in a moment: no study, a short horizon.
fn tiny(name: &str) -> String {
    format!(
        "name = {name}\n[plant]\nkind = \"state_space\"\na = [[0.0, 1.0], [0.0, 0.0]]\n\
         b = [[0.0], [1.0]]\n[controller]\nkind = \"lqr\"\nq = [1.0, 1.0]\nr = [[1.0]]\n\
         [simulation]\nhorizon = 0.5\n"
    )
}

/// `codesign ARGS` run in `dir`.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .current_dir(dir)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .expect("failed to start codesign")
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        stderr(&o)
    );
    o
}

/// Every file under `dir`, relative, sorted.
fn tree(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    out.sort();
    out
}

/// Temporary files of the atomic writer's pattern (`.NAME.PID.tmp`) under `dir`.
fn temps(dir: &Path) -> Vec<String> {
    tree(dir)
        .into_iter()
        .filter(|p| {
            let n = Path::new(p)
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned();
            n.starts_with('.') && n.ends_with(".tmp")
        })
        .collect()
}

#[test]
fn problem_names_cannot_steer_the_output_folder() {
    let base = temp_dir("hardening_names");
    let cases = [
        ("\"../../escaped\"", "___.._escaped"),
        ("\"/abs/path\"", "_abs_path"),
        ("\"a/b\"", "a_b"),
        ("\"..\"", "__"),
        ("\".hidden\"", "_hidden"),
        ("\"Gelenk θ ü\"", "Gelenk____"),
        ("\"\"", "problem"),
    ];
    for (k, (name, slug)) in cases.iter().enumerate() {
        let work = base.join(format!("w{k}")).join("deep").join("work");
        std::fs::create_dir_all(&work).unwrap();
        std::fs::write(work.join("p.toml"), tiny(name)).unwrap();
        let o = ok(run_in(&work, &["run", "p.toml"]));
        assert!(
            stderr(&o).contains(&format!("out/{slug}")),
            "{name}: {}",
            stderr(&o)
        );
        let files = tree(&base.join(format!("w{k}")));
        assert!(
            files.iter().all(
                |f| f == "deep/work/p.toml" || f.starts_with(&format!("deep/work/out/{slug}/"))
            ),
            "{name} wrote outside out/{slug}/: {files:?}"
        );
        assert!(
            files.contains(&format!("deep/work/out/{slug}/report.md")),
            "{files:?}"
        );
    }
    assert!(
        !Path::new("/abs").exists(),
        "an absolute name wrote to /abs"
    );
    // --out is the user's choice and stays as given.
    let work = base.join("w0/deep/work");
    let o = ok(run_in(&work, &["run", "p.toml", "--out", "../chosen"]));
    assert!(stderr(&o).contains("../chosen"), "{}", stderr(&o));
    assert!(base.join("w0/deep/chosen/report.md").exists());
}

/// A pid that is not running: a child that has exited and been reaped.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

/// Files of a report folder other than `result.json` (its timing differs from run to run).
fn report_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    tree(dir)
        .into_iter()
        .filter(|f| f != "result.json" && !f.ends_with(".tmp"))
        .map(|f| {
            let b = std::fs::read(dir.join(&f)).unwrap();
            (f, b)
        })
        .collect()
}

#[test]
fn a_killed_run_leaves_whole_files_and_the_next_run_removes_its_temp_files() {
    let base = temp_dir("hardening_kill_run");
    let problem = root().join("problems/paper-simulation-window.toml");
    let problem = problem.to_str().unwrap();
    let want_dir = base.join("want");
    ok(run_in(
        &base,
        &[
            "run",
            problem,
            "--out",
            want_dir.to_str().unwrap(),
            "--quiet",
        ],
    ));
    let want = report_bytes(&want_dir);
    let d = base.join("killed");
    for ms in [0u64, 5, 15, 40, 80, 120, 160, 250] {
        let mut child = Command::new(bin())
            .args(["run", problem, "--out", d.to_str().unwrap(), "--quiet"])
            .current_dir(&base)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(ms));
        child.kill().unwrap(); // SIGKILL on Unix
        child.wait().unwrap();
        if !d.exists() {
            continue;
        }
        // Only whole files: each is the finished run's (result.json: valid JSON).
        for f in tree(&d).iter().filter(|f| !f.ends_with(".tmp")) {
            let b = std::fs::read(d.join(f)).unwrap();
            if f == "result.json" {
                serde_json::from_slice::<serde_json::Value>(&b)
                    .unwrap_or_else(|e| panic!("after {ms} ms: partial result.json: {e}"));
            } else {
                let w = want.iter().find(|(n, _)| n == f);
                assert!(w.is_some_and(|w| w.1 == b), "after {ms} ms: partial {f}");
            }
        }
    }
    // Leftovers of a killed writer, planted so the check does not hang on timing.
    std::fs::create_dir_all(&d).unwrap();
    let pid = dead_pid();
    std::fs::write(d.join(format!(".report.md.{pid}.tmp")), "half").unwrap();
    std::fs::write(d.join(format!(".sweep.csv.{pid}.tmp")), "half").unwrap();
    std::fs::write(d.join(format!(".notes.txt.{pid}.tmp")), "not ours").unwrap();
    ok(run_in(
        &base,
        &["run", problem, "--out", d.to_str().unwrap(), "--quiet"],
    ));
    assert_eq!(temps(&d), vec![format!(".notes.txt.{pid}.tmp")]);
    assert!(
        report_bytes(&d)
            .iter()
            .filter(|(f, _)| !f.ends_with(".tmp"))
            .eq(want.iter())
    );
}

/// Job files of a batch folder: every one whole JSON.
fn assert_job_files_whole(dir: &Path, when: &str) {
    let Ok(rd) = std::fs::read_dir(dir.join("jobs")) else {
        return;
    };
    for e in rd {
        let p = e.unwrap().path();
        let n = p.file_name().unwrap().to_string_lossy().into_owned();
        if n.ends_with(".tmp") {
            continue;
        }
        let b = std::fs::read(&p).unwrap();
        serde_json::from_slice::<serde_json::Value>(&b)
            .unwrap_or_else(|e| panic!("{when}: {n} is not whole JSON: {e}"));
    }
}

#[test]
fn a_batch_killed_at_several_points_resumes_to_the_uninterrupted_summary() {
    let base = temp_dir("hardening_kill_batch");
    let set = fixture("batch_set");
    let set = set.to_str().unwrap();
    let full = base.join("full");
    ok(run_in(
        &base,
        &["batch", set, "--out", full.to_str().unwrap(), "--quiet"],
    ));
    let summary = |d: &Path| {
        (
            std::fs::read(d.join("summary.json")).unwrap(),
            std::fs::read(d.join("summary.csv")).unwrap(),
        )
    };
    let want = summary(&full);
    let d = base.join("killed");
    let d_s = d.to_str().unwrap().to_string();
    for ms in [0u64, 10, 40, 100, 200, 300, 450, 700] {
        let mut child = Command::new(bin())
            .args(["batch", set, "--out", &d_s, "--jobs", "1", "--quiet"])
            .current_dir(&base)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(ms));
        child.kill().unwrap();
        child.wait().unwrap();
        assert_job_files_whole(&d, &format!("killed after {ms} ms"));
        if d.join("summary.json").exists() {
            assert_eq!(std::fs::read(d.join("summary.json")).unwrap(), want.0);
        }
    }
    // A killed writer's leftovers, planted for certain: a job's and the summary's.
    std::fs::create_dir_all(d.join("jobs")).unwrap();
    let pid = dead_pid();
    let job = tree(&full.join("jobs"))[0].clone();
    std::fs::write(d.join("jobs").join(format!(".{job}.{pid}.tmp")), "{\"job\"").unwrap();
    std::fs::write(d.join(format!(".summary.json.{pid}.tmp")), "{").unwrap();
    let o = ok(run_in(&base, &["batch", set, "--out", &d_s, "--jobs", "1"]));
    assert!(
        stderr(&o).contains("stale temporary files removed"),
        "{}",
        stderr(&o)
    );
    assert_eq!(temps(&d), Vec::<String>::new());
    assert_job_files_whole(&d, "resumed");
    assert!(summary(&d) == want);
    assert_eq!(tree(&d.join("jobs")), tree(&full.join("jobs")));
}

#[test]
fn merge_removes_stale_temp_files_and_says_so() {
    let base = temp_dir("hardening_merge_tmp");
    let set = fixture("batch_set");
    let d = base.join("b");
    let d_s = d.to_str().unwrap();
    for i in 0..2 {
        let spec = format!("{i}/2");
        ok(run_in(
            &base,
            &[
                "batch",
                set.to_str().unwrap(),
                "--out",
                d_s,
                "--shard",
                &spec,
                "--quiet",
            ],
        ));
    }
    let pid = dead_pid();
    let job = tree(&d.join("jobs"))[0].clone();
    std::fs::write(d.join("jobs").join(format!(".{job}.{pid}.tmp")), "x").unwrap();
    std::fs::write(
        d.join("shards")
            .join(format!(".shard-1-of-2.jsonl.{pid}.tmp")),
        "x",
    )
    .unwrap();
    let o = ok(run_in(&base, &["merge", d_s, "--quiet"]));
    assert_eq!(stderr(&o), "");
    let o = ok(run_in(&base, &["merge", d_s]));
    assert!(
        stderr(&o).contains("no temporary files left"),
        "{}",
        stderr(&o)
    );
    assert_eq!(temps(&d), Vec::<String>::new());
    std::fs::write(d.join("jobs").join(format!(".{job}.{pid}.tmp")), "x").unwrap();
    let o = ok(run_in(&base, &["merge", d_s]));
    assert!(
        stderr(&o).contains("1 stale temporary file removed, no temporary files left"),
        "{}",
        stderr(&o)
    );
}

/// Writes `text` to `dir/name` and checks it with the binary: exit 2 naming `needles`.
fn check_fails(dir: &Path, name: &str, text: &str, needles: &[&str]) {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    let o = run_in(dir, &["check", p.to_str().unwrap()]);
    assert_input_error(&o, needles);
    assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
}

fn flat(n: usize) -> String {
    format!("[{}]", vec!["1.0"; n].join(", "))
}

#[test]
fn inputs_past_the_resource_limits_exit_2_naming_the_key_and_the_limit() {
    let d = temp_dir("hardening_limits");
    let lqr = "[controller]\nkind = \"lqr\"\nq = 1.0\nr = 1.0\n";
    check_fails(
        &d,
        "states.toml",
        &format!(
            "[plant]\nkind = \"state_space\"\na = {}\nb = 1.0\n{lqr}",
            flat(1_000_000)
        ),
        &["plant.a", "1000000x1000000", "at most 512"],
    );
    check_fails(
        &d,
        "mass.toml",
        &format!(
            "[plant]\nkind = \"mechanical\"\nmass = {}\ninput = 1.0\n{lqr}",
            flat(100_000)
        ),
        &["plant.mass", "100000x100000", "at most 512"],
    );
    check_fails(
        &d,
        "trials.toml",
        &format!("{}[trials]\ncount = 1000000\n", tiny("\"t\"")),
        &["trials", "per candidate", "at most 134217728"],
    );
    let horizon = |h: &str, dt: &str| {
        tiny("\"h\"").replace("horizon = 0.5", &format!("horizon = {h}\ndt = {dt}"))
    };
    check_fails(
        &d,
        "horizon.toml",
        &horizon("1e9", "1e-9"),
        &["simulation.dt", "samples"],
    );
    // horizon / dt past usize::MAX: once counted as 0 samples and accepted.
    check_fails(
        &d,
        "overflow.toml",
        &horizon("1e30", "1e-10"),
        &["simulation.dt", "samples"],
    );
    let grid = format!(
        "[{}]",
        (0..10_000)
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let two = std::fs::read_to_string(fixture("two_parameters.toml")).unwrap();
    let two = two
        .replace(
            "grid = [0.0, 2.0, 4.0], bounds = [0.0, 8.0]",
            &format!("grid = {grid}, bounds = [0.0, 1e4]"),
        )
        .replace(
            "grid = [0.0, 0.5, 1.0], bounds = [0.0, 2.0]",
            &format!("grid = {grid}, bounds = [0.0, 1e4]"),
        );
    check_fails(
        &d,
        "grid.toml",
        &two,
        &[
            "study[0].parameters",
            "10000 x 10000 = 100000000 points",
            "at most 10000",
        ],
    );
    check_fails(
        &d,
        "nested.toml",
        &format!("name = {}{}\n", "[".repeat(100_000), "]".repeat(100_000)),
        &["nested.toml"],
    );
    // 400 x 400 batch variants: refused before any problem is expanded.
    let list = |f: &dyn Fn(usize) -> String| (1..=400).map(f).collect::<Vec<_>>().join(", ");
    let vary = format!(
        "[batch.vary]\n\"controller.r\" = [{}]\n\"seed\" = [{}]\n",
        list(&|i| format!("{}.0", i)),
        list(&|i| i.to_string())
    );
    std::fs::write(d.join("variants.toml"), format!("{}{vary}", tiny("\"v\""))).unwrap();
    let o = run_in(&d, &["batch", "variants.toml", "--out", "vout"]);
    assert_input_error(&o, &["batch.vary", "160000 variants, more than 100000"]);
    assert!(!d.join("vout/jobs").exists());
    check_fails(
        &d,
        "zero.toml",
        &tiny("\"z\"").replacen("\n[plant]", "\ncomponents = \"/dev/zero\"\n[plant]", 1),
        &["components", "larger than 64 MiB"],
    );
}

#[test]
fn corrupted_shard_files_exit_2() {
    let base = temp_dir("hardening_bad_shard");
    let set = fixture("batch_set");
    let d = base.join("b");
    let d_s = d.to_str().unwrap();
    for i in 0..2 {
        let spec = format!("{i}/2");
        ok(run_in(
            &base,
            &[
                "batch",
                set.to_str().unwrap(),
                "--out",
                d_s,
                "--shard",
                &spec,
                "--quiet",
            ],
        ));
    }
    let sh = d.join("shards/shard-1-of-2.jsonl");
    let good = std::fs::read(&sh).unwrap();
    let mut bad = good.clone();
    bad[40] = 0xff;
    std::fs::write(&sh, &bad).unwrap();
    assert_input_error(
        &run_in(&base, &["merge", d_s]),
        &["shard-1-of-2.jsonl", "not UTF-8"],
    );
    let text = String::from_utf8(good).unwrap();
    let head = text.lines().next().unwrap();
    let huge = head.replace("\"jobs\":7", "\"jobs\":18446744073709551615");
    assert_ne!(huge, head);
    std::fs::write(&sh, text.replacen(head, &huge, 1)).unwrap();
    let o = run_in(&base, &["merge", d_s]);
    assert_input_error(&o, &["shard-"]);
    std::fs::write(d.join("shards/shard-0-of-999999999999.jsonl"), "").unwrap();
    let o = run_in(&base, &["merge", d_s]);
    assert_input_error(&o, &["mixed"]);
    assert!(!d.join("summary.json").exists());
}

/// The shipped problems mutated a little, through `codesign check`: exit 0 or 2, never
/// another code, and one line on 2.
#[test]
fn mutated_problems_through_the_binary_exit_0_or_2() {
    let d = temp_dir("hardening_check");
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("problems"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let odd = ["nan", "-1", "1e400", "\"x\"", "[]"];
    let mut codes = [0usize; 2];
    for (k, f) in files.iter().enumerate() {
        let text = std::fs::read_to_string(f).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for j in 0..4 {
            let at = (k * 7 + j * 13) % lines.len();
            let mut l = lines.clone();
            let edited = match l[at].split_once('=') {
                Some((key, _)) => format!("{key}= {}", odd[(k + j) % odd.len()]),
                None => String::new(),
            };
            l[at] = &edited;
            let p = f.parent().unwrap().join(format!(".fuzz-{k}-{j}.toml"));
            let p = d.join(p.file_name().unwrap());
            std::fs::write(&p, l.join("\n")).unwrap();
            let o = run_in(&d, &["check", p.to_str().unwrap()]);
            match o.status.code() {
                Some(0) => codes[0] += 1,
                Some(2) => {
                    codes[1] += 1;
                    assert_input_error(&o, &[]);
                    assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
                }
                c => panic!("{}: exit {c:?}: {}", p.display(), stderr(&o)),
            }
        }
    }
    assert!(codes[1] > 0, "no mutation was an error: {codes:?}");
}
