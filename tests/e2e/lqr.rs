//! `codesign lqr` on the minimal file of the foundation issue and on the paper's system.

use crate::common::*;

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "stderr: {}", stderr(o));
    serde_json::from_str(&stdout(o)).expect("valid JSON")
}

#[test]
fn minimal_file_double_integrator_closed_form() {
    // Q = I, R = 1: X = [[sqrt3, 1], [1, sqrt3]], K = [1, sqrt3]
    for f in ["lqr_minimal.toml", "lqr_minimal_flat.toml"] {
        let o = run(&["lqr", fixture(f).to_str().unwrap(), "--json"]);
        let v = json(&o);
        let k = &v["K"][0];
        assert!((k[0].as_f64().unwrap() - 1.0).abs() < 1e-9, "{v}");
        assert!((k[1].as_f64().unwrap() - 3f64.sqrt()).abs() < 1e-9, "{v}");
        let x = &v["X"];
        assert!((x[0][0].as_f64().unwrap() - 3f64.sqrt()).abs() < 1e-9);
        assert!((x[0][1].as_f64().unwrap() - 1.0).abs() < 1e-9);
        assert!(v["residual_rel"].as_f64().unwrap() < 1e-12);
        let ev = v["closed_loop_eigenvalues"].as_array().unwrap();
        assert_eq!(ev.len(), 2);
        for e in ev {
            assert!(e[0].as_f64().unwrap() < 0.0);
        }
    }
}

#[test]
fn paper_gain_with_r_point_one() {
    let o = run(&["lqr", "problems/paper-simulation.toml", "--json"]);
    let v = json(&o);
    let want = [-3.1623, -6.5988, 66.4903, 14.8010];
    for (i, w) in want.iter().enumerate() {
        let k = v["K"][0][i].as_f64().unwrap();
        assert!((k - w).abs() < 1e-3, "K[{i}] = {k}, expected {w}");
    }
}

#[test]
fn human_output_names_the_pieces() {
    let o = run(&["lqr", fixture("lqr_minimal.toml").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    for needle in [
        "K (1x2)",
        "X (2x2)",
        "closed-loop eigenvalues",
        "relative residual",
    ] {
        assert!(s.contains(needle), "{s}");
    }
}
