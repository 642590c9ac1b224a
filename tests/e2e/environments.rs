//! `[[environment]]` through the binary: a linear plant in two environments gives J equal to
//! the mean of the same study run once per environment (the controller designed on the nominal
//! plant in every run), row by row and at the search's optimum; a constraint broken in one
//! environment only makes the candidate inadmissible; `--jobs 1` and 2 agree; bad environments
//! exit 2 naming `environment[i]...`.

use super::common::{assert_input_error, run, run_file_json, stdout, temp_dir};
use serde_json::Value;

/// The paper's linear cart-pole (LQR on the nominal A), the theta-row spring swept, no
/// settling term (J is then the exact quadratic cost), and `envs` appended.
fn paper(envs: &str, search: &str) -> String {
    format!(
        r#"name = "env-paper"
seed = 1

[plant]
kind = "state_space"
a = [[0.0, 1.0, 0.0, 0.0],
     [0.0, -0.1739, 2.1326, -0.2899],
     [0.0, 0.0, 0.0, 1.0],
     [0.0, -0.3106, 21.3261, -0.5176]]
b = [[0.0], [0.5797], [0.0], [1.0352]]
states = ["x", "x_dot", "theta", "theta_dot"]
dofs = {{ cart = ["x", "x_dot"], pendulum = ["theta", "theta_dot"] }}
angular = ["pendulum"]

[controller]
kind = "lqr"
q = [1.0, 1.0, 1.0, 1.0]
r = [[0.1]]

[simulation]
horizon = 20.0
dt = 0.01

[[disturbance]]
name = "theta0"
initial = {{ theta = 0.2 }}

[[disturbance]]
name = "push"
initial = {{ x_dot = 0.3 }}

[cost]
state_weight = [1.0, 1.0, 1.0, 1.0]
input_weight = 1.0
settle_weight = 0.0
horizon = "infinite"

[[study]]
dof = "pendulum"
adaptation = {{ kind = "matrix", m = [[0.0, 0.0, 0.0, 0.0],
                                     [0.0, 0.0, 0.0, 0.0],
                                     [0.0, 0.0, 0.0, 0.0],
                                     [0.0, 0.0, -1.0, 0.0]] }}
parameter = {{ name = "k", grid = [0.0, 3.0, 6.0, 9.0, 12.0, 15.0], bounds = [0.0, 30.0] }}
{search}

{envs}
"#
    )
}

const NOMINAL: &str = "[[environment]]\nname = \"nominal\"\n";
const STIFF: &str = "[[environment]]\nname = \"stiff\"\nset = { \"plant.a[3]\" = [0.0, -0.3106, 23.0, -0.5176], \"disturbance[1].initial.x_dot\" = 0.2 }\n";

/// `text` run as a problem file (`--json --no-write --quiet EXTRA...`), without its `timing`.
fn run_json(name: &str, text: &str, extra: &[&str]) -> Value {
    let f = temp_dir(name).join("p.toml");
    std::fs::write(&f, text).unwrap();
    let mut v = run_file_json(&f, extra);
    v.as_object_mut().unwrap().remove("timing");
    v
}

fn j(v: &Value) -> f64 {
    v["J"].as_f64().expect("a J")
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-300)
}

