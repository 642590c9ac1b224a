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
    let d = temp_dir("fit_missing_column");
    let f = d.join("three.csv");
    let mut text = String::from("t,angle,angleD,position\n");
    for i in 0..40 {
        let t = 0.01 * i as f64;
        text.push_str(&format!(
            "{t},{},{},0\n",
            (5.0 * t).cos(),
            -5.0 * (5.0 * t).sin()
        ));
    }
    std::fs::write(&f, text).unwrap();
    let o = run(&["fit", f.to_str().unwrap()]);
    assert_input_error(
        &o,
        &[
            "no column 'q'",
            "several numeric columns besides the time 't': angle, angleD, position",
            "--q",
        ],
    );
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
        &["prose.csv", "no rows of numbers", "this is not a table"],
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

fn rec(name: &str) -> String {
    path(&format!("recordings/{name}"))
}

fn spiral(v: &serde_json::Value, k: &str) -> f64 {
    v["params"]["spiral"][k].as_f64().unwrap()
}

/// The real free-swing recording converted by independent tools (scipy, rosbags,
/// mcap-ros2-support; see tests/fixtures/recordings/README.md) gives the same class and w.
#[test]
fn same_recording_in_every_format() {
    let csv = path("fit_free_swing_01.csv");
    let reference = json(&["fit", &csv, "--q", "angle_deg", "--from", "0.356", "--json"]);
    let w0 = spiral(&reference, "w");
    assert_eq!(
        reference["input"]["preparation"]["degrees"],
        "name 'angle_deg'"
    );
    let cases: [(&str, &[&str], &str); 7] = [
        ("free_swing_01.mat", &["--q", "angle_deg"], "mat"),
        ("free_swing_01_rows.mat", &["--q", "angle_deg"], "mat"),
        (
            "free_swing_01.mat",
            &["--time", "data:1", "--q", "data:2", "--degrees"],
            "mat",
        ),
        ("free_swing_01_semicolon.csv", &["--q", "angle_deg"], "text"),
        ("free_swing_01_datastudio.txt", &["--q", "2"], "text"),
        ("free_swing_01_bag", &["--joint", "pendulum"], "ros2_bag"),
        ("free_swing_01.mcap", &[], "mcap"),
    ];
    for (file, extra, format) in cases {
        let f = rec(file);
        let mut args = vec!["fit", f.as_str(), "--from", "0.356", "--json"];
        args.extend_from_slice(extra);
        let v = json(&args);
        assert_eq!(v["best"], reference["best"], "{file}");
        assert_eq!(v["input"]["format"], format, "{file}");
        let w = spiral(&v, "w");
        assert!((w / w0 - 1.0).abs() < 0.01, "{file}: w {w} vs {w0}");
        assert_eq!(v["window"]["start_index"], 356, "{file}");
    }
}

#[test]
fn datastudio_export_loads_without_editing() {
    let f = rec("datastudio_voltage.txt");
    for sel in [
        ["--time", "1", "--q", "2"],
        ["--time", "Time", "--q", "Voltage ( V )"],
    ] {
        let mut args = vec!["fit", f.as_str(), "--json"];
        args.extend_from_slice(&sel);
        let v = json(&args);
        assert_eq!(v["best"], "spiral");
        assert!((spiral(&v, "w") / 3.9 - 1.0).abs() < 0.01);
        assert!((spiral(&v, "chi") + 0.05).abs() < 0.005);
        let notes = v["input"]["notes"].to_string();
        assert!(
            notes.contains("tab-separated") && notes.contains("line 1"),
            "{notes}"
        );
    }
    // The human report says what was skipped.
    let s = stdout(&run(&["fit", &f, "--time", "1", "--q", "2"]));
    assert!(s.contains("title/preamble line skipped (line 1)"), "{s}");
}

