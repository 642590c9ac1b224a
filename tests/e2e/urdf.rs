//! Robots from URDF through the real binary: `codesign linearise` against Pinocchio's
//! computeABADerivatives (A, B) and RNEA (u0) on the vendored example-robot-data robots (the
//! double pendulum and the UR5 were developed on; Kinova, Panda and the Allegro hand were not),
//! viscous damping as `-M^-1 D`, `linearise` on the other plant kinds, bad URDF inputs exiting 2
//! with the file, element and joint named, the feed-forward in `lqr` and `run`, the shipped
//! URDF problems end to end, library warnings in `check`, and a trial whose component force
//! turns undefined.

use std::path::PathBuf;

use serde_json::Value;

use crate::common::*;

fn json_of(o: &std::process::Output) -> Value {
    assert!(o.status.success(), "stderr: {}", stderr(o));
    serde_json::from_str(&stdout(o)).expect("valid JSON")
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Relative Frobenius distance of two matrices.
fn rel(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len(), "row counts");
    let (mut d, mut n) = (0.0, 0.0);
    for (ra, rb) in a.iter().zip(b) {
        assert_eq!(ra.len(), rb.len(), "column counts");
        for (x, y) in ra.iter().zip(rb) {
            d += (x - y) * (x - y);
            n += y * y;
        }
    }
    (d / n.max(1e-300)).sqrt()
}

