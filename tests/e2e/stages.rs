//! The study as stages: `--until` stops after every stage it names, a verification that can
//! fail, the one validation phase (component bounds), and the content-addressed cache.

use serde_json::Value;

use crate::common::*;

fn until(stage: &str) -> Value {
    let v = run_json(&["run", "--json", "--no-write", "--quiet", "--until", stage]);
    v["studies"][0].clone()
}

#[test]
fn until_stops_after_each_stage() {
    let sim = until("simulate");
    assert!(sim["baseline"]["J"].is_f64());
    assert_eq!(sim["baseline"]["portraits"], serde_json::json!([]));
    let por = until("portrait");
    let p = &por["baseline"]["portraits"][0];
    assert_eq!(p["samples"], 2001);
    assert_eq!(p["trials"], 1);
    assert!((p["q_peak"].as_f64().unwrap() - 0.2).abs() < 1e-12, "{p}");
    assert!(por["baseline"]["costs"].as_object().unwrap().is_empty());
    let fit = until("fit");
    assert_eq!(fit["baseline"]["costs"].as_object().unwrap().len(), 6);
    assert!(fit["baseline"]["class"].is_null() && fit["baseline"]["rule"].is_null());
    let cls = until("classify");
    assert_eq!(cls["baseline"]["class"], "spiral");
    assert_eq!(cls["suggestions"], serde_json::json!([]));
    let sug = until("suggest");
    assert_eq!(sug["suggestions"][0]["component"], "torsional_spring");
    assert_eq!(sug["optimum"]["method"], "grid");
    assert!(sug["admissible_interval"].is_null());
    let opt = until("optimise");
    assert_ne!(opt["optimum"]["method"], "grid");
    assert!(opt["admissible_interval"].is_array());
    assert!(opt["verification"].is_null() && opt["verified"] == false);
    let ver = until("verify");
    assert_eq!(ver["verified"], true, "{}", ver["verification"]);
    // each stage keeps what the ones before it found
    for (a, b) in [(&sim, &por), (&por, &fit), (&cls, &sug), (&opt, &ver)] {
        assert_eq!(a["baseline"]["J"], b["baseline"]["J"]);
        assert_eq!(a["sweep"].as_array().unwrap().len(), 7);
    }
    assert_eq!(opt["optimum"], ver["optimum"]);
}

#[test]
fn verification_checks_fresh_simulations() {
    let st = &run_json(&["run", "--json", "--no-write", "--quiet"])["studies"][0];
    let v = &st["verification"];
    assert_eq!(st["verified"], true, "{v}");
    let j = st["optimum"]["J"].as_f64().unwrap();
    // re-simulated without the cache: the same numbers
    assert!(v["resimulation_rel_diff"].as_f64().unwrap() <= 1e-9, "{v}");
    assert!((v["J_resimulated"].as_f64().unwrap() - j).abs() <= 1e-9 * j);
    // a second integration route (Dormand-Prince against the exact discretisation)
    assert!(
        v["integration"]["route"]
            .as_str()
            .unwrap()
            .starts_with("dopri5")
    );
    assert!(v["integration"]["rel_diff"].as_f64().unwrap() < 1e-6, "{v}");
}

#[test]
fn an_optimum_that_holds_only_on_the_searchs_noise_fails_verification() {
    let f = fixture("verify_noise_fluke.toml");
    let st = &run_json(&[
        "run",
        f.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
    ])["studies"][0];
    let opt = &st["optimum"];
    // in sample, the search found an improvement...
    assert!(opt["reduction_pct"].as_f64().unwrap() > 0.0, "{opt}");
    // ...which fresh noise seeds (twice the trials) do not confirm
    let v = &st["verification"];
    assert_eq!(st["verified"], false, "{v}");
    assert_eq!(v["out_of_sample"]["trials"], 2);
    let (jo, jb) = (
        v["out_of_sample"]["J"].as_f64().unwrap(),
        v["out_of_sample"]["J_baseline"].as_f64().unwrap(),
    );
    assert!(jo >= jb, "{v}");
    let why = v["failures"][0].as_str().unwrap();
    assert!(why.contains("out of sample"), "{why}");
    // the re-simulation itself agrees: only the out-of-sample check fails
    assert!(v["resimulation_rel_diff"].as_f64().unwrap() <= 1e-9);
}

#[test]
fn grid_or_bounds_outside_the_components_bounds_exit_2_naming_the_key() {
    let text = std::fs::read_to_string(root().join("problems/starter.toml")).unwrap();
    let d = temp_dir("component_bounds");
    for (old, new, key) in [
        (
            "grid = [0.0, 1.0, 2.0, 4.0, 8.0], bounds = [0.0, 20.0]",
            "grid = [0.0, 2.0, 4000.0, 20000.0], bounds = [0.0, 20000.0]",
            "study[0].parameter.grid",
        ),
        (
            "grid = [0.0, 1.0, 2.0, 4.0, 8.0], bounds = [0.0, 20.0]",
            "grid = [0.0, 1.0, 2.0], bounds = [0.0, 20000.0]",
            "study[0].parameter.bounds",
        ),
        (
            "grid = [0.0, 1.0, 2.0, 4.0, 8.0], bounds = [0.0, 20.0]",
            "grid = [-1.0, 1.0, 2.0]",
            "study[0].parameter.grid",
        ),
    ] {
        assert!(text.contains(old));
        let p = d.join("p.toml");
        std::fs::write(&p, text.replace(old, new)).unwrap();
        for cmd in ["check", "run"] {
            let o = run(
                &[cmd, p.to_str().unwrap(), "--no-write"][..if cmd == "check" { 2 } else { 3 }]
            );
            assert_input_error(&o, &[key, "linear_spring", "[0, 10000]"]);
        }
    }
}

#[test]
fn a_corrupt_cache_record_is_recomputed_not_trusted() {
    let d = temp_dir("cache_corrupt");
    let cache = d.join("cache");
    let args = |c: &std::path::Path| {
        vec![
            "run".to_string(),
            "--json".into(),
            "--no-write".into(),
            "--quiet".into(),
            "--cache".into(),
            c.to_str().unwrap().to_string(),
        ]
    };
    let a: Vec<String> = args(&cache);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    let first = run_json(&a);
    let files: Vec<_> = std::fs::read_dir(&cache).unwrap().flatten().collect();
    assert!(!files.is_empty());
    for f in &files {
        let mut b = std::fs::read(f.path()).unwrap();
        let mid = b.len() / 2;
        b[mid] ^= 0x5a;
        std::fs::write(f.path(), b).unwrap();
    }
    let second = run_json(&a);
    let t = &second["timing"];
    assert_eq!(
        t["cache_records_rejected"].as_f64().unwrap() as usize,
        files.len(),
        "{t}"
    );
    assert!(t["trials_simulated"].as_f64().unwrap() > 0.0, "{t}");
    assert_eq!(first["studies"], second["studies"]);
}
