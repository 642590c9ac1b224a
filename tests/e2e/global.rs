//! The global search over the bounds (issue 22) through the real binary: the paper's co-design
//! case against an independent scipy computation (`tests/reference/paper_codesign.py`), the
//! shipped default against a dense scan by the same tool, the evaluation budget, thread-count
//! determinism, `global = false` keeping the bracketed search, and bad `search` keys.

use serde_json::Value;

use crate::common::*;

fn study(path: &str) -> Value {
    let mut v = run_json(&["run", path, "--json", "--no-write", "--quiet"]);
    v["studies"][0].take()
}

const GRID: &str = "grid = [0.0, 3.0, 6.0, 9.0, 12.0, 15.0, 18.0], bounds = [0.0, 30.0] }";

/// Tolerance on J against the exact x0'P x0 of the reference (issue 22's "Done when").
const J_REL: f64 = 1e-4;

#[test]
fn the_codesign_case_finds_the_second_interval_and_the_reference_optimum() {
    let reference: Value = serde_json::from_slice(
        &std::fs::read(root().join("tests/reference/paper_codesign.json")).unwrap(),
    )
    .unwrap();
    let st = study("problems/paper-simulation-codesign.toml");
    let opt = &st["optimum"];
    let (k, j) = (f(&opt["value"]), f(&opt["J"]));
    let (k_ref, j_ref) = (f(&reference["k_opt"]), f(&reference["J_opt"]));
    assert!((k - k_ref).abs() <= 0.01, "k {k} vs {k_ref}");
    assert!((j - j_ref).abs() <= J_REL * j_ref, "J {j} vs {j_ref}");
    assert_eq!(st["verified"], true);
    // two regions, each end within the tolerance (1e-3 of the width) of scipy's decay-rate
    // boundaries, bounded by the rule the reference names
    let regions = st["regions"].as_array().unwrap();
    let intervals = reference["intervals"].as_array().unwrap();
    assert_eq!(regions.len(), intervals.len(), "{regions:?}");
    let tol = 1e-3 * 30.0;
    for (r, iv) in regions.iter().zip(intervals) {
        for e in 0..2 {
            let got = f(&r[if e == 0 { "lo" } else { "hi" }][0]);
            let want = f(&iv[e]);
            assert!((got - want).abs() <= tol, "end {e}: {got} vs {want}");
            // the end lies inside the admissible set: refined from the inside
            let inside = if e == 0 { got >= want } else { got <= want };
            let at_bound = want == 0.0 || want == 30.0;
            assert!(inside || at_bound, "end {e}: {got} vs {want}");
            let limit = r["limits"][e].as_str().unwrap();
            let expected = if at_bound { "bounds" } else { "min_decay_rate" };
            assert_eq!(limit, expected, "{r}");
        }
        assert_eq!(r["admissible"], true);
    }
    // the winner is the second region's best, and the admissible interval is that region
    assert_eq!(regions[1]["best"][0], opt["value"]);
    assert_eq!(st["admissible_interval"][0], regions[1]["lo"][0]);
    // every evaluated point reported once, with how far it was judged
    let pts = st["search_points"].as_array().unwrap();
    for p in pts {
        let d = p["depth"].as_str().unwrap();
        assert!(["linear", "simulated", "classified"].contains(&d), "{p}");
        assert_eq!(p["J"].is_null(), d == "linear", "{p}");
    }
    let n = pts.len();
    let mut xs: Vec<f64> = pts.iter().map(|p| f(&p["values"][0])).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    assert_eq!(xs.len(), n, "each candidate once");
    assert!(f(&st["classifications"]) < f(&st["evaluations"]));

    // bracketed inside the grid only, the search stops at the first interval's edge (17.13)
    let p = variant(
        "global_codesign_bracketed",
        "paper-simulation-codesign.toml",
        &[(GRID, &format!("{GRID}\nsearch = {{ global = false }}"))],
    );
    let st = study(p.to_str().unwrap());
    let k_local = f(&st["optimum"]["value"]);
    assert!((k_local - 17.14).abs() < 0.05, "{k_local}");
    assert!(f(&st["optimum"]["J"]) > 2.0 * j_ref);
    assert_eq!(st["regions"], serde_json::json!([]));
}