#[test]
fn two_environments_give_the_mean_of_each_run_alone_row_by_row() {
    let grid = "search = { method = \"grid\" }";
    let both = run_json(
        "env_both",
        &paper(&format!("{NOMINAL}\n{STIFF}"), grid),
        &[],
    );
    let a = run_json("env_a", &paper(NOMINAL, grid), &[]);
    let b = run_json("env_b", &paper(STIFF, grid), &[]);
    let (sb, sa, sbb) = (&both["studies"][0], &a["studies"][0], &b["studies"][0]);
    // the baseline and every row: J is the mean of the single-environment runs, and each
    // environment's J is that run's
    let rows = |s: &Value| {
        let mut r = vec![s["baseline"].clone()];
        r.extend(s["sweep"].as_array().unwrap().iter().cloned());
        r
    };
    let (rb, ra, rs) = (rows(sb), rows(sa), rows(sbb));
    let mut checked = 0;
    for ((x, y), z) in rb.iter().zip(&ra).zip(&rs) {
        let envs = x["environments"].as_array().unwrap();
        assert_eq!(envs.len(), 2);
        assert_eq!(envs[0]["name"], "nominal");
        assert_eq!(envs[1]["name"], "stiff");
        match (x["J"].as_f64(), y["J"].as_f64(), z["J"].as_f64()) {
            (Some(m), Some(p), Some(q)) => {
                assert!(close(m, 0.5 * (p + q), 1e-12), "{m} vs mean of {p}, {q}");
                assert!(close(j(&envs[0]), p, 1e-12) && close(j(&envs[1]), q, 1e-12));
                checked += 1;
            }
            (None, p, q) => assert!(p.is_none() || q.is_none(), "J null only when a run fails"),
            other => panic!("J given with a failed environment: {other:?}"),
        }
    }
    assert!(checked >= 5, "{checked} rows compared");
    // the stiff environment does not redesign the controller: its single run differs from the
    // same plant with its own LQR
    let own = run_json(
        "env_own",
        &paper("", grid)
            .replace("21.3261, -0.5176]]", "23.0, -0.5176]]")
            .replace("x_dot = 0.3", "x_dot = 0.2"),
        &[],
    );
    let j_own = j(&own["studies"][0]["baseline"]);
    assert!(!close(j_own, j(&rs[0]), 1e-6), "{j_own} vs {}", j(&rs[0]));
    // a constraint broken in one environment only: the row is inadmissible
    let split = rb[1..].iter().find(|r| {
        let e = r["environments"].as_array().unwrap();
        e[0]["admissible"] != e[1]["admissible"]
    });
    let row = split.expect("a grid value admissible in one environment only");
    assert_eq!(row["admissible"], false, "{row}");
    assert!(row["violation"].is_string(), "{row}");
}

#[test]
fn the_optimum_reports_each_environment_and_threads_do_not_matter() {
    let search = "search = { max_evals = 20 }";
    let text = paper(&format!("{NOMINAL}\n{STIFF}"), search);
    let one = run_json("env_j1", &text, &["--jobs", "1"]);
    let two = run_json("env_j2", &text, &["--jobs", "2"]);
    assert_eq!(one, two, "--jobs 1 and 2 differ");
    let s = &one["studies"][0];
    let o = &s["optimum"];
    let envs = o["environments"]
        .as_array()
        .expect("per-environment J at the optimum");
    assert!(close(j(o), 0.5 * (j(&envs[0]) + j(&envs[1])), 1e-12), "{o}");
    assert!(envs.iter().all(|e| e["admissible"] == true), "{o}");
    // the optimum's J in each environment is a fresh single-environment run's at that value
    let k = o["values"][0].as_f64().unwrap();
    let fixed = format!(
        "parameter = {{ name = \"k\", grid = [{k:?}], bounds = [0.0, 30.0] }}\nsearch = {{ method = \"grid\" }}"
    );
    let alone = run_json(
        "env_at_opt",
        &paper(STIFF, "").replace(
            "parameter = { name = \"k\", grid = [0.0, 3.0, 6.0, 9.0, 12.0, 15.0], bounds = [0.0, 30.0] }",
            &fixed,
        ),
        &[],
    );
    let row = &alone["studies"][0]["sweep"][0];
    assert!(close(j(row), j(&envs[1]), 1e-12), "{row} vs {}", envs[1]);
    // search points carry the environments too
    let pts = s["search_points"].as_array().unwrap();
    assert!(
        pts.iter()
            .any(|p| p["environments"].as_array().is_some_and(|e| e.len() == 2))
    );
}

#[test]
fn a_problem_without_environments_reports_no_environment_key() {
    let v = run_json(
        "env_none",
        &paper("", "search = { method = \"grid\" }"),
        &[],
    );
    let text = v.to_string();
    assert!(!text.contains("\"environments\""), "{text}");
    assert!(!text.contains("\"environment\""), "{text}");
}

