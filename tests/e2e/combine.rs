//! `[explore] combine = 2` through the real binary, on the shipped
//! `problems/three-mass-chain-combine.toml`: combinations of the best admissible singles at
//! distinct DoFs ranked with the singles, each listing its parts and what it adds over its best
//! part; the best combination reproduced by a plain multi-component `[[study]]` to 1e-6 (the
//! same start grids, and with no grid at all: the global sample alone); the report's lines;
//! identical JSON for `--jobs 1` and 2; bad `combine` values exit 2 (`codesign batch` on such a
//! file: tests/e2e/batch.rs).

use serde_json::Value;

use crate::common::*;

const PROBLEM: &str = "problems/three-mass-chain-combine.toml";

/// The shipped problem's text before its `[explore]`, and the whole text.
fn texts() -> (String, String) {
    let text = std::fs::read_to_string(root().join(PROBLEM)).unwrap();
    let head = text[..text.find("\n[explore]").unwrap() + 1].to_string();
    (head, text)
}

fn bounds_of(component: &str, name: &str) -> [f64; 2] {
    match (component, name) {
        (_, "k") => [0.0, 100.0],
        (_, "c") => [0.0, 10.0],
        other => panic!("unexpected parameter {other:?}"),
    }
}

/// The combination `d` as a `[[study]] components = [...]`: each part's component at its DoF
/// over the exploration's bounds, with grids (the baseline 0 and the single's optimum) or none.
fn plain_study(d: &Value, grids: bool) -> String {
    let mut s = String::from("[[study]]\ncomponents = [\n");
    for part in d["components"].as_array().unwrap() {
        let component = part["component"].as_str().unwrap();
        let params: Vec<String> = part["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .zip(floats(&part["single_values"]))
            .map(|(n, v)| {
                let n = n.as_str().unwrap();
                let b = bounds_of(component, n);
                let grid = match (grids, v > 0.0) {
                    (false, _) => String::new(),
                    (true, true) => format!("grid = [0.0, {v:?}], "),
                    (true, false) => "grid = [0.0], ".to_string(),
                };
                format!(
                    "{{ name = \"{n}\", {grid}bounds = [{:?}, {:?}] }}",
                    b[0], b[1]
                )
            })
            .collect();
        s.push_str(&format!(
            "  {{ dof = {}, component = \"{component}\", parameters = [{}] }},\n",
            part["dof"],
            params.join(", ")
        ));
    }
    s.push_str("]\n");
    s
}

#[test]
fn combinations_rank_with_the_singles_and_the_best_is_a_plain_multi_component_study() {
    let v = run_file_json(PROBLEM, &[]);
    let ds = v["designs"].as_array().unwrap();
    for (i, d) in ds.iter().enumerate() {
        assert_eq!(d["rank"], i + 1);
    }
    let admissible: Vec<f64> = ds
        .iter()
        .take_while(|d| d["status"] == "admissible")
        .map(|d| f(&d["J"]))
        .collect();
    assert!(
        admissible.windows(2).all(|w| w[0] <= w[1]),
        "{admissible:?}"
    );
    let (singles, combos): (Vec<&Value>, Vec<&Value>) =
        ds.iter().partition(|d| d.get("components").is_none());
    assert_eq!(singles.len(), 6, "3 masses x 2 components");
    // the first three improving singles enter; pairs of them at distinct masses are combined
    let entering: Vec<&str> = singles
        .iter()
        .filter(|d| d["status"] == "admissible" && f(&d["J"]) < f(&d["J_baseline"]))
        .take(3)
        .map(|d| d["dof"].as_str().unwrap())
        .collect();
    let pairs = (0..entering.len())
        .flat_map(|a| (a + 1..entering.len()).map(move |b| (a, b)))
        .filter(|&(a, b)| entering[a] != entering[b])
        .count();
    assert!(pairs >= 1, "{entering:?}");
    assert_eq!(combos.len(), pairs, "{entering:?}");
    for c in &combos {
        let parts = c["components"].as_array().unwrap();
        assert_eq!(parts.len(), 2, "{c}");
        assert_ne!(parts[0]["dof"], parts[1]["dof"]);
        let joined = format!(
            "{}+{}",
            parts[0]["dof"].as_str().unwrap(),
            parts[1]["dof"].as_str().unwrap()
        );
        assert_eq!(c["dof"], joined.as_str());
        let names: Vec<String> = parts
            .iter()
            .flat_map(|p| {
                let dof = p["dof"].as_str().unwrap().to_string();
                p["parameters"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(move |n| format!("{dof}.{}", n.as_str().unwrap()))
            })
            .collect();
        let listed: Vec<String> = c["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_string())
            .collect();
        assert_eq!(listed, names);
        // each part's single is a ranked single with those optimum values
        for p in parts {
            assert!(
                singles.iter().any(|s| s["dof"] == p["dof"]
                    && s["component"] == p["component"]
                    && s["values"] == p["single_values"]),
                "{p}"
            );
        }
        if c["status"] == "admissible" {
            let over = &c["over_best_part"];
            let jb = f(&over["J"]);
            let best_single = parts
                .iter()
                .map(|p| {
                    let s = singles
                        .iter()
                        .find(|s| s["dof"] == p["dof"] && s["component"] == p["component"])
                        .unwrap();
                    f(&s["J"])
                })
                .fold(f64::INFINITY, f64::min);
            assert_eq!(jb, best_single);
            let gain = f(&over["further_reduction_pct"]);
            assert!(
                (gain - 100.0 * (jb - f(&c["J"])) / jb).abs() < 1e-9,
                "{over}"
            );
            // the sweep holds its best part alone at its single's optimum: never worse
            assert!(gain >= -1e-9, "{c}");
        }
    }
    let best = combos
        .iter()
        .find(|c| c["status"] == "admissible")
        .expect("an admissible combination");
    let (head, _) = texts();
    for grids in [true, false] {
        let p = temp_dir(&format!("combine_plain_{grids}")).join("p.toml");
        std::fs::write(&p, format!("{head}{}", plain_study(best, grids))).unwrap();
        let w = run_file_json(p.to_str().unwrap(), &[]);
        let o = &w["studies"][0]["optimum"];
        let (a, b) = (f(&best["J"]), f(&o["J"]));
        assert!(
            (a - b).abs() <= 1e-6 * a.abs(),
            "grids {grids}: combination {a} vs plain study {b}"
        );
        if grids {
            // the same study: the same optimum
            assert_eq!(best["values"], o["values"]);
            assert_eq!(best["study"], w["studies"][0]);
        }
    }
}

#[test]
fn the_report_says_what_each_combination_adds_over_its_best_part() {
    let out = temp_dir("combine_report");
    let o = run(&["run", PROBLEM, "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("Combinations: the best admissible singles"),
        "{md}"
    );
    assert!(md.contains("with its best part alone"), "{md}");
    assert!(md.contains("Components designed together"), "{md}");
}

#[test]
fn a_combining_exploration_is_identical_for_one_and_two_jobs() {
    let mut docs = Vec::new();
    for jobs in ["1", "2"] {
        let mut v = run_file_json(PROBLEM, &["--jobs", jobs]);
        v.as_object_mut().unwrap().remove("timing");
        docs.push(serde_json::to_string(&v).unwrap());
    }
    assert_eq!(docs[0], docs[1], "--jobs 1 and --jobs 2 differ");
}

#[test]
fn bad_combine_values_exit_2() {
    let (_, text) = texts();
    for (bad, needles) in [
        ("combine = 0", &["explore.combine", "[1, 3]"][..]),
        ("combine = 4", &["explore.combine", "[1, 3]"]),
        ("combine = \"two\"", &["combine"]),
    ] {
        let p = temp_dir("combine_bad").join("p.toml");
        std::fs::write(&p, text.replace("combine = 2", bad)).unwrap();
        let o = run(&["check", p.to_str().unwrap()]);
        assert_input_error(&o, needles);
    }
}
