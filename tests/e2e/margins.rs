//! Steps 4-5 with an optimum a control engineer would build (issue 10): margins in the result,
//! the exact infinite-horizon J, constraints as data, the paper's Fig 3 shape, co-design as an
//! objective, and bad constraint input.

use serde_json::Value;

use crate::common::*;

#[test]
fn the_default_optimum_is_interior_with_margin_and_j_has_the_fig_3_shape() {
    let v = run_json(&["run", "--json", "--no-write", "--quiet"]);
    let st = &v["studies"][0];
    let sweep = st["sweep"].as_array().unwrap();
    // every row carries its margins; decay_rate is minus the spectral abscissa
    for r in sweep {
        let m = &r["margins"];
        let sa = r["spectral_abscissa"].as_f64().unwrap();
        assert!(
            (m["decay_rate"].as_f64().unwrap() + sa).abs() <= 1e-6,
            "{r}"
        );
        for key in ["gain_margin_db", "phase_margin_deg", "delay_margin_s"] {
            assert!(m.get(key).is_some(), "{key} missing: {m}");
        }
    }
    // J over the grid k = 0, 3, ..., 18 falls, then rises after a threshold (Fig 3)
    let j: Vec<f64> = sweep.iter().filter_map(|r| r["J"].as_f64()).collect();
    let imin = (0..j.len()).min_by(|&a, &b| j[a].total_cmp(&j[b])).unwrap();
    assert!(imin > 0 && imin + 1 < j.len(), "no interior minimum: {j:?}");
    assert!(j[..=imin].windows(2).all(|w| w[1] < w[0]), "{j:?}");
    assert!(j[imin..].windows(2).all(|w| w[1] > w[0]), "{j:?}");
    // the optimum is interior (no constraint active) with margin
    let opt = &st["optimum"];
    assert!(opt["active_constraint"].is_null(), "{opt}");
    let m = &opt["margins"];
    assert!(m["decay_rate"].as_f64().unwrap() >= 0.05, "{m}");
    assert!(m["gain_margin_db"].as_f64().unwrap() >= 6.0);
    assert!(m["phase_margin_deg"].as_f64().unwrap() >= 30.0);
    assert_eq!(st["verified"], true);
    // the LQR's guaranteed margins at the baseline: unbounded up, >= 6 dB down, >= 60 degrees
    let b = &st["baseline"]["margins"]["channels"][0];
    assert_eq!(b["gain_up_db"], "inf");
    assert!(b["gain_down_db"].as_f64().unwrap() >= 6.0 - 1e-6);
    assert!(b["phase_margin_deg"].as_f64().unwrap() >= 60.0 - 1e-6);
    // the summary says what bounds the design
    let o = run(&["run", "--no-write", "--quiet"]);
    let text = stdout(&o);
    assert!(text.contains("at the optimum: decay rate"), "{text}");
    assert!(text.contains("constraints: decay rate >="), "{text}");
}

#[test]
fn the_physical_pivot_spring_keeps_its_margin() {
    let v = run_json(&[
        "run",
        "problems/paper-simulation-physical.toml",
        "--json",
        "--no-write",
        "--quiet",
    ]);
    let opt = &v["studies"][0]["optimum"];
    assert!(
        opt["margins"]["decay_rate"].as_f64().unwrap() >= 0.05,
        "{opt}"
    );
}

#[test]
fn the_infinite_horizon_j_equals_x0_p_x0() {
    // eta = 0, the 4 s window plus the exact tail: x0' P x0 of the Lyapunov equation (scipy)
    let p = variant(
        "infinite_horizon",
        "paper-simulation-window.toml",
        &[(
            "horizon = \"simulation\"       # the 4 s window only",
            "horizon = \"infinite\"",
        )],
    );
    let v = run_json(&[
        "run",
        p.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
    ]);
    let reference: Value = serde_json::from_slice(
        &std::fs::read(root().join("tests/reference/paper_lyapunov.json")).unwrap(),
    )
    .unwrap();
    let sweep = v["studies"][0]["sweep"].as_array().unwrap();
    let mut checked = 0;
    for r in sweep {
        let k = r["value"].as_f64().unwrap();
        let Some(want) = reference.get(format!("{k:.1}")) else {
            continue;
        };
        let j = r["J"].as_f64().unwrap();
        let w = want["J_inf"].as_f64().unwrap();
        assert!((j - w).abs() <= 1e-3 * w, "k = {k}: J = {j}, x0'Px0 = {w}");
        assert_eq!(r["J_infinite"], r["J"]);
        // the reference uses the gain rounded to 6 digits, the run the exact LQR design
        let sa = want["spectral_abscissa"].as_f64().unwrap();
        assert!((r["margins"]["decay_rate"].as_f64().unwrap() + sa).abs() < 1e-4 * sa.abs());
        checked += 1;
    }
    assert_eq!(checked, 6);
    // k = 18 is unstable: its J is N/A with the reason
    let last = sweep.last().unwrap();
    assert!(last["J"].is_null());
    assert!(
        last["violation"].as_str().unwrap().contains("unstable"),
        "{last}"
    );
}

