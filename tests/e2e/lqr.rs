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

fn matrix(v: &serde_json::Value) -> Vec<Vec<f64>> {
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

/// Relative Frobenius distance of `a` from `b`.
fn rel(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    let (mut d, mut n) = (0.0, 0.0);
    for (ra, rb) in a.iter().zip(b) {
        assert_eq!(ra.len(), rb.len());
        for (x, y) in ra.iter().zip(rb) {
            d += (x - y) * (x - y);
            n += y * y;
        }
    }
    (d / n).sqrt()
}

#[test]
fn large_carex_cases_match_scipy() {
    // CAREX 15 (l = 20: 39 states, 20 inputs) and CAREX 16 (n = 64: 64 states, 64 inputs),
    // past the 16 channels the simulator once had; references from scipy's
    // solve_continuous_are (tests/fixtures/care/make_care.py)
    let reference: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixture("care/care_reference.json")).unwrap())
            .unwrap();
    for case in ["carex15_39x20", "carex16_64x64"] {
        let want = &reference[case];
        let file = fixture(&format!("care/{case}.toml"));
        let v = json(&run(&["lqr", file.to_str().unwrap(), "--json"]));
        let x = matrix(&v["X"]);
        let (n, m) = (
            want["states"].as_u64().unwrap() as usize,
            want["inputs"].as_u64().unwrap() as usize,
        );
        assert_eq!((x.len(), matrix(&v["K"]).len()), (n, m), "{case}");
        let residual = v["residual_rel"].as_f64().unwrap();
        assert!(residual <= 1e-10, "{case}: residual {residual:e}");
        assert_eq!(v["ill_conditioned"], false, "{case}");
        let dx = rel(&x, &matrix(&want["x"]));
        assert!(dx <= 1e-10, "{case}: X off scipy's by {dx:e}");
        let ev = matrix(&v["closed_loop_eigenvalues"]);
        let re = want["eigenvalues_re"].as_array().unwrap();
        let im = want["eigenvalues_im"].as_array().unwrap();
        assert_eq!(ev.len(), n, "{case}");
        let mut got: Vec<(f64, f64)> = ev.iter().map(|e| (e[0], e[1])).collect();
        got.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        for (i, (g, (r, m))) in got.iter().zip(re.iter().zip(im)).enumerate() {
            let (r, m) = (r.as_f64().unwrap(), m.as_f64().unwrap());
            let d = ((g.0 - r).powi(2) + (g.1 - m).powi(2)).sqrt();
            assert!(
                d <= 1e-8 * (1.0 + r.abs()),
                "{case} eigenvalue {i}: {g:?} vs {r} {m}"
            );
            assert!(g.0 < 0.0, "{case}: not stabilising");
        }
    }
}