/// Runs `text` writing its report folder; returns (report.md, sweep.csv, trials.csv, stdout,
/// result.json).
fn run_report(name: &str, text: &str) -> (String, String, String, String, Value) {
    let dir = temp_dir(name);
    let f = dir.join("p.toml");
    std::fs::write(&f, text).unwrap();
    let out = dir.join("out");
    let o = run(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", super::common::stderr(&o));
    let read = |n: &str| std::fs::read_to_string(out.join(n)).unwrap();
    let json = serde_json::from_str(&read("result.json")).unwrap();
    (
        read("report.md"),
        read("sweep.csv"),
        read("trials.csv"),
        stdout(&o),
        json,
    )
}

/// The cells of a CSV line without quoted commas.
fn cells(line: &str) -> Vec<&str> {
    line.split(',').collect()
}

#[test]
fn the_report_and_csvs_give_each_environments_j_and_without_environments_nothing_changes() {
    let text = paper(
        &format!("{NOMINAL}\n{STIFF}"),
        "search = { method = \"grid\" }",
    );
    let (md, sweep, trials, out, v) = run_report("env_report", &text);
    let s = &v["studies"][0];
    let (base, opt) = (
        &s["baseline"]["environments"],
        &s["optimum"]["environments"],
    );
    // report.md: the Environments table, J of the baseline and the optimum per environment
    let sec = md
        .split("### Environments")
        .nth(1)
        .expect("an Environments section");
    for (i, name) in ["nominal", "stiff"].iter().enumerate() {
        let (b, o) = (j(&base[i]), j(&opt[i]));
        let line = sec
            .lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap_or_else(|| panic!("no row for {name}: {sec}"));
        let c: Vec<&str> = line.split('|').map(str::trim).collect();
        let num = |x: &str| x.parse::<f64>().unwrap();
        assert!(
            close(num(c[2]), b, 1e-3) && close(num(c[3]), o, 1e-3),
            "{line}"
        );
        let change = format!("{:+.1} %", 100.0 * (o - b) / b);
        assert_eq!(c[4], change, "{line}");
        assert_eq!(c[5], "yes", "{line}");
        // the terminal summary's line
        assert!(out.contains(&format!("    {name}: ")), "{out}");
    }
    // the sweep table ends in a J column per environment
    assert!(
        md.contains("| J theta0 | J push | J nominal | J stiff |"),
        "{md}"
    );
    // sweep.csv: J <environment> columns after the disturbance's, each row's environments' J
    let mut lines = sweep.lines();
    let header = cells(lines.next().unwrap());
    assert_eq!(&header[header.len() - 2..], ["J nominal", "J stiff"]);
    let rows = s["sweep"].as_array().unwrap();
    let body: Vec<Vec<&str>> = lines.map(cells).collect();
    assert_eq!(body.len(), 2 * rows.len(), "a line per row and disturbance");
    for (r, pair) in rows.iter().zip(body.chunks(2)) {
        for line in pair {
            let n = line.len();
            for (k, e) in r["environments"].as_array().unwrap().iter().enumerate() {
                let cell: f64 = line[n - 2 + k].parse().unwrap();
                assert_eq!(cell, j(e), "{line:?}");
            }
        }
    }
    // trials.csv: an environment column; every trial of each point runs in both
    let mut lines = trials.lines();
    assert!(lines.next().unwrap().ends_with(",failed_at,environment"));
    let envs: Vec<&str> = lines.filter_map(|l| l.rsplit(',').next()).collect();
    let count = |e: &str| envs.iter().filter(|x| **x == e).count();
    assert!(
        count("nominal") > 0 && count("nominal") == count("stiff"),
        "{trials}"
    );
    // without environments: no section, no extra columns
    let (md, sweep, trials, out, _) = run_report(
        "env_report_none",
        &paper("", "search = { method = \"grid\" }"),
    );
    assert!(!md.contains("### Environments") && !out.contains("environments ("));
    assert_eq!(
        sweep.lines().next().unwrap(),
        codesign::report::csv::SWEEP_HEADER
    );
    assert_eq!(
        trials.lines().next().unwrap(),
        codesign::report::csv::TRIALS_HEADER
    );
}

fn check_error(name: &str, envs: &str, needles: &[&str]) {
    let dir = temp_dir(name);
    let f = dir.join("p.toml");
    std::fs::write(&f, paper(envs, "")).unwrap();
    assert_input_error(&run(&["check", f.to_str().unwrap()]), needles);
    assert_input_error(&run(&["run", f.to_str().unwrap(), "--no-write"]), needles);
}

#[test]
fn bad_environments_exit_2_naming_the_key() {
    check_error(
        "env_unknown_key",
        "[[environment]]\nname = \"x\"\nset = { \"plant.aa\" = 1.0 }\n",
        &["environment[0].set.\"plant.aa\"", "aa"],
    );
    check_error(
        "env_wrong_type",
        "[[environment]]\nname = \"x\"\nset = { \"plant.a[3]\" = \"heavy\" }\n",
        &["environment[0].set.\"plant.a[3]\""],
    );
    check_error(
        "env_no_element",
        "[[environment]]\nname = \"x\"\nset = { \"disturbance[5].initial.theta\" = 0.1 }\n",
        &[
            "environment[0].set.\"disturbance[5].initial.theta\"",
            "2 element(s)",
        ],
    );
    check_error(
        "env_duplicate",
        "[[environment]]\nname = \"x\"\n\n[[environment]]\nname = \"x\"\n",
        &["environment[1].name", "already the name of environment[0]"],
    );
    check_error(
        "env_controller",
        "[[environment]]\nname = \"x\"\nset = { \"controller.r\" = [[1.0]] }\n",
        &["environment[0].set.\"controller.r\"", "nominal"],
    );
    check_error(
        "env_bad_path",
        "[[environment]]\nname = \"x\"\nset = { \"plant..a\" = 1.0 }\n",
        &["environment[0].set.\"plant..a\""],
    );
    check_error(
        "env_unknown_field",
        "[[environment]]\nname = \"x\"\nmass = 3.0\n",
        &["mass"],
    );
}

#[test]
fn a_cart_pole_environment_out_of_range_and_a_payload_on_an_unknown_link_exit_2() {
    let dir = temp_dir("env_cart_pole");
    let problems = super::common::root().join("problems");
    let abs = |rel: &str| problems.join(rel).display().to_string();
    let base = std::fs::read_to_string(problems.join("user-laws-cart-pole.toml"))
        .unwrap()
        .replace(
            "\"libraries/pivot-laws.toml\"",
            &format!("{:?}", abs("libraries/pivot-laws.toml")),
        );
    let f = dir.join("p.toml");
    std::fs::write(
        &f,
        format!(
            "{base}\n[[environment]]\nname = \"heavy\"\nset = {{ \"plant.pole_mass\" = -1.0 }}\n"
        ),
    )
    .unwrap();
    assert_input_error(
        &run(&["check", f.to_str().unwrap()]),
        &["environment[0].set.\"plant.pole_mass\"", "\"heavy\""],
    );
    let text = std::fs::read_to_string(problems.join("ur5-shoulder-spring.toml"))
        .unwrap()
        .replace(
            "\"robots/ur5/ur5_robot.urdf\"",
            &format!("{:?}", abs("robots/ur5/ur5_robot.urdf")),
        )
        .replace(
            "\"libraries/ur5-balancers.toml\"",
            &format!("{:?}", abs("libraries/ur5-balancers.toml")),
        );
    let g = dir.join("ur5.toml");
    std::fs::write(
        &g,
        format!(
            "{text}\n[[environment]]\nname = \"gripper\"\nset = {{ \"plant.payload\" = {{ link = \"gripper\", mass = 1.0 }} }}\n"
        ),
    )
    .unwrap();
    assert_input_error(
        &run(&["check", g.to_str().unwrap()]),
        &[
            "environment[0].set.\"plant.payload\"",
            "\"gripper\"",
            "tool0",
        ],
    );
}