#[test]
fn logger_with_comments_repeated_rows_and_wrapped_angle() {
    let f = rec("cartpole_logger.csv");
    let v = json(&[
        "fit",
        &f,
        "--q",
        "angle",
        "--qdot",
        "angleD",
        "--unwrap",
        "--equilibrium",
        "auto",
        "--json",
    ]);
    assert_eq!(v["best"], "spiral");
    assert!((spiral(&v, "w") / 6.0 - 1.0).abs() < 0.01);
    assert!((spiral(&v, "chi") / -0.25 - 1.0).abs() < 0.05);
    let p = &v["input"]["preparation"];
    assert_eq!(p["repeated_merged"], 60);
    assert_eq!(p["uneven"], true);
    assert!(p["unwrapped"].as_u64().unwrap() > 0);
    let e = p["equilibrium"]["value"].as_f64().unwrap();
    assert!((e.abs() - std::f64::consts::PI).abs() < 0.05, "{e}");
    assert!(v["input"]["notes"].to_string().contains("42 comment lines"));
    // A given equilibrium on either branch of the wrap gives the same fit.
    let v2 = json(&[
        "fit",
        &f,
        "--q",
        "angle",
        "--qdot",
        "angleD",
        "--unwrap",
        "--equilibrium",
        "3.14159265",
        "--json",
    ]);
    assert!((spiral(&v2, "w") / 6.0 - 1.0).abs() < 0.01);
    // Without --unwrap the file still loads (the wraps make it a poor fit).
    assert_eq!(
        run(&["fit", &f, "--q", "angle", "--qdot", "angleD"])
            .status
            .code(),
        Some(0)
    );
}

#[test]
fn several_files_and_their_average() {
    let a = path("fit_free_swing_01.csv");
    let b = rec("free_swing_01_semicolon.csv");
    let v = json(&["fit", &a, &b, "--q", "angle_deg", "--json"]);
    let files = v["files"].as_array().unwrap();
    assert_eq!(files.len(), 2);
    assert_eq!(files[1]["input"]["file"], b);
    assert!(v.get("average").is_none());
    let v = json(&[
        "fit",
        &a,
        &b,
        "--q",
        "angle_deg",
        "--from-peak-velocity",
        "--average",
        "--json",
    ]);
    let m = &v["average"];
    assert_eq!(m["best"], "spiral");
    assert_eq!(m["input"]["trials"], 2);
    assert_eq!(m["input"]["alignment"], "from_peak_velocity");
    let w = spiral(m, "w");
    let w1 = spiral(&v["files"][0], "w");
    assert!((w / w1 - 1.0).abs() < 0.01, "{w} vs {w1}");
    let s = stdout(&run(&["fit", &a, &b, "--q", "angle_deg", "--average"]));
    assert!(s.contains("== average of 2 trials"), "{s}");
    assert_input_error(
        &run(&["fit", &a, "--q", "angle_deg", "--average"]),
        &["--average"],
    );
}

#[test]
fn bags_choose_topic_and_joint() {
    let v = json(&[
        "fit",
        &rec("joint_states_velocity.mcap"),
        "--topic",
        "/robot/joint_states",
        "--joint",
        "elbow",
        "--json",
    ]);
    assert_eq!(v["best"], "spiral");
    assert_eq!(v["input"]["qdot"]["source"], "column");
    assert!((spiral(&v, "w") - 7.0).abs() < 1e-4);
    assert!((spiral(&v, "chi") + 0.6).abs() < 1e-4);
    let v = json(&["fit", &rec("joint_states_no_stamp.mcap"), "--json"]);
    assert!(
        v["input"]["notes"]
            .to_string()
            .contains("time from the log time")
    );
    assert!((spiral(&v, "w") - 5.0).abs() < 1e-3);
    let bag = rec("free_swing_01_bag");
    assert_input_error(
        &run(&["fit", &bag]),
        &[
            "free_swing_01_bag",
            "several joints on /joint_states (arm, pendulum)",
            "--joint",
        ],
    );
    assert_input_error(
        &run(&["fit", &bag, "--joint", "elbow"]),
        &["no joint 'elbow' on /joint_states (joints: arm, pendulum)"],
    );
    assert_input_error(
        &run(&["fit", &rec("joint_states_velocity.mcap")]),
        &[
            "no messages on /joint_states",
            "/robot/joint_states (sensor_msgs/msg/JointState)",
        ],
    );
    assert_input_error(
        &run(&[
            "fit",
            &bag,
            "--joint",
            "pendulum",
            "--topic",
            "/rosout_text",
        ]),
        &["/rosout_text carries std_msgs/msg/String"],
    );
    // A folder that is not a bag, and a bag in sqlite3 storage.
    let d = temp_dir("fit_bag_folders");
    assert_input_error(
        &run(&["fit", d.to_str().unwrap()]),
        &["without metadata.yaml", "not a ROS 2 bag folder"],
    );
    std::fs::write(
        d.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths:\n  - a_0.db3\n",
    )
    .unwrap();
    assert_input_error(
        &run(&["fit", d.to_str().unwrap()]),
        &["sqlite3", "ros2 bag convert"],
    );
}