#[test]
fn a_decay_constraint_bounds_the_search_and_is_reported_active() {
    let p = variant(
        "decay_constraint",
        "paper-simulation.toml",
        &[(
            "[[study]]",
            "[constraints]\nmin_decay_rate = 0.6\n\n[[study]]",
        )],
    );
    let st = run_json(&[
        "run",
        p.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
    ])["studies"][0]
        .clone();
    assert_eq!(st["constraints"]["min_decay_rate"], 0.6);
    let opt = &st["optimum"];
    let decay = opt["margins"]["decay_rate"].as_f64().unwrap();
    assert!((0.6..0.61).contains(&decay), "{opt}");
    assert_eq!(opt["active_constraint"], "min_decay_rate", "{opt}");
    assert_eq!(st["admissible_interval_limits"][1], "min_decay_rate");
    // the admissible interval ends at the decay boundary
    let b = st["decay_boundaries"][0].as_f64().unwrap();
    let hi = st["admissible_interval"][1].as_f64().unwrap();
    assert!((hi - b).abs() < 0.05, "{hi} vs {b}");
    // rows beyond it are marked
    for r in st["sweep"].as_array().unwrap() {
        let d = r["margins"]["decay_rate"].as_f64().unwrap();
        assert_eq!(r["admissible"], d >= 0.6, "{r}");
    }
}

#[test]
fn codesign_as_objective_reports_both_optima() {
    let p = variant(
        "codesign_objective",
        "paper-simulation-window.toml",
        &[(
            "parameter = { name = \"k\", grid = [0.0, 3.0, 6.0, 9.0, 12.0, 15.0, 18.0], bounds = [0.0, 30.0] }",
            "parameter = { name = \"k\", grid = [0.0, 3.0, 6.0, 9.0, 12.0, 15.0, 18.0], bounds = [0.0, 30.0] }\nobjective = \"codesign\"",
        )],
    );
    let st = run_json(&[
        "run",
        p.to_str().unwrap(),
        "--json",
        "--no-write",
        "--quiet",
    ])["studies"][0]
        .clone();
    assert_eq!(st["objective"], "codesign");
    // the search minimises the co-design J: the rows' J is the re-designed loop's
    for r in st["sweep"].as_array().unwrap() {
        assert_eq!(r["J"], r["j_codesign"], "{r}");
    }
    // the exact window integral at k = 9 with the LQR re-designed, and its gradient
    // (tests/reference/exact_cost.py, scipy: x0' (P - e^{Acl' T} P e^{Acl T}) x0)
    let r9 = &st["sweep"][3];
    let (j9, dj9) = (7.23271184444453, -0.7349717010951551);
    assert!((r9["J"].as_f64().unwrap() - j9).abs() < 1e-8 * j9, "{r9}");
    let g9 = r9["gradient"]["k"].as_f64().unwrap();
    assert!((g9 - dj9).abs() < 1e-5 * dj9.abs(), "{r9}");
    let fixed = &st["fixed_gain_optimum"];
    let opt = &st["optimum"];
    assert!(fixed["J"].is_f64() && opt["J"].is_f64());
    assert_ne!(fixed["value"], opt["value"]);
    // with the LQR re-designed the spring stays admissible far beyond the fixed gain's boundary
    assert!(opt["value"].as_f64().unwrap() > 17.52, "{opt}");
    assert_eq!(st["verified"], true, "{}", st["verification"]);
}

#[test]
fn bad_constraints_and_horizons_exit_2_naming_the_key() {
    for (name, edit, key) in [
        (
            "neg_decay",
            (
                "[[study]]",
                "[constraints]\nmin_decay_rate = -1.0\n\n[[study]]",
            ),
            "constraints.min_decay_rate",
        ),
        (
            "nan_margin",
            (
                "[[study]]",
                "[constraints]\nmin_phase_margin_deg = nan\n\n[[study]]",
            ),
            "constraints.min_phase_margin_deg",
        ),
        (
            "unknown_key",
            ("[[study]]", "[constraints]\nmin_decay = 1.0\n\n[[study]]"),
            "constraints",
        ),
        (
            "forever",
            ("horizon = \"infinite\"", "horizon = \"forever\""),
            "cost.horizon",
        ),
        (
            "study_constraint",
            (
                "bounds = [0.0, 30.0] }",
                "bounds = [0.0, 30.0] }\nconstraints = { min_gain_margin_db = -3.0 }",
            ),
            "study[0].constraints.min_gain_margin_db",
        ),
    ] {
        let p = variant(name, "paper-simulation.toml", &[edit]);
        let o = run(&["check", p.to_str().unwrap()]);
        assert_input_error(&o, &[key]);
    }
}
