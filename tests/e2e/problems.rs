//! Problem files: every file in `problems/` passes `check`; the malformed corpus in
//! `tests/fixtures/bad/` fails with exit 2 and a message naming the key.

use crate::common::*;

fn bad(name: &str) -> String {
    fixture(&format!("bad/{name}"))
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn every_problem_file_checks() {
    let mut files: Vec<String> = std::fs::read_dir(root().join("problems"))
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.to_str().unwrap().to_string())
        .collect();
    files.sort();
    assert!(files.len() >= 2);
    let mut args = vec!["check"];
    args.extend(files.iter().map(|s| s.as_str()));
    let o = run(&args);
    assert!(
        o.status.success(),
        "stdout: {}\nstderr: {}",
        stdout(&o),
        stderr(&o)
    );
    assert_eq!(
        stdout(&o).lines().filter(|l| l.contains(": ok")).count(),
        files.len()
    );
}

#[test]
fn malformed_corpus_exits_2_naming_the_key() {
    let cases: &[(&str, &[&str])] = &[
        ("syntax.toml", &["syntax.toml:", ":1:"]),
        ("unknown_table.toml", &["simulaton", "unknown field"]),
        (
            "unknown_key.toml",
            &["controller.gain_scale", "unknown field"],
        ),
        (
            "ragged.toml",
            &["plant.a", "row 2 has 3 columns, expected 4"],
        ),
        ("wrong_dims.toml", &["plant.b", "3 rows, expected 2"]),
        ("nan.toml", &["plant.a", "row 2, column 2", "finite"]),
        ("r_not_pd.toml", &["controller.r", "positive definite"]),
        ("unstabilisable.toml", &["plant", "stabilisable"]),
        ("empty.toml", &["empty.toml", "empty"]),
        ("garbage.toml", &["garbage.toml", "UTF-8"]),
        ("negative_trials.toml", &["trials.count", "-3"]),
        ("bad_dof.toml", &["study[0].dof", "elbow"]),
        ("unknown_component.toml", &["flux_capacitor"]),
        ("wrong_kind_key.toml", &["plant.a", "cart_pole"]),
    ];
    for (file, needles) in cases {
        for cmd in ["check", "run"] {
            let o = run(&[cmd, &bad(file), "--quiet"]
                .iter()
                .copied()
                .filter(|a| cmd == "run" || *a != "--quiet")
                .collect::<Vec<_>>());
            assert_input_error(&o, needles);
            assert_eq!(
                stderr(&o).trim().lines().count(),
                1,
                "{file}: one line expected: {}",
                stderr(&o)
            );
        }
    }
}

#[test]
fn missing_file_is_an_input_error() {
    let o = run(&["check", "no/such/file.toml"]);
    assert_input_error(&o, &["no/such/file.toml", "cannot read"]);
}

#[test]
fn init_writes_a_starter_that_runs() {
    let d = temp_dir("init");
    let p = d.join("problem.toml");
    let o = run(&["init", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = run(&["init", p.to_str().unwrap()]);
    assert_input_error(&again, &["exists"]);
    let o = run(&["check", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join("out");
    let o = run(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("report.md").exists());
    assert!(out.join("result.json").exists());
}

/// `simulation.method = "rosenbrock"` (Rodas5P) runs a whole URDF study through the binary and
/// agrees with the default Dormand-Prince run; an unknown method exits 2 naming the key.
#[test]
fn the_rosenbrock_method_runs_a_study_and_agrees_with_dormand_prince() {
    let urdf = root().join("problems/robots/leg/leg.urdf");
    let urdf = format!("file = \"{}\"", urdf.to_str().unwrap());
    let edits = [
        ("[simulation]\n", "[simulation]\nmethod = \"rosenbrock\"\n"),
        ("file = \"robots/leg/leg.urdf\"", urdf.as_str()),
    ];
    let p = variant("rosenbrock_leg", "swinging-leg.toml", &edits);
    let ros = run_file_json(&p, &[]);
    let dp = run_file_json(root().join("problems/swinging-leg.toml"), &[]);
    let (a, b) = (&ros["studies"][0], &dp["studies"][0]);
    for key in [["baseline", "J"], ["optimum", "J"], ["optimum", "value"]] {
        let (x, y) = (f(&a[key[0]][key[1]]), f(&b[key[0]][key[1]]));
        assert!((x - y).abs() <= 1e-5 * y.abs(), "{key:?}: {x} vs {y}");
    }
    assert_eq!(a["optimum"]["class"], b["optimum"]["class"]);
    let bad = variant(
        "rosenbrock_bad",
        "swinging-leg.toml",
        &[("[simulation]\n", "[simulation]\nmethod = \"rodas\"\n")],
    );
    let o = run(&["check", bad.to_str().unwrap()]);
    assert_input_error(&o, &["simulation.method", "rosenbrock"]);
}