#[test]
fn mat_files() {
    assert_input_error(
        &run(&["fit", &rec("v73_header_only.mat")]),
        &["v73_header_only.mat", "v7.3 (HDF5)", "save it with -v7"],
    );
    assert_input_error(
        &run(&["fit", &rec("free_swing_01.mat")]),
        &[
            "no variable 'q', and several numeric variables besides the time 't': angle_deg, \
             data:1, data:2; choose the position with --q",
        ],
    );
    assert_input_error(
        &run(&["fit", &rec("free_swing_01_rows.mat"), "--q", "note"]),
        &["no variable 'note'"],
    );
    let v = json(&[
        "fit",
        &rec("free_swing_01_rows.mat"),
        "--q",
        "angle_deg",
        "--json",
    ]);
    assert!(
        v["input"]["notes"]
            .to_string()
            .contains("skipped: note (char")
    );
}

#[test]
fn preparation_options() {
    let f = path("fit_free_swing_01.csv");
    let v = json(&[
        "fit",
        &f,
        "--q",
        "angle_deg",
        "--from",
        "0.356",
        "--to",
        "3",
        "--radians",
        "--json",
    ]);
    let p = &v["input"]["preparation"];
    assert_eq!(p["degrees"], serde_json::Value::Null);
    assert!(p["cropped"].as_u64().unwrap() > 900);
    assert!((v["window"]["end_time"].as_f64().unwrap() - 3.0).abs() < 1e-9);
    assert_input_error(
        &run(&["fit", &f, "--q", "angle_deg", "--to", "9"]),
        &["--to", "after the record's end"],
    );
    assert_input_error(
        &run(&["fit", &f, "--q", "angle_deg", "--equilibrium", "rest"]),
        &["--equilibrium", "'rest'"],
    );
    assert_input_error(
        &run(&["fit", &f, "--q", "angle_deg", "--from", "2", "--to", "1"]),
        &["--to 1"],
    );
}

/// Damaged copies of every fixture format: exit 0 or 2, one line, never a panic.
#[test]
fn damaged_files_never_panic() {
    let d = temp_dir("fit_damaged");
    let sources = [
        ("free_swing_01.mat", "x.mat"),
        ("free_swing_01.mcap", "x.mcap"),
        ("free_swing_01_semicolon.csv", "x.csv"),
        ("cartpole_logger.csv", "y.csv"),
        ("cartpole_swing_log.csv", "z.csv"),
    ];
    for (src, name) in sources {
        let bytes = std::fs::read(fixture(&format!("recordings/{src}"))).unwrap();
        for (k, cut) in [0.0, 0.1, 0.37, 0.5, 0.93].iter().enumerate() {
            let mut b = bytes[..(bytes.len() as f64 * cut) as usize].to_vec();
            if k % 2 == 1 && b.len() > 300 {
                b[200..260].fill(0xff);
            }
            let f = d.join(format!("{k}_{name}"));
            std::fs::write(&f, &b).unwrap();
            let o = run(&["fit", f.to_str().unwrap(), "--q", "2"]);
            let err = crate::common::stderr(&o);
            assert!(
                matches!(o.status.code(), Some(0) | Some(2)),
                "{src} {cut}: {err}"
            );
            assert!(!err.contains("panicked"), "{src} {cut}: {err}");
            assert!(err.trim_end().lines().count() <= 1, "{src} {cut}: {err}");
        }
    }
}