#[test]
fn the_default_optimum_is_no_worse_than_a_dense_scan_within_twice_the_budget() {
    let st = study("problems/paper-simulation.toml");
    let opt = &st["optimum"];
    let j = f(&opt["J"]);
    // the bracketed search evaluates 15 candidates on this problem (global = false below)
    assert!(f(&st["evaluations"]) <= 30.0, "{}", st["evaluations"]);
    let [a, b] = [
        f(&st["admissible_interval"][0]),
        f(&st["admissible_interval"][1]),
    ];
    assert!(a == 0.0 && (b - 9.0).abs() < 0.1, "[{a}, {b}]");
    // the same tool's J on every 0.02 of the admissible interval (a grid-only sweep)
    let n = ((b - a) / 0.02).floor() as usize;
    let grid: Vec<String> = (0..=n)
        .map(|i| format!("{:.2}", a + 0.02 * i as f64))
        .collect();
    let p = variant(
        "global_dense_scan",
        "paper-simulation.toml",
        &[(
            GRID,
            &format!(
                "grid = [{}], bounds = [0.0, 30.0] }}\nsearch = {{ method = \"grid\" }}",
                grid.join(", ")
            ),
        )],
    );
    let scan = study(p.to_str().unwrap());
    let rows = scan["sweep"].as_array().unwrap();
    assert_eq!(rows.len(), n + 1);
    let best = rows
        .iter()
        .filter(|r| r["admissible"] == true)
        .map(|r| f(&r["J"]))
        .fold(f64::INFINITY, f64::min);
    assert!(best.is_finite());
    assert!(
        j <= best * (1.0 + 1e-4),
        "optimum J {j} vs dense scan {best}"
    );
}

#[test]
fn global_results_are_identical_for_any_thread_count() {
    let mut outs = Vec::new();
    for jobs in ["1", "2"] {
        let mut v = run_json(&[
            "run",
            "problems/paper-simulation-codesign.toml",
            "--json",
            "--no-write",
            "--quiet",
            "--jobs",
            jobs,
        ]);
        v.as_object_mut().unwrap().remove("timing");
        outs.push(v);
    }
    assert_eq!(outs[0], outs[1]);
}

#[test]
fn global_false_keeps_the_bracketed_search() {
    // the shipped default before the global phase (reports/paper-simulation before it): Brent
    // inside [0, 9.0126] from the grid's 6
    let p = variant(
        "global_false_default",
        "paper-simulation.toml",
        &[(GRID, &format!("{GRID}\nsearch = {{ global = false }}"))],
    );
    let st = study(p.to_str().unwrap());
    let opt = &st["optimum"];
    assert!(
        (f(&opt["value"]) - 6.082021539229284).abs() <= 1e-9,
        "{opt}"
    );
    assert!(
        (f(&opt["J"]) - 17.12410706775821).abs() <= 1e-9 * 17.12,
        "{opt}"
    );
    assert_eq!(opt["method"], "brent (converged, 6 evaluations)");
    assert_eq!(st["evaluations"], 15);
    assert_eq!(st["regions"], serde_json::json!([]));
}

#[test]
fn bad_search_keys_exit_2_naming_the_key() {
    for (search, needles) in [
        ("{ samples = 0 }", &["study[0].search.samples"][..]),
        ("{ samples = 5000 }", &["study[0].search.samples", "4096"]),
        ("{ sample = 16 }", &["sample"]),
        ("{ global = \"yes\" }", &["global"]),
    ] {
        let p = variant(
            "global_bad_keys",
            "paper-simulation.toml",
            &[(GRID, &format!("{GRID}\nsearch = {search}"))],
        );
        let o = run(&["check", p.to_str().unwrap()]);
        assert_input_error(&o, needles);
    }
}
