//! End-to-end tests of `codesign fit`.

use crate::common::{assert_input_error, fixture, run, stdout, temp_dir};

fn json(args: &[&str]) -> serde_json::Value {
    let o = run(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "stderr: {}",
        crate::common::stderr(&o)
    );
    serde_json::from_str(&stdout(&o)).expect("valid JSON")
}

fn path(name: &str) -> String {
    fixture(name).display().to_string()
}

#[test]
fn real_free_swing_is_a_lightly_damped_spiral() {
    let f = path("fit_free_swing_01.csv");
    let v = json(&["fit", &f, "--q", "angle_deg", "--from", "0.356", "--json"]);
    assert_eq!(v["best"], "spiral");
    assert_eq!(v["stable"], true);
    assert_eq!(v["paper_argmin"], "spiral");
    let chi = v["params"]["spiral"]["chi"].as_f64().unwrap();
    let w = v["params"]["spiral"]["w"].as_f64().unwrap();
    assert!(chi < 0.0 && chi > -1.0, "chi {chi}");
    let half_period = std::f64::consts::PI / w;
    assert!(
        (0.29..=0.38).contains(&half_period),
        "half period {half_period}"
    );
    assert_eq!(v["input"]["qdot"]["source"], "savitzky_golay");
    assert_eq!(v["window"]["start_index"], 356);
    for fam in ["spiral", "centre", "star", "improper", "node", "saddle"] {
        assert!(v["costs"][fam].as_f64().unwrap() > 0.0, "{fam}");
    }
    // Human output: the table, the decision and the note on the velocity estimate.
    let o = run(&["fit", &f, "--q", "angle_deg", "--from", "0.356"]);
    assert_eq!(o.status.code(), Some(0));
    let s = stdout(&o);
    assert!(s.contains("Savitzky-Golay"), "{s}");
    assert!(s.contains("decision: spiral (stable), rule bic"), "{s}");
    for fam in ["spiral", "centre", "star", "improper", "node", "saddle"] {
        assert!(
            s.lines().any(|l| l.starts_with(fam)),
            "{fam} row missing: {s}"
        );
    }
    assert!(s.contains("linear model:"), "{s}");
}