/// SHA-256 of `shared/data/free_swing_01.csv`, the real encoder recording (see
/// `shared/data/README.md`), taken when the fixture was copied from it.
const FREE_SWING_SHA256: &str = "c2189e1ccc0e6c7f8ab203cc819e2cefb0d26b58fdde0c8e766aaeb5e7181d0d";

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The committed fixture is the real recording in shared/data, unchanged: by its checksum
/// (the shared folder is not beside every clone, e.g. a worktree or CI), and, where the
/// shared folder is there, by the shared file's checksum too.
#[test]
fn fixture_is_the_shared_recording() {
    let b = std::fs::read(fixture("fit_free_swing_01.csv")).unwrap();
    assert_eq!(b.len(), 50_073, "the fixture's size changed");
    assert_eq!(sha256_hex(&b), FREE_SWING_SHA256);
    if let Ok(shared) = std::fs::read(crate::common::shared_data("free_swing_01.csv")) {
        assert_eq!(sha256_hex(&shared), FREE_SWING_SHA256);
    }
}

/// One numeric column besides the time is the position, noted in `input.notes`.
#[test]
fn one_value_column_is_the_position() {
    let f = path("fit_free_swing_01.csv");
    let v = json(&["fit", &f, "--from", "0.356", "--json"]);
    assert_eq!(v["best"], "spiral");
    assert_eq!(v["input"]["q"], "angle_deg");
    let notes = v["input"]["notes"].to_string();
    assert!(
        notes
            .contains("position: column 'angle_deg', the only numeric column besides the time 't'"),
        "{notes}"
    );
    // the same fit as with --q
    let w = json(&["fit", &f, "--q", "angle_deg", "--from", "0.356", "--json"]);
    assert_eq!(v["params"], w["params"]);
}

/// A cart-pole logger's file (tests/fixtures/recordings/make_cartpole_swing.py): 42 `#` lines,
/// 31 columns with text and boolean ones, ~49 Hz with jitter and 201 repeated rows, the time
/// from 7.312 s, the angle wrapped at +-pi about the hanging pole, a truncated last line. The
/// simulated swing's linearised pair is -0.326549 +- 6.840728i (printed by the script).
#[test]
fn cartpole_logger_with_text_columns_is_a_stable_spiral() {
    let f = rec("cartpole_swing_log.csv");
    let v = json(&[
        "fit",
        &f,
        "--time",
        "time",
        "--q",
        "angle",
        "--unwrap",
        "--equilibrium",
        "auto",
        "--from",
        "3",
        "--json",
    ]);
    assert_eq!(v["best"], "spiral");
    assert_eq!(v["stable"], true);
    // the swing is nonlinear (0.44 rad at 3 s): its frequency is a little below the linear one
    let (chi, w) = (spiral(&v, "chi"), spiral(&v, "w"));
    assert!((w / 6.840728 - 1.0).abs() < 0.02, "w {w}");
    assert!((chi / -0.326549 - 1.0).abs() < 0.05, "chi {chi}");
    let start = v["window"]["start_time"].as_f64().unwrap();
    assert!((start - (7.312 + 3.0)).abs() < 0.03, "window start {start}");
    let p = &v["input"]["preparation"];
    assert_eq!(p["repeated_merged"], 201);
    assert_eq!(p["uneven"], true);
    assert!(p["unwrapped"].as_u64().unwrap() > 0);
    let e = p["equilibrium"]["value"].as_f64().unwrap();
    assert!((e.abs() - std::f64::consts::PI).abs() < 0.01, "{e}");
    let notes = v["input"]["notes"].to_string();
    for n in [
        "comma-separated",
        "42 comment lines skipped",
        "header on line 43",
        "last line 1225 dropped: truncated (12 of 31 fields)",
    ] {
        assert!(notes.contains(n), "{n}: {notes}");
    }
    // a text column selected: an error naming its line and column
    let o = run(&["fit", &f, "--time", "time", "--q", "controller"]);
    assert_input_error(
        &o,
        &[
            "line 44, column 'controller'",
            "'idle:sp:-0.5:Q:0.0' is not a number",
        ],
    );
    let o = run(&[
        "fit",
        &f,
        "--time",
        "time",
        "--q",
        "angle",
        "--qdot",
        "limit_left",
    ]);
    assert_input_error(
        &o,
        &["line 44, column 'limit_left'", "'False' is not a number"],
    );
}
