//! The files a problem reads: batch job hashes and `--cache` keys cover their bytes (a
//! recording, a URDF, a component library, its table), so that editing one re-runs exactly the
//! work that read it; an unusable `--cache` folder; names too long for a file name.

use std::path::{Path, PathBuf};

use crate::common::*;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(args: &[&str]) -> std::process::Output {
    let o = run(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{args:?}\nstdout: {}\nstderr: {}",
        stdout(&o),
        stderr(&o)
    );
    o
}

fn copy(from: &str, to: &Path) {
    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
    std::fs::copy(root().join(from), to).unwrap();
}

/// A URDF pendulum under LQR with a torsional spring study: reads only the URDF.
const URDF_PROBLEM: &str = r#"name = "urdf-pendulum"
seed = 2

[plant]
kind = "urdf"
file = "pendulum.urdf"

[controller]
kind = "lqr"
q = [10.0, 1.0]
r = [[1.0]]

[simulation]
horizon = 3.0
dt = 0.01

[[disturbance]]
name = "offset"
initial = { pivot = 0.1 }

[cost]
state_weight = [1.0, 0.1]
input_weight = 1.0
settle_weight = 0.0

[[study]]
dof = "pivot"
component = "torsional_spring"
parameter = { name = "k", grid = [0.0, 1.0, 2.0], bounds = [0.0, 5.0] }
"#;

