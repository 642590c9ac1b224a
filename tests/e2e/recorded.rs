//! A study's baseline from recordings (issue 12): `[[study]] baseline = { files = [...] }`
//! takes steps 1-2 from the experiment and steps 3-5 from the model. Synthetic recordings of
//! known class (the model's own free response, written here) and the real free-swing recording
//! in several formats.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::*;

/// A passive 1-DoF joint (I = 0.1, K = 10, c = 0.08: sigma = 0.4 1/s, w_d = 9.992 rad/s) and a
/// rotary damper study; `baseline` is the study's extra line (or nothing).
fn problem(dir: &Path, baseline: &str) -> PathBuf {
    let text = format!(
        r#"name = "recorded-joint"
seed = 2
[plant]
kind = "mechanical"
dofs = ["theta"]
angular = ["theta"]
mass = [0.1]
stiffness = [10.0]
damping = [0.08]
input = [[1.0]]
[controller]
kind = "gains"
k = [0.0, 0.0]
[simulation]
horizon = 12.0
dt = 0.01
[[disturbance]]
name = "released"
initial = {{ theta = 0.5 }}
[cost]
state_weight = [1.0, 0.01]
input_weight = 1.0
[[study]]
dof = "theta"
component = "rotary_damper"
parameter = {{ name = "c", grid = [0.0, 0.2, 0.5, 1.0, 3.0], bounds = [0.0, 4.0] }}
{baseline}
"#
    );
    let p = dir.join("p.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A position-only CSV of `q(t)` at 1 kHz for `secs`, with deterministic uniform noise of
/// relative amplitude `noise` (of the first value).
fn recording(path: &Path, secs: f64, noise: f64, q: impl Fn(f64) -> f64) {
    let mut s = String::from("t,theta\n");
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let scale = q(0.0).abs();
    for i in 0..(secs * 1000.0) as usize {
        let t = i as f64 * 1e-3;
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let u = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        s.push_str(&format!("{t:.3},{:.9}\n", q(t) + noise * scale * 2.0 * u));
    }
    std::fs::write(path, s).unwrap();
}

/// The model's own free response from 0.5 rad: an underdamped spiral.
fn spiral(t: f64) -> f64 {
    let (s, w) = (0.4, (100.0f64 - 0.16).sqrt());
    0.5 * (-s * t).exp() * ((w * t).cos() + s / w * (w * t).sin())
}

fn without_timing(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("timing");
    for st in v["studies"].as_array_mut().unwrap() {
        st.as_object_mut().unwrap().remove("recorded_baseline");
    }
    v
}

#[test]
fn a_recording_that_agrees_with_the_model_leaves_steps_3_to_5_unchanged() {
    let dir = temp_dir("recorded-agrees");
    recording(&dir.join("swing.csv"), 4.0, 0.01, spiral);
    let plain = problem(&dir, "");
    let a = run_json(&[
        "run",
        plain.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
    ]);
    let rec = problem(&dir, r#"baseline = { files = ["swing.csv"], q = "theta" }"#);
    let b = run_json(&[
        "run",
        rec.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
    ]);
    let r = &b["studies"][0]["recorded_baseline"];
    assert_eq!(r["class"], "spiral", "{r}");
    assert_eq!(r["model_agrees"], true, "{r}");
    assert_eq!(r["model_classes"][0], "spiral");
    let w = r["params"]["w"].as_f64().unwrap();
    assert!((w / (100.0f64 - 0.16).sqrt() - 1.0).abs() < 0.01, "w = {w}");
    let chi = r["params"]["chi"].as_f64().unwrap();
    assert!((chi + 0.4).abs() < 0.04, "chi = {chi}");
    let f = &r["files"][0];
    assert_eq!(f["format"], "text");
    assert!(
        f["velocity"].as_str().unwrap().starts_with("none measured"),
        "{f}"
    );
    // the same reference class: the same sweep, optimum and verification
    assert_eq!(without_timing(a), without_timing(b));
}

#[test]
fn a_recording_of_another_class_is_the_reference_and_the_disagreement_is_reported() {
    let dir = temp_dir("recorded-disagrees");
    // an overdamped joint: q = 0.5 (2 e^{-2 t} - e^{-4 t}), a node
    recording(&dir.join("slow.csv"), 4.0, 0.002, |t| {
        0.5 * (2.0 * (-2.0 * t).exp() - (-4.0 * t).exp())
    });
    let p = problem(&dir, r#"baseline = { files = ["slow.csv"], q = "theta" }"#);
    let o = run(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    assert!(stdout(&o).contains("DISAGREES"), "{}", stdout(&o));
    let v: Value =
        serde_json::from_slice(&std::fs::read(dir.join("out/result.json")).unwrap()).unwrap();
    let st = &v["studies"][0];
    let r = &st["recorded_baseline"];
    assert_eq!(r["model_agrees"], false, "{r}");
    assert_ne!(r["class"], "spiral", "{r}");
    // the model's baseline (spiral) does not keep the recorded class ...
    assert_eq!(st["baseline"]["class"], "spiral");
    let row0 = &st["sweep"][0];
    assert_eq!(row0["admissible"], false, "{row0}");
    // ... a heavily damped joint does: the damper must make the joint what the experiment shows
    let opt = st["optimum"]["value"].as_f64().unwrap();
    assert!(opt > 1.9, "optimum c = {opt} (critical 1.92)");
    // step 3's ranking is the recorded class's, not the spiral's (springs first)
    let first = st["suggestions"][0]["component"].as_str().unwrap();
    assert!(!first.contains("spring"), "{first}");
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    assert!(report.contains("Baseline from recordings"));
    assert!(report.contains("does not have the recorded class"));
    let names: Vec<String> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(
        names.iter().any(|n| n.starts_with("recorded_fit_")),
        "{names:?}"
    );
}

#[test]
fn the_real_free_swing_in_three_formats_averages_to_the_same_spiral() {
    let recs = root().join("tests/fixtures/recordings");
    let dir = temp_dir("recorded-formats");
    let files = [
        root().join("problems/data/free_swing_01.csv"),
        recs.join("free_swing_01.mat"),
        recs.join("free_swing_01_semicolon.csv"),
    ];
    let list: Vec<String> = files
        .iter()
        .map(|f| format!("{:?}", f.to_str().unwrap()))
        .collect();
    let text = std::fs::read_to_string(root().join("problems/pendulum-rig-recorded.toml"))
        .unwrap()
        .replace(
            r#"files = ["data/free_swing_01.csv"]"#,
            &format!("files = [{}]", list.join(", ")),
        );
    assert!(text.contains(".mat"));
    let p = dir.join("p.toml");
    std::fs::write(&p, text).unwrap();
    let v = run_json(&[
        "run",
        p.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
        "--until",
        "suggest",
    ]);
    let r = &v["studies"][0]["recorded_baseline"];
    assert_eq!(r["average"]["trials"], 3, "{r}");
    assert!(r["average"]["spread"].as_f64().unwrap() < 1e-3, "{r}");
    let formats: Vec<&str> = r["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["format"].as_str().unwrap())
        .collect();
    assert_eq!(formats.len(), 3);
    assert!(formats.contains(&"mat"), "{formats:?}");
    let ws: Vec<f64> = r["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["params"]["w"].as_f64().unwrap())
        .chain([r["params"]["w"].as_f64().unwrap()])
        .collect();
    for w in &ws {
        assert!((w / 9.952 - 1.0).abs() < 0.01, "{ws:?}");
        assert_eq!(r["class"], "spiral");
    }
}

#[test]
fn the_shipped_rig_problem_damps_the_real_pendulum_below_critical() {
    let v = run_json(&[
        "run",
        root()
            .join("problems/pendulum-rig-recorded.toml")
            .to_str()
            .unwrap(),
        "--json",
        "--no-write",
        "--quiet",
    ]);
    let st = &v["studies"][0];
    let r = &st["recorded_baseline"];
    assert_eq!(r["class"], "spiral");
    assert_eq!(r["model_agrees"], true);
    let w = r["params"]["w"].as_f64().unwrap();
    assert!((w - 9.952).abs() < 0.01 * 9.952, "w = {w}");
    // the model identified from that fit: critical damping 2 sqrt(K I)
    let critical = 2.0 * (0.0729f64 * 7.36e-4).sqrt();
    let c = st["optimum"]["value"].as_f64().unwrap();
    assert!(c > 0.0 && c < critical, "c = {c}, critical {critical}");
    assert_eq!(st["optimum"]["class"], "spiral");
    let hi = st["acceptable_range"][1].as_f64().unwrap();
    assert!(
        hi <= critical * 1.001,
        "acceptable range up to {hi}, critical {critical}"
    );
    assert_eq!(st["verified"], true);
}

#[test]
fn bad_recorded_baselines_exit_2_naming_the_key() {
    let dir = temp_dir("recorded-bad");
    recording(&dir.join("swing.csv"), 2.0, 0.0, spiral);
    let cases: [(&str, &[&str]); 6] = [
        (
            r#"baseline = { files = ["missing.csv"] }"#,
            &["study[0].baseline.files[0]", "missing.csv"],
        ),
        (
            r#"baseline = { files = ["swing.csv"], q = "nope" }"#,
            &["study[0].baseline.files[0]", "nope"],
        ),
        (
            r#"baseline = { files = ["swing.csv"], q = "theta", unit = "grad" }"#,
            &["study[0].baseline.unit", "radians"],
        ),
        (
            r#"baseline = { file = ["swing.csv"] }"#,
            &["unknown field `file`"],
        ),
        (r#"baseline = { files = [] }"#, &["study[0].baseline.files"]),
        (
            r#"baseline = { files = ["swing.csv"], q = "theta", from = 1.0, to = 0.5 }"#,
            &["study[0].baseline.to", "must come after"],
        ),
    ];
    for (line, needles) in cases {
        let p = problem(&dir, line);
        let o = run(&["check", p.to_str().unwrap()]);
        assert_input_error(&o, needles);
    }
}