/// A problem file for a URDF robot at an operating point, every joint actuated, feed-forward
/// only (zero gain: `linearise` needs no controller design).
fn urdf_problem(
    dir: &std::path::Path,
    urdf: &std::path::Path,
    joints: &[String],
    q0: &[f64],
) -> PathBuf {
    let op: Vec<String> = joints
        .iter()
        .zip(q0)
        .map(|(j, v)| format!("\"{j}\" = {v:e}"))
        .collect();
    let n = joints.len();
    let row = format!("[{}]", vec!["0.0"; 2 * n].join(", "));
    let k = format!("[{}]", vec![row; n].join(", "));
    let text = format!(
        "[plant]\nkind = \"urdf\"\nfile = \"{}\"\noperating_point = {{ {} }}\n\n[controller]\nkind = \"gains\"\nk = {k}\n",
        urdf.display(),
        op.join(", ")
    );
    let p = dir.join("robot.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn linearise_matches_pinocchio_on_every_vendored_robot() {
    let robots = [
        "double_pendulum",
        "ur5",
        "kinova",
        "panda",
        "allegro_hand",
        "baxter",
    ];
    linearise_matches_pinocchio(&robots);
}

#[test]
fn linearise_matches_pinocchio_on_whole_large_robots() {
    // fixed-base Unitree G1 (29 joints), iCub (32), TALOS (44) from example-robot-data and a
    // generated 40-joint chain (tests/fixtures/urdf/make_fixtures.py)
    linearise_matches_pinocchio(&["g1", "icub", "talos", "chain40"]);
}

/// `codesign linearise` of each robot at each of its reference operating points against
/// Pinocchio's computeABADerivatives (A, B) and RNEA (u0): 1e-9 relative.
fn linearise_matches_pinocchio(robots: &[&str]) {
    let mut worst: f64 = 0.0;
    for &robot in robots {
        let data = root().join(format!("codesign/tests/data/pinocchio/{robot}.json"));
        let r: Value = serde_json::from_slice(&std::fs::read(&data).unwrap()).unwrap();
        let joints: Vec<String> = r["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap().to_string())
            .collect();
        let urdf = root().join(r["urdf"].as_str().unwrap());
        let dir = temp_dir(&format!("urdf_linearise_{robot}"));
        for (i, op) in r["operating_points"].as_array().unwrap().iter().enumerate() {
            let q0 = vector(&op["q0"]);
            let p = urdf_problem(&dir, &urdf, &joints, &q0);
            let v = json_of(&run(&["linearise", p.to_str().unwrap(), "--json"]));
            let mut states = joints.clone();
            states.extend(joints.iter().map(|j| format!("{j}_dot")));
            let names = |k: &str| -> Vec<String> {
                v[k].as_array()
                    .unwrap()
                    .iter()
                    .map(|s| s.as_str().unwrap().to_string())
                    .collect()
            };
            assert_eq!(names("states"), states, "{robot}");
            assert_eq!(names("inputs"), joints, "{robot}");
            let x0 = vector(&v["operating_point"]);
            assert_eq!(&x0[..joints.len()], &q0[..], "{robot}");
            assert!(x0[joints.len()..].iter().all(|&x| x == 0.0));
            let da = rel(&matrix(&v["a"]), &matrix(&op["a"]));
            let db = rel(&matrix(&v["b"]), &matrix(&op["b"]));
            let du = rel(&[vector(&v["u0"])], &[vector(&op["u0"])]);
            for (what, d) in [("A", da), ("B", db), ("u0", du)] {
                assert!(
                    d < 1e-6,
                    "{robot} operating point {i}: {what} off by {d:e} (relative)"
                );
                worst = worst.max(d);
            }
        }
    }
    // what the library tests hold it to; the issue asks 1e-6
    assert!(worst < 1e-9, "worst relative difference {worst:e}");
}

#[test]
fn lqr_stabilises_whole_large_robots() {
    // every joint actuated, at the first reference operating point (a random pose held by the
    // gravity feed-forward): Baxter (19 joints), G1 (29), iCub (32), TALOS (44), the 40-chain
    for robot in ["baxter", "g1", "icub", "talos", "chain40"] {
        let data = root().join(format!("codesign/tests/data/pinocchio/{robot}.json"));
        let r: Value = serde_json::from_slice(&std::fs::read(&data).unwrap()).unwrap();
        let joints: Vec<String> = r["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap().to_string())
            .collect();
        let n = joints.len();
        let urdf = root().join(r["urdf"].as_str().unwrap());
        let dir = temp_dir(&format!("urdf_lqr_{robot}"));
        let op = &r["operating_points"][0];
        let q0 = vector(&op["q0"]);
        let p = urdf_problem(&dir, &urdf, &joints, &q0);
        // the zero gains replaced by an LQR design
        let text = std::fs::read_to_string(&p).unwrap();
        let head = text.split("[controller]").next().unwrap();
        let ones = |k: usize| format!("[{}]", vec!["1.0"; k].join(", "));
        let text = format!(
            "{head}[controller]\nkind = \"lqr\"\nq = {}\nr = {}\n",
            ones(2 * n),
            ones(n)
        );
        std::fs::write(&p, text).unwrap();
        let v = json_of(&run(&["lqr", p.to_str().unwrap(), "--json"]));
        assert_eq!(matrix(&v["K"]).len(), n, "{robot}");
        let residual = v["residual_rel"].as_f64().unwrap();
        assert!(residual <= 1e-10, "{robot}: residual {residual:e}");
        let ev = matrix(&v["closed_loop_eigenvalues"]);
        assert_eq!(ev.len(), 2 * n, "{robot}");
        let abscissa = ev.iter().map(|e| e[0]).fold(f64::NEG_INFINITY, f64::max);
        assert!(abscissa < 0.0, "{robot}: spectral abscissa {abscissa}");
        // the feed-forward is Pinocchio's gravity torque at the pose
        let du = rel(&[vector(&v["u0"])], &[vector(&op["u0"])]);
        assert!(du < 1e-9, "{robot}: u0 off by {du:e}");
    }
}

#[test]
fn viscous_damping_appears_in_a_as_minus_minv_d() {
    // the double pendulum's <dynamics damping="0.05"> at both joints; every joint actuated, so
    // B's lower block is M^-1, and at rest the velocity block of A is exactly -M^-1 D
    let urdf = root().join("problems/robots/double_pendulum/double_pendulum.urdf");
    let dir = temp_dir("urdf_damping");
    let joints = vec!["joint1".to_string(), "joint2".to_string()];
    let p = urdf_problem(&dir, &urdf, &joints, &[0.4, -0.7]);
    let v = json_of(&run(&["linearise", p.to_str().unwrap(), "--json"]));
    let (a, b) = (matrix(&v["a"]), matrix(&v["b"]));
    let d = 0.05;
    for i in 0..2 {
        for j in 0..2 {
            let want = -b[2 + i][j] * d;
            let got = a[2 + i][2 + j];
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "A[{}, {}] = {got}, -M^-1 D = {want}",
                2 + i,
                2 + j
            );
            assert!(want.abs() > 1e-3, "damping visible");
        }
    }
}

#[test]
fn linearise_works_for_every_plant_kind() {
    // the paper's state-space plant: A and B as printed, no feed-forward
    let v = json_of(&run(&[
        "linearise",
        "problems/paper-simulation.toml",
        "--json",
    ]));
    let a = matrix(&v["a"]);
    assert!((a[3][2] - 21.3261).abs() < 1e-12 && (a[1][3] + 0.2899).abs() < 1e-12);
    assert_eq!(vector(&v["u0"]), vec![0.0]);
    assert_eq!(vector(&v["operating_point"]), vec![0.0; 4]);
    assert_eq!(v["inputs"][0], "u1");
    for f in [
        "problems/three-mass-chain.toml",
        "problems/paper-scenario1.toml",
    ] {
        let v = json_of(&run(&["linearise", f, "--json"]));
        let n = v["states"].as_array().unwrap().len();
        assert_eq!(matrix(&v["a"]).len(), n, "{f}");
        for key in ["states", "inputs", "a", "b", "u0", "operating_point"] {
            assert!(!v[key].is_null(), "{f}: {key}");
        }
    }
    // the text form names rows and columns and shows the feed-forward
    let o = run(&["linearise", "problems/ur5-shoulder-spring.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = stdout(&o);
    for needle in [
        "urdf plant, 12 states, 6 inputs",
        "feed-forward u0:",
        "shoulder_lift_joint = -39.35",
        "A (12x12):",
        "B (12x6):",
    ] {
        assert!(t.contains(needle), "lacks {needle:?}:\n{t}");
    }
}

#[test]
fn a_one_link_pendulum_linearises_as_the_textbook_says() {
    // 1 kg at 0.5 m, I_yy = 0.01 about the centre of mass, damping 0.1, held at q0 = 0.3:
    // u0 = m g l sin q0, M = I + m l^2, A = [[0, 1], [-m g l cos q0 / M, -d / M]], B = [0, 1/M]
    let dir = temp_dir("urdf_one_link");
    let urdf = fixture("urdf/pendulum.urdf");
    let p = urdf_problem(&dir, &urdf, &["pivot".to_string()], &[0.3]);
    let v = json_of(&run(&["linearise", p.to_str().unwrap(), "--json"]));
    let (m, g, l, i, d, q0) = (1.0f64, 9.81, 0.5, 0.01, 0.1, 0.3f64);
    let mm = i + m * l * l;
    let want_a = [[0.0, 1.0], [-m * g * l * q0.cos() / mm, -d / mm]];
    let want_b = [0.0, 1.0 / mm];
    let (a, b, u0) = (matrix(&v["a"]), matrix(&v["b"]), vector(&v["u0"]));
    assert!((u0[0] - m * g * l * q0.sin()).abs() < 1e-12, "{u0:?}");
    for r in 0..2 {
        for c in 0..2 {
            assert!((a[r][c] - want_a[r][c]).abs() < 1e-12, "A = {a:?}");
        }
        assert!((b[r][0] - want_b[r]).abs() < 1e-12, "B = {b:?}");
    }
}

#[test]
fn bad_urdf_inputs_exit_2_naming_file_element_and_joint() {
    let cases: &[(&str, &[&str])] = &[
        (
            "missing_file",
            &[
                "missing_file.toml:4:8: plant.file",
                "no_such_robot.urdf",
                "cannot read",
            ],
        ),
        (
            "malformed",
            &["plant.file", "malformed.urdf", "malformed XML", "7:3"],
        ),
        (
            "floating",
            &[
                "plant.file",
                "floating.urdf:10",
                "<joint name=\"free_flyer\">",
                "floating",
                "not supported",
            ],
        ),
        (
            "bad_element",
            &[
                "bad_element.urdf:13",
                "<joint name=\"elbow\"> <origin>",
                "xyz",
            ],
        ),
        (
            "unknown_joint",
            &[
                "unknown_joint.toml:5:19: plant.operating_point",
                "pendulum.urdf",
                "\"elbow\"",
                "movable joints: pivot",
            ],
        ),
        (
            "unknown_actuated",
            &["plant.actuated", "\"wrist\"", "movable joints: pivot"],
        ),
        (
            "wrong_key",
            &[
                "plant.equilibrium",
                "is not a key of a urdf plant",
                "operating_point",
            ],
        ),
    ];
    for (name, needles) in cases {
        let f = fixture(&format!("urdf/{name}.toml"));
        for cmd in ["check", "linearise", "run"] {
            let o = run(&[cmd, f.to_str().unwrap()]);
            assert_input_error(&o, needles);
        }
    }
}

#[test]
fn lqr_and_run_report_the_feed_forward() {
    let v = json_of(&run(&[
        "lqr",
        "problems/ur5-shoulder-spring.toml",
        "--json",
    ]));
    let u0 = vector(&v["u0"]);
    assert_eq!(u0.len(), 6);
    assert!(
        (u0[1] + 39.354).abs() < 1e-2,
        "shoulder gravity torque: {u0:?}"
    );
    let lin = json_of(&run(&[
        "linearise",
        "problems/ur5-shoulder-spring.toml",
        "--json",
    ]));
    assert_eq!(vector(&lin["u0"]), u0);
    let text = stdout(&run(&["lqr", "problems/ur5-shoulder-spring.toml"]));
    assert!(
        text.contains("feed-forward u0 = [0.000000, -39.35"),
        "{text}"
    );
    // the paper's plant has none to report
    let v = json_of(&run(&["lqr", "problems/paper-simulation.toml", "--json"]));
    assert_eq!(vector(&v["u0"]), vec![0.0]);
}

#[test]
fn the_shipped_acrobot_runs_end_to_end() {
    let out = temp_dir("urdf_acrobot_run");
    let o = run(&[
        "run",
        "problems/double-pendulum-acrobot.toml",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: Value =
        serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(vector(&r["controller"]["u0"]).len(), 1);
    let studies = r["studies"].as_array().unwrap();
    assert_eq!(studies.len(), 2);
    for s in studies {
        assert!(s["baseline"]["class"].is_string(), "{}", s["dof"]);
    }
    // the elbow spring: an interior optimum below the stability boundary, torque saved
    let elbow = &studies[1];
    assert_eq!(elbow["dof"], "joint2");
    let opt = &elbow["optimum"];
    let k = opt["value"].as_f64().unwrap();
    let boundary = elbow["stability_boundaries"][0].as_f64().unwrap();
    assert!(k > 0.05 && k < boundary, "k = {k}, boundary {boundary}");
    assert!(opt["rms_u_reduction_pct"].as_f64().unwrap() > 10.0);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Feed-forward u0"));
}

#[test]
fn a_preloaded_shoulder_spring_takes_the_gravity_load_off_the_ur5() {
    let o = run(&[
        "run",
        "problems/ur5-shoulder-spring.toml",
        "--json",
        "--quiet",
    ]);
    let r = json_of(&o);
    let s = &r["studies"][0];
    let opt = &s["optimum"];
    let values = vector(&opt["values"]);
    let u0 = vector(&r["controller"]["u0"]);
    // the preload found is the shoulder's gravity torque at the pose (to a few per cent)
    assert!(
        (values[0] + u0[1]).abs() < 0.05 * u0[1].abs(),
        "t0 = {values:?}, u0 = {u0:?}"
    );
    assert!(opt["rms_u_reduction_pct"].as_f64().unwrap() > 50.0);
    assert_eq!(opt["class"], s["baseline"]["class"]);
}

#[test]
fn check_prints_the_library_warnings_without_failing() {
    let dir = temp_dir("urdf_library_warnings");
    std::fs::write(
        dir.join("lib.toml"),
        "[[component]]\nname = \"odd_spring\"\ndomain = \"rotational\"\ndescription = \"a spring declared a saddle\"\nlaw = \"expression\"\nforce = \"-k * q\"\nclasses = [\"saddle\"]\n\n[[component.parameter]]\nname = \"k\"\nunit = \"N m/rad\"\ndefault = 1.0\nbounds = [0.0, 10.0]\n",
    )
    .unwrap();
    let p = dir.join("p.toml");
    std::fs::write(
        &p,
        format!(
            "components = \"lib.toml\"\n[plant]\nkind = \"urdf\"\nfile = \"{}\"\n[controller]\nkind = \"gains\"\nk = [[0.0, 0.0]]\n",
            fixture("urdf/pendulum.urdf").display()
        ),
    )
    .unwrap();
    let o = run(&["check", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("ok (urdf plant, 2 states, 1 DoFs"));
    let err = stderr(&o);
    assert!(
        err.contains("warning:") && err.contains("odd_spring"),
        "{err}"
    );
    // a problem without a user library has nothing to warn about
    let o = run(&["check", "problems/double-pendulum-acrobot.toml"]);
    assert!(
        o.status.success() && stderr(&o).is_empty(),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_undefined_force_fails_trials_with_the_laws_diagnosis() {
    // a stiffening spring with 0.3 rad of travel: its formula has no value beyond it
    let dir = temp_dir("urdf_undefined_force");
    std::fs::write(
        dir.join("lib.toml"),
        "[[component]]\nname = \"stop_spring\"\ndomain = \"rotational\"\ndescription = \"spring stiffening to a stop at q_max\"\nlaw = \"expression\"\nforce = \"-k * q / sqrt(1 - (q / q_max)^2)\"\nfixed = { q_max = 0.3 }\n\n[[component.parameter]]\nname = \"k\"\nunit = \"N m/rad\"\ndefault = 1.0\nbounds = [0.0, 10.0]\n",
    )
    .unwrap();
    let p = dir.join("p.toml");
    std::fs::write(
        &p,
        format!(
            "components = \"lib.toml\"\n[plant]\nkind = \"urdf\"\nfile = \"{}\"\n[controller]\nkind = \"lqr\"\nq = [10.0, 1.0]\nr = [[1.0]]\n[simulation]\nhorizon = 1.0\ndt = 0.01\n[[disturbance]]\nname = \"too far\"\ninitial = {{ pivot = 0.5 }}\n[[study]]\ndof = \"pivot\"\ncomponent = \"stop_spring\"\nparameter = {{ name = \"k\", grid = [1.0, 2.0], bounds = [0.5, 4.0] }}\n",
            fixture("urdf/pendulum.urdf").display()
        ),
    )
    .unwrap();
    let o = run(&["run", p.to_str().unwrap(), "--json", "--quiet"]);
    let r = json_of(&o);
    let text = r["studies"][0]["sweep"].to_string();
    assert!(
        text.contains("undefined force at pivot: the force") && text.contains("is NaN at q = 0.5"),
        "{text}"
    );
    assert!(!text.contains("diverged"), "{text}");
}