/// Four problems in a scratch folder, each reading its own files: two recorded rigs (each its
/// own copy of the real recording), one with a user library and its table, one from a URDF.
fn setup(test: &str) -> PathBuf {
    let d = temp_dir(test);
    let rig = std::fs::read_to_string(root().join("problems/pendulum-rig-recorded.toml")).unwrap();
    assert!(rig.contains("files = [\"data/free_swing_01.csv\"]"));
    for x in ["a", "b"] {
        let text = rig
            .replace("data/free_swing_01.csv", &format!("data/{x}.csv"))
            .replace(
                "name = \"pendulum-rig-recorded\"",
                &format!("name = \"rig-{x}\""),
            );
        std::fs::write(d.join(format!("rig_{x}.toml")), text).unwrap();
        copy(
            "problems/data/free_swing_01.csv",
            &d.join(format!("data/{x}.csv")),
        );
    }
    let table = rig
        .replace(
            "seed = 5\n",
            "seed = 5\ncomponents = \"laws/library.toml\"\n",
        )
        .replace("name = \"pendulum-rig-recorded\"", "name = \"rig-table\"")
        .replace("component = \"rotary_damper\"", "component = \"spring_table\"")
        .replace(
            "parameter = { name = \"c\", grid = [0.0, 0.001, 0.002, 0.005, 0.01], bounds = [0.0, 0.05] }",
            "parameter = { name = \"scale\", grid = [0.0, 0.5, 1.0], bounds = [0.0, 2.0] }",
        );
    let table: String = table
        .lines()
        .filter(|l| !l.starts_with("baseline"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(table.contains("spring_table") && !table.contains("baseline = {"));
    std::fs::write(d.join("rig_table.toml"), table).unwrap();
    copy(
        "tests/fixtures/user_laws/library.toml",
        &d.join("laws/library.toml"),
    );
    copy(
        "tests/fixtures/user_laws/unit_spring_401.csv",
        &d.join("laws/unit_spring_401.csv"),
    );
    std::fs::write(d.join("urdf.toml"), URDF_PROBLEM).unwrap();
    copy(
        "tests/fixtures/urdf/pendulum.urdf",
        &d.join("pendulum.urdf"),
    );
    d
}

/// `codesign batch` of the folder's problems into `d/out`: (run, already done).
fn batch(d: &Path) -> (usize, usize) {
    let out = d.join("out");
    let mut args = vec!["batch".to_string()];
    for f in ["rig_a.toml", "rig_b.toml", "rig_table.toml", "urdf.toml"] {
        args.push(d.join(f).display().to_string());
    }
    args.extend(["--out".into(), out.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let err = stderr(&ok(&args));
    let line = err
        .lines()
        .find(|l| l.contains("already done"))
        .unwrap_or_else(|| panic!("{err}"));
    let inner = line.split('(').nth(1).unwrap();
    let n: Vec<usize> = inner
        .split(|c: char| !c.is_ascii_digit())
        .filter(|w| !w.is_empty())
        .map(|w| w.parse().unwrap())
        .collect();
    (n[0], n[1])
}

/// The batch's result of the job named `name` (its `result` object).
fn job_result(d: &Path, name: &str) -> serde_json::Value {
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("out/summary.json")).unwrap()).unwrap();
    v["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == name)
        .unwrap_or_else(|| panic!("no job {name}"))["result"]
        .clone()
}

/// `codesign run --json` of a problem, without its timing.
fn fresh(path: &Path) -> serde_json::Value {
    let o = ok(&["run", s(path), "--json", "--no-write", "--quiet"]);
    let mut v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    v.as_object_mut().unwrap().remove("timing");
    v
}

/// A fresh run of `path` with the seed its batch job `id` runs with (the global search's Sobol
/// sample is scrambled with the problem's seed, so a job equals a run of its file at its seed).
fn fresh_as_job(path: &Path, id: usize) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("seed = "))
        .expect("a seed line");
    let seed: u64 = line["seed = ".len()..].trim().parse().unwrap();
    let job_seed = codesign::batch::expand::mix_seed(seed, id);
    let copy = path.with_file_name("job_copy.toml");
    std::fs::write(&copy, text.replace(line, &format!("seed = {job_seed}"))).unwrap();
    let v = fresh(&copy);
    std::fs::remove_file(&copy).unwrap();
    v
}

fn recorded_w(result: &serde_json::Value) -> f64 {
    let r = &result["studies"][0]["recorded_baseline"];
    assert_eq!(r["class"], "spiral", "{r}");
    r["params"]["w"]
        .as_f64()
        .unwrap_or_else(|| panic!("no recorded w in {r}"))
}

/// Keeps the header and the first `fraction` of the data rows of a CSV file.
fn cut(path: &Path, fraction: f64) {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let keep = 1 + ((lines.len() - 1) as f64 * fraction) as usize;
    std::fs::write(path, lines[..keep].join("\n") + "\n").unwrap();
}

#[test]
fn editing_a_file_a_problem_reads_reruns_exactly_the_jobs_that_read_it() {
    let d = setup("inputs_batch");
    assert_eq!(batch(&d), (4, 0));
    assert_eq!(batch(&d), (0, 4));
    let before = job_result(&d, "rig-a");
    // the recording cut to 60 % of its rows: only rig-a runs again, and gives a fresh run's result
    cut(&d.join("data/a.csv"), 0.6);
    assert_eq!(batch(&d), (1, 3));
    let after = job_result(&d, "rig-a");
    assert_eq!(after, fresh_as_job(&d.join("rig_a.toml"), 0));
    let (w0, w1) = (recorded_w(&before), recorded_w(&after));
    assert!(
        (w0 - w1).abs() > 1e-3,
        "the recorded fit did not change: {w0} vs {w1}"
    );
    assert_eq!(
        job_result(&d, "rig-b"),
        fresh_as_job(&d.join("rig_b.toml"), 1)
    );
    // the component table: only rig-table runs again
    let t = d.join("laws/unit_spring_401.csv");
    let text = std::fs::read_to_string(&t).unwrap();
    std::fs::write(&t, format!("# re-measured\n{text}")).unwrap();
    assert_eq!(batch(&d), (1, 3));
    // the library file
    let l = d.join("laws/library.toml");
    let text = std::fs::read_to_string(&l).unwrap();
    std::fs::write(&l, format!("{text}\n# edited\n")).unwrap();
    assert_eq!(batch(&d), (1, 3));
    assert_eq!(
        job_result(&d, "rig-table"),
        fresh_as_job(&d.join("rig_table.toml"), 2)
    );
    // the URDF: only urdf-pendulum
    let u = d.join("pendulum.urdf");
    let text = std::fs::read_to_string(&u).unwrap();
    std::fs::write(&u, text.replace("damping=\"0.1\"", "damping=\"0.2\"")).unwrap();
    assert_eq!(batch(&d), (1, 3));
    assert_eq!(
        job_result(&d, "urdf-pendulum"),
        fresh_as_job(&d.join("urdf.toml"), 3)
    );
    assert_eq!(batch(&d), (0, 4));
}

fn timing(v: &serde_json::Value, key: &str) -> f64 {
    v["timing"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("no timing.{key}"))
}

#[test]
fn cache_keys_cover_the_files_read() {
    let d = setup("inputs_cache");
    let cache = d.join("cache");
    let go = || -> serde_json::Value {
        let o = ok(&[
            "run",
            s(&d.join("rig_a.toml")),
            "--json",
            "--no-write",
            "--quiet",
            "--cache",
            s(&cache),
        ]);
        serde_json::from_str(&stdout(&o)).unwrap()
    };
    let first = go();
    assert!(timing(&first, "trials_simulated") > 0.0);
    assert_eq!(timing(&first, "cache_write_failures"), 0.0);
    let second = go();
    assert_eq!(timing(&second, "trials_simulated"), 0.0);
    assert!(timing(&second, "trials_reused") > 0.0);
    // the recording changed: nothing is re-used from the folder (only what the run itself
    // asks for twice, as in the first run)
    cut(&d.join("data/a.csv"), 0.6);
    let third = go();
    for key in ["trials_simulated", "trials_reused"] {
        assert_eq!(timing(&third, key), timing(&first, key), "{key}");
    }
    // records that cannot be written (a folder in the way of each): counted and warned about,
    // and the run's results are the same
    let mut records = 0;
    for e in std::fs::read_dir(&cache).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "sim") {
            std::fs::remove_file(&p).unwrap();
            std::fs::create_dir(&p).unwrap();
            std::fs::write(p.join("keep"), "x").unwrap();
            records += 1;
        }
    }
    assert!(records > 0);
    let o = ok(&[
        "run",
        s(&d.join("rig_a.toml")),
        "--json",
        "--no-write",
        "--quiet",
        "--cache",
        s(&cache),
    ]);
    let fourth: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!(timing(&fourth, "cache_write_failures") >= 1.0);
    let err = stderr(&o);
    assert!(
        err.contains("warning: --cache:") && err.contains("could not be written"),
        "{err}"
    );
    assert_eq!(fourth["studies"], third["studies"]);
}