#[test]
fn peak_velocity_window_and_json_keys() {
    let f = path("fit_free_swing_01.csv");
    let v = json(&[
        "fit",
        &f,
        "--q",
        "angle_deg",
        "--from-peak-velocity",
        "--json",
    ]);
    assert_eq!(v["best"], "spiral");
    // The peak speed comes on the first swing through the bottom, after the release at 0.356 s.
    let start = v["window"]["start_time"].as_f64().unwrap();
    assert!(start > 0.356 && start < 0.8, "{start}");
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    let mut sorted = keys.clone();
    sorted.sort();
    assert_eq!(keys, sorted, "keys are in a deterministic (sorted) order");
    for k in [
        "best",
        "stable",
        "rule",
        "paper_argmin",
        "costs",
        "params",
        "agree",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
}

#[test]
fn uneven_grid_with_velocity_column() {
    let v = json(&["fit", &path("fit_spiral_uneven.csv"), "--json"]);
    assert_eq!(v["best"], "spiral");
    assert_eq!(v["window"]["uniform"], false);
    assert_eq!(v["input"]["qdot"]["source"], "column");
    let p = &v["params"]["spiral"];
    for (k, want) in [("chi", -0.4), ("w", 3.0), ("a", 0.5), ("b", -0.2)] {
        let got = p[k].as_f64().unwrap();
        assert!((got - want).abs() < 1e-6, "{k}: {got} vs {want}");
    }
}

#[test]
fn named_columns_and_saddle() {
    let f = path("fit_saddle.csv");
    let v = json(&[
        "fit",
        &f,
        "--time",
        "time",
        "--q",
        "theta",
        "--qdot",
        "theta_dot",
        "--json",
    ]);
    assert_eq!(v["best"], "saddle");
    assert_eq!(v["stable"], false);
    let p = &v["params"]["saddle"];
    assert!(
        (p["l1"].as_f64().unwrap() + 2.0).abs() < 1e-6
            && (p["l2"].as_f64().unwrap() - 0.5).abs() < 1e-6
    );
    // The paper's rule, for comparison, is selectable.
    let v = json(&[
        "fit",
        &f,
        "--time",
        "time",
        "--q",
        "theta",
        "--qdot",
        "theta_dot",
        "--rule",
        "argmin",
        "--json",
    ]);
    assert_eq!(v["rule"], "argmin");
}

#[test]
fn missing_file() {
    let o = run(&["fit", "tests/fixtures/no_such_file.csv"]);
    assert_input_error(&o, &["no_such_file.csv", "cannot read"]);
}

#[test]
fn missing_column() {
    let o = run(&["fit", &path("fit_free_swing_01.csv")]);
    assert_input_error(&o, &["no column 'q'", "angle_deg"]);
    let o = run(&[
        "fit",
        &path("fit_free_swing_01.csv"),
        "--q",
        "angle_deg",
        "--qdot",
        "speed",
    ]);
    assert_input_error(&o, &["no column 'speed'"]);
    let o = run(&[
        "fit",
        &path("fit_free_swing_01.csv"),
        "--time",
        "time",
        "--q",
        "angle_deg",
    ]);
    assert_input_error(&o, &["no column 'time'"]);
}

#[test]
fn nan_and_inf_cells() {
    assert_input_error(
        &run(&["fit", &path("fit_nan.csv")]),
        &["line 12", "column 'q'", "not finite"],
    );
    assert_input_error(
        &run(&["fit", &path("fit_inf.csv")]),
        &["line 22", "column 'qdot'", "not finite"],
    );
    assert_input_error(
        &run(&["fit", &path("fit_bad_number.csv")]),
        &["line 17", "column 'q'", "not a number"],
    );
}

#[test]
fn time_not_increasing() {
    assert_input_error(
        &run(&["fit", &path("fit_time_not_increasing.csv")]),
        &["line 32", "column 't'", "does not increase"],
    );
}

#[test]
fn too_few_samples() {
    assert_input_error(
        &run(&["fit", &path("fit_too_few.csv")]),
        &["only 5 data rows", "column 'q'"],
    );
    // A window that leaves too few samples.
    let o = run(&["fit", &path("fit_spiral_uneven.csv"), "--from", "5.3"]);
    assert_input_error(&o, &["fit window has", "column 'q'"]);
    let o = run(&["fit", &path("fit_spiral_uneven.csv"), "--from", "100"]);
    assert_input_error(&o, &["--from 100", "outside column 't'"]);
}

#[test]
fn constant_signal() {
    assert_input_error(
        &run(&["fit", &path("fit_constant.csv")]),
        &["column 'q' is constant"],
    );
}

#[test]
fn ragged_row() {
    assert_input_error(
        &run(&["fit", &path("fit_ragged.csv")]),
        &["line 42", "2 fields", "header has 3"],
    );
}

#[test]
fn not_a_csv() {
    let d = temp_dir("fit_not_a_csv");
    let f = d.join("garbage.csv");
    let bytes: Vec<u8> = (0..512u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    std::fs::write(&f, bytes).unwrap();
    assert_input_error(
        &run(&["fit", f.to_str().unwrap()]),
        &["garbage.csv", "not a CSV"],
    );
    let g = d.join("prose.csv");
    std::fs::write(&g, "this is not a table\nat all\n").unwrap();
    assert_input_error(
        &run(&["fit", g.to_str().unwrap()]),
        &["line 2", "not a number"],
    );
}

#[test]
fn bad_arguments() {
    let f = path("fit_spiral_uneven.csv");
    assert_input_error(&run(&["fit", &f, "--rule", "vote"]), &["--rule", "vote"]);
    assert_input_error(&run(&["fit", &f, "--from", "NaN"]), &["--from"]);
}

#[test]
fn errors_are_one_line() {
    for name in [
        "fit_nan.csv",
        "fit_ragged.csv",
        "fit_constant.csv",
        "fit_too_few.csv",
    ] {
        let o = run(&["fit", &path(name)]);
        let err = crate::common::stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
    }
}
