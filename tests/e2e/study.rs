//! Steps 3-5 through the real binary: the paper's simulation study (section IV) against the
//! reference values of DESIGN.md and a scipy check, the physical pivot spring, the hardware
//! scenario shapes with N/A cells, and thread-count determinism.

use serde_json::Value;

use crate::common::*;

fn strip_timing(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("timing");
    v
}

#[test]
fn paper_simulation_study_reproduces_the_reference() {
    // the paper's own setting: J over the 4 s window, margins unconstrained
    let v = run_json(&[
        "run",
        "problems/paper-simulation-window.toml",
        "--json",
        "--no-write",
        "--quiet",
    ]);
    assert_eq!(v["problem"], "paper-simulation-window");
    let gain = &v["controller"]["gain"][0];
    for (i, w) in [-3.1623, -6.5988, 66.4903, 14.8010].iter().enumerate() {
        assert!((gain[i].as_f64().unwrap() - w).abs() < 1e-3);
    }
    let st = &v["studies"][0];
    assert_eq!(st["dof"], "pendulum");
    assert_eq!(st["baseline"]["class"], "spiral");
    let sweep = st["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 7);
    // RMS u falls with k (scipy reference: 1.857 at k = 0, 1.523 at 9, 1.379 at 18)
    let rms: Vec<f64> = sweep.iter().map(|r| r["rms_u"].as_f64().unwrap()).collect();
    assert!(rms.windows(2).all(|w| w[1] < w[0]), "{rms:?}");
    for (k, want) in [(0usize, 1.857), (3, 1.523), (6, 1.379)] {
        assert!(
            (rms[k] - want).abs() < 1.5e-3,
            "k index {k}: {} vs {want}",
            rms[k]
        );
    }
    // the class stays spiral over the sweep
    for r in sweep {
        assert_eq!(r["class"], "spiral", "{r}");
    }
    // the linearised loop loses stability at k = 17.52
    let b = st["stability_boundaries"].as_array().unwrap();
    assert_eq!(b.len(), 1);
    assert!((b[0].as_f64().unwrap() - 17.52).abs() < 0.01, "{b:?}");
    assert_eq!(sweep[6]["feasible"], false);
    // the optimum lies inside (0, 17.52) and improves on k = 0: over the window alone it sits
    // right at the stability boundary (today's pure finite-window result, issue 10)
    let opt = &st["optimum"];
    let k = opt["value"].as_f64().unwrap();
    assert!(k > 17.4 && k < 17.52, "{k}");
    assert!(opt["margins"]["decay_rate"].as_f64().unwrap() < 1e-3);
    let j0 = st["baseline"]["J"].as_f64().unwrap();
    assert!(opt["J"].as_f64().unwrap() < j0);
    assert!(opt["reduction_pct"].as_f64().unwrap() > 0.0);
    assert_eq!(opt["class"], "spiral");
    let range = st["acceptable_range"].as_array().unwrap();
    assert!(range[0].as_f64().unwrap() < 0.1 && range[1].as_f64().unwrap() <= 17.52);
    assert_eq!(st["verified"], true);
}

#[test]
fn physical_pivot_spring_boundary_is_near_m_g_l() {
    let v = run_json(&[
        "run",
        "problems/paper-simulation-physical.toml",
        "--json",
        "--no-write",
        "--quiet",
    ]);
    let st = &v["studies"][0];
    let b = st["stability_boundaries"][0].as_f64().unwrap();
    assert!((b - 2.06).abs() < 0.01, "{b}");
    let k = st["optimum"]["value"].as_f64().unwrap();
    assert!(k > 0.0 && k < b, "{k} vs {b}");
    assert_eq!(st["component"], "torsional_spring");
}

#[test]
fn scenario_shapes_give_na_cells_and_identical_results_for_any_thread_count() {
    let f = fixture("scenario_small.toml");
    let f = f.to_str().unwrap();
    let one = strip_timing(run_json(&[
        "run",
        f,
        "--json",
        "--no-write",
        "--quiet",
        "--jobs",
        "1",
    ]));
    let two = strip_timing(run_json(&[
        "run",
        f,
        "--json",
        "--no-write",
        "--quiet",
        "--jobs",
        "2",
    ]));
    assert_eq!(one, two, "results differ between 1 and 2 threads");
    let st = &one["studies"][0];
    let sweep = st["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 6);
    assert_eq!(sweep[0]["per_disturbance"].as_array().unwrap().len(), 4);
    // the stiffest pivot destabilises the fixed-gain loop: an N/A row (J null, failures counted)
    let last = &sweep[5];
    assert!(last["J"].is_null(), "{last}");
    assert_eq!(last["feasible"], false);
    // feasible rows carry numbers in every cell
    assert!(sweep[0]["J"].is_f64());
    for d in sweep[0]["per_disturbance"].as_array().unwrap() {
        assert_eq!(d["trials"], 3);
    }
}

#[test]
fn report_folder_is_complete_and_deterministic() {
    let a = temp_dir("report_a");
    let b = temp_dir("report_b");
    for d in [&a, &b] {
        let o = run(&["run", "--out", d.to_str().unwrap(), "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for f in [
        "report.md",
        "sweep.csv",
        "trials.csv",
        "cost_vs_p_0_pendulum.svg",
        "portrait_fit_0_pendulum.svg",
        "portraits_by_p_0_pendulum.svg",
    ] {
        let x = std::fs::read(a.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        let y = std::fs::read(b.join(f)).unwrap();
        assert_eq!(x, y, "{f} differs between identical runs");
    }
    let ra = strip_timing(
        serde_json::from_slice(&std::fs::read(a.join("result.json")).unwrap()).unwrap(),
    );
    let rb = strip_timing(
        serde_json::from_slice(&std::fs::read(b.join("result.json")).unwrap()).unwrap(),
    );
    assert_eq!(ra, rb);
    // no temporary files left behind
    let left: Vec<_> = std::fs::read_dir(&a)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(left.is_empty());
}

#[test]
fn changing_only_the_cost_reuses_the_cached_simulations() {
    let d = temp_dir("cache");
    let cache = d.join("cache");
    let text = std::fs::read_to_string(root().join("problems/paper-simulation.toml")).unwrap();
    let p1 = d.join("a.toml");
    std::fs::write(&p1, &text).unwrap();
    // the sweep only (the search's path depends on the cost, so it may visit other points)
    let first = run_json(&[
        "run",
        p1.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
        "--until",
        "suggest",
        "--cache",
        cache.to_str().unwrap(),
    ]);
    assert!(first["timing"]["trials_simulated"].as_f64().unwrap() > 0.0);
    // new cost weights only
    let p2 = d.join("b.toml");
    std::fs::write(
        &p2,
        text.replace("input_weight = 1.0", "input_weight = 3.0"),
    )
    .unwrap();
    let second = run_json(&[
        "run",
        p2.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
        "--until",
        "suggest",
        "--cache",
        cache.to_str().unwrap(),
    ]);
    assert_eq!(
        second["timing"]["trials_simulated"].as_f64().unwrap(),
        0.0,
        "{}",
        second["timing"]
    );
    assert!(second["timing"]["trials_reused"].as_f64().unwrap() > 0.0);
    // and the cost did change
    let j = |v: &Value| v["studies"][0]["baseline"]["J"].as_f64().unwrap();
    assert!((j(&first) - j(&second)).abs() > 1e-6 * j(&first));
}

#[test]
fn two_parameter_search_uses_the_trust_region_qp_and_codesign_mode_reports_both() {
    let f = fixture("two_parameters.toml");
    let v = run_json(&[
        "run",
        f.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
    ]);
    let st = &v["studies"][0];
    assert_eq!(st["parameter"], "k,c");
    let sweep = st["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 9, "3 x 3 grid");
    let best_grid = sweep
        .iter()
        .filter(|r| r["feasible"] == true && r["class_preserved"] == true)
        .map(|r| r["J"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    let opt = &st["optimum"];
    assert!(
        opt["method"].as_str().unwrap().contains("clarabel"),
        "{opt}"
    );
    let j = opt["J"].as_f64().unwrap();
    assert!(j <= best_grid + 1e-12, "{j} vs grid {best_grid}");
    let vals = opt["values"].as_array().unwrap();
    assert!((0.0..=8.0).contains(&vals[0].as_f64().unwrap()));
    assert!((0.0..=2.0).contains(&vals[1].as_f64().unwrap()));
    assert_eq!(st["verified"], true);
    // co-design: at k = c = 0 the re-designed LQR is the original one, so J is the same
    let r0 = &sweep[0];
    assert_eq!(r0["values"], serde_json::json!([0.0, 0.0]));
    let (j0, jc) = (
        r0["J"].as_f64().unwrap(),
        r0["j_codesign"].as_f64().unwrap(),
    );
    assert!((j0 - jc).abs() < 1e-9 * j0, "{j0} vs {jc}");
    assert!(opt["j_codesign"].is_f64());
}