#[test]
fn an_unusable_cache_folder_exits_2_naming_cache_before_any_work() {
    let d = temp_dir("inputs_cache_bad");
    let out = d.join("out");
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    for bad in [
        PathBuf::from("/proc/self/no/such"),
        file.clone(),
        file.join("sub"),
    ] {
        let o = run(&[
            "run",
            "problems/starter.toml",
            "--out",
            s(&out),
            "--cache",
            s(&bad),
        ]);
        assert_input_error(&o, &["--cache", s(&bad), "cannot keep simulations there"]);
        assert!(!out.exists(), "work was done before the check");
    }
}

#[test]
fn a_300_character_dof_name_runs_and_writes_its_report() {
    let d = temp_dir("inputs_long_name");
    let long = "s".repeat(300);
    let text = std::fs::read_to_string(root().join("problems/starter.toml"))
        .unwrap()
        .replace("slider", &long);
    let p = d.join("long.toml");
    std::fs::write(&p, text).unwrap();
    let out = d.join("out");
    ok(&["run", s(&p), "--out", s(&out), "--quiet"]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains(&long), "the report names the DoF in full");
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let svgs: Vec<&String> = names.iter().filter(|n| n.ends_with(".svg")).collect();
    assert!(svgs.len() >= 3, "{names:?}");
    for n in &names {
        assert!(n.len() <= 160, "{n}");
        assert!(
            n.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)),
            "{n}"
        );
        // every figure the report links is there
    }
    for svg in svgs {
        assert!(md.contains(&format!("({svg})")), "{svg} not linked");
    }
}

/// The shipped user-laws problem with its measured table saved as a spreadsheet in a
/// decimal-comma locale writes it (a BOM, `;` separators, decimal commas, CRLF, the units in
/// the header): the same law, so the same results.
#[test]
fn a_spreadsheet_saved_table_gives_the_shipped_user_laws_results() {
    let d = temp_dir("inputs_table_export");
    copy("problems/user-laws-cart-pole.toml", &d.join("problem.toml"));
    copy(
        "problems/libraries/pivot-laws.toml",
        &d.join("libraries/pivot-laws.toml"),
    );
    let plain =
        std::fs::read_to_string(root().join("problems/libraries/pivot_spring_bench.csv")).unwrap();
    let mut export = String::from("\u{feff}");
    let mut rows = 0;
    for line in plain.lines() {
        let out = if line.starts_with('#') {
            line.to_string()
        } else if line == "q,force" {
            "q [rad];force [N m]".to_string()
        } else {
            rows += 1;
            line.replace(',', ";").replace('.', ",")
        };
        export.push_str(&out);
        export.push_str("\r\n");
    }
    assert!(rows > 50 && export.contains("-0,60;0,8784\r\n"), "{export}");
    std::fs::write(d.join("libraries/pivot_spring_bench.csv"), &export).unwrap();
    let mut got = fresh(&d.join("problem.toml"));
    let mut want = fresh(&root().join("problems/user-laws-cart-pole.toml"));
    let table_study = &want["studies"][1];
    assert_eq!(table_study["component"], "measured_spring_pack");
    assert!(table_study["optimum"]["value"].as_f64().unwrap() > 0.0);
    // the results are equal, number for number (only the problem's path differs, nowhere here)
    got.as_object_mut().unwrap().remove("problem");
    want.as_object_mut().unwrap().remove("problem");
    assert_eq!(got, want);
}
