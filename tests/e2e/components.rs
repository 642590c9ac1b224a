//! `codesign components`: the component library (step 3) and its ranking for a class.

use crate::common::{assert_input_error, fixture, run, stdout, temp_dir};

fn json(args: &[&str]) -> serde_json::Value {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        crate::common::stderr(&o)
    );
    serde_json::from_str(&stdout(&o))
        .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {}", stdout(&o)))
}

fn names(v: &serde_json::Value, list: &str, key: &str) -> Vec<String> {
    v[list]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c[key].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn lists_the_embedded_library_with_units_bounds_and_classes() {
    let o = run(&["components"]);
    assert!(o.status.success());
    let out = stdout(&o);
    for needle in [
        "torsional_spring",
        "k = 1 N m/rad in [0, 100]",
        "rotary_damper",
        "node, improper, star",
        "magnet_repelling",
        "negative_stiffness",
        "(law k = -1 k)",
        "capacitor",
        "electrical",
        "components (embedded library)",
    ] {
        assert!(out.contains(needle), "lacks {needle:?}:\n{out}");
    }
}

#[test]
fn json_lists_every_component_with_its_law() {
    let v = json(&["components", "--json"]);
    let comps = v["components"].as_array().unwrap();
    assert!(comps.len() >= 16);
    for c in comps {
        assert!(!c["classes"].as_array().unwrap().is_empty(), "{c}");
        assert!(!c["parameters"].as_array().unwrap().is_empty(), "{c}");
        assert_eq!(c["law"], c["default_law"]["law"], "{c}");
        for p in c["parameters"].as_array().unwrap() {
            let (lo, hi, d) = (
                p["bounds"][0].as_f64().unwrap(),
                p["bounds"][1].as_f64().unwrap(),
                p["default"].as_f64().unwrap(),
            );
            assert!(lo < hi && lo <= d && d <= hi, "{c}");
            assert!(!p["unit"].as_str().unwrap().is_empty());
        }
    }
    let neg = comps
        .iter()
        .find(|c| c["name"] == "negative_stiffness")
        .unwrap();
    assert_eq!(neg["parameters"][0]["scale"], -1.0);
    assert_eq!(neg["default_law"]["k"], -5.0);
}

#[test]
fn ranks_the_torsional_spring_first_for_a_spiral_at_an_angular_dof() {
    let v = json(&["components", "--class", "spiral", "--angular", "--json"]);
    assert_eq!(v["class"], "spiral");
    assert_eq!(v["angular"], true);
    let n = names(&v, "suggestions", "component");
    assert_eq!(n[0], "torsional_spring");
    assert!(
        n.iter().position(|c| c == "linear_spring").unwrap()
            > n.iter()
                .position(|c| c == "visco_elastic_rotational")
                .unwrap()
    );
    assert!(
        !n.iter()
            .any(|c| c.contains("damper") || c.contains("negative")),
        "{n:?}"
    );
    let scores: Vec<f64> = v["suggestions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["score"].as_f64().unwrap())
        .collect();
    assert!(scores.windows(2).all(|w| w[0] >= w[1]), "{scores:?}");

    let t = stdout(&run(&["components", "--class", "spiral", "--angular"]));
    assert!(
        t.contains("Components for the spiral class at an angular DoF"),
        "{t}"
    );
    let first = t.lines().nth(2).unwrap();
    assert!(
        first.starts_with('1') && first.contains("torsional_spring"),
        "{t}"
    );
}

#[test]
fn a_saddle_asks_for_negative_stiffness_or_a_repelling_magnet() {
    let v = json(&["components", "--class", "saddle", "--json"]);
    assert_eq!(v["angular"], false);
    assert_eq!(
        names(&v, "suggestions", "component")[..2],
        ["negative_stiffness", "magnet_repelling"]
    );
}

#[test]
fn a_user_library_adds_and_replaces_components() {
    let lib = fixture("components_extension.toml");
    let lib = lib.to_str().unwrap();
    let t = stdout(&run(&["components", "--library", lib]));
    assert!(t.contains("eddy_current_damper"), "{t}");
    let spring = t
        .lines()
        .find(|l| l.starts_with("torsional_spring "))
        .unwrap();
    assert!(spring.ends_with("k = 9 N m/rad in [0, 30]"), "{t}");
    assert_eq!(
        t.lines()
            .filter(|l| l.starts_with("torsional_spring "))
            .count(),
        1,
        "{t}"
    );
    assert!(t.contains("(1 added, 1 replaced)"), "{t}");

    let v = json(&["components", "--library", lib, "--json"]);
    let comps = v["components"].as_array().unwrap();
    let spring = comps
        .iter()
        .find(|c| c["name"] == "torsional_spring")
        .unwrap();
    assert_eq!(spring["source"], lib);
    assert_eq!(
        comps
            .iter()
            .filter(|c| c["name"] == "torsional_spring")
            .count(),
        1
    );

    let r = json(&[
        "components",
        "--library",
        lib,
        "--class",
        "node",
        "--angular",
        "--json",
    ]);
    let n = names(&r, "suggestions", "component");
    // both rotational dampers with one parameter: ties broken by name
    assert_eq!(n[..2], ["eddy_current_damper", "rotary_damper"]);
}

#[test]
fn a_malformed_library_is_an_input_error_naming_file_component_and_key() {
    let lib = fixture("components_malformed.toml");
    let o = run(&["components", "--library", lib.to_str().unwrap()]);
    assert_input_error(
        &o,
        &[
            "components_malformed.toml",
            "component[1] \"stiff_spring\"",
            "parameter k: bounds",
            "[50, 1] must satisfy lo < hi",
        ],
    );
}

#[test]
fn syntax_errors_unknown_keys_and_missing_files_are_input_errors() {
    let dir = temp_dir("components_syntax");
    let bad = dir.join("typo.toml");
    std::fs::write(
        &bad,
        "[[component]]\nname = \"s\"\ndomain = \"rotational\"\ndescription = \"d\"\nlaw = \"linear\"\n\
         classes = [\"spiral\"]\nenergy = \"e\"\nstifness = 3.0\n",
    )
    .unwrap();
    let o = run(&["components", "--library", bad.to_str().unwrap()]);
    assert_input_error(
        &o,
        &["typo.toml:8:", "component[0].stifness", "unknown field"],
    );

    let missing = dir.join("absent.toml");
    let o = run(&["components", "--library", missing.to_str().unwrap()]);
    assert_input_error(&o, &["absent.toml", "cannot read"]);

    let binary = dir.join("binary.toml");
    std::fs::write(&binary, [0xffu8, 0xfe, 0x00]).unwrap();
    assert_input_error(
        &run(&["components", "--library", binary.to_str().unwrap()]),
        &["binary.toml", "UTF-8"],
    );
}

#[test]
fn bad_arguments_are_usage_errors() {
    assert_input_error(
        &run(&["components", "--class", "circle"]),
        &["circle", "spiral, centre, star, improper, node, saddle"],
    );
    assert_input_error(&run(&["components", "--angular"]), &["--class"]);
}

// ------------------------------------------------------------------ user-defined force laws

/// The user library of the fixtures (absolute, so a generated problem can name it).
fn user_library() -> String {
    fixture("user_laws/library.toml").display().to_string()
}

/// `problems/paper-simulation-physical.toml` with the user library and `edits` applied (text
/// replacements), written to a scratch folder.
fn physical_with(test: &str, edits: &[(&str, &str)]) -> std::path::PathBuf {
    let mut text = std::fs::read_to_string(
        crate::common::root().join("problems/paper-simulation-physical.toml"),
    )
    .unwrap();
    text = text.replacen(
        "seed = 1\n",
        &format!("seed = 1\ncomponents = {:?}\n", user_library()),
        1,
    );
    for (from, to) in edits {
        assert!(text.contains(from), "{from:?} not in the problem");
        text = text.replace(from, to);
    }
    let dir = temp_dir(test);
    let path = dir.join(format!("{test}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn study(path: &str) -> serde_json::Value {
    let v = json(&["run", path, "--json", "--no-write", "--quiet"]);
    v["studies"][0].clone()
}

fn rel(a: &serde_json::Value, b: &serde_json::Value) -> f64 {
    let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
    (a - b).abs() / b.abs().max(1.0)
}

/// Asserts two studies agree: the sweep's numbers and classes, the boundaries, the optimum and
/// the acceptable range, to `tol` relative.
fn assert_same_study(a: &serde_json::Value, b: &serde_json::Value, tol: f64) {
    let (sa, sb) = (
        a["sweep"].as_array().unwrap(),
        b["sweep"].as_array().unwrap(),
    );
    assert_eq!(sa.len(), sb.len());
    for (x, y) in sa.iter().zip(sb) {
        for key in ["value", "J", "rms_u", "spectral_abscissa"] {
            assert!(
                rel(&x[key], &y[key]) <= tol,
                "{key}: {} vs {}",
                x[key],
                y[key]
            );
        }
        for key in ["class", "feasible", "class_preserved"] {
            assert_eq!(x[key], y[key], "{key}");
        }
    }
    for (x, y) in a["stability_boundaries"]
        .as_array()
        .unwrap()
        .iter()
        .zip(b["stability_boundaries"].as_array().unwrap())
    {
        assert!(rel(x, y) <= tol, "boundary {x} vs {y}");
    }
    for key in ["value", "J", "rms_u"] {
        assert!(
            rel(&a["optimum"][key], &b["optimum"][key]) <= tol,
            "optimum {key}"
        );
    }
    assert_eq!(a["optimum"]["class"], b["optimum"]["class"]);
    for i in 0..2 {
        assert!(rel(&a["acceptable_range"][i], &b["acceptable_range"][i]) <= tol);
    }
    assert_eq!(a["verified"], b["verified"]);
}

#[test]
fn an_expression_restating_the_torsional_spring_reproduces_its_physical_study() {
    let builtin = study("problems/paper-simulation-physical.toml");
    let p = physical_with(
        "expr_spring",
        &[(
            "component = \"torsional_spring\"",
            "component = \"spring_expr\"",
        )],
    );
    let user = study(p.to_str().unwrap());
    assert_eq!(user["component"], "spring_expr");
    assert_same_study(&user, &builtin, 1e-9);
}

#[test]
fn a_401_point_table_of_the_unit_spring_reproduces_the_physical_study() {
    let builtin = study("problems/paper-simulation-physical.toml");
    let p = physical_with(
        "table_spring",
        &[
            (
                "component = \"torsional_spring\"",
                "component = \"spring_table\"",
            ),
            (
                "parameter = { name = \"k\",",
                "parameter = { name = \"scale\",",
            ),
        ],
    );
    // the table is not affine, so its trials are integrated (Dormand-Prince) rather than
    // discretised exactly: 1e-5 is the integrator's tolerance, not the interpolant's
    assert_same_study(&study(p.to_str().unwrap()), &builtin, 1e-5);
}

/// tests/reference/sine_spring_reference.py (scipy DOP853, rtol 1e-12, the cost integrated with
/// the state): J at k with c = 0.05.
const SINE_SPRING_J: [(f64, f64); 4] = [
    (0.0, 15.33629516684035),
    (0.5, 11.848165942749551),
    (1.0, 9.716664513391883),
    (1.5, 8.394124338581243),
];

#[test]
fn a_nonlinear_expression_matches_an_independent_integration() {
    let p = physical_with(
        "sine_spring",
        &[
            (
                "component = \"torsional_spring\"",
                "component = \"sine_spring\"\nfixed = { c = 0.05 }",
            ),
            (
                "grid = [0.0, 0.5, 1.0, 1.5, 2.0]",
                "grid = [0.0, 0.5, 1.0, 1.5]",
            ),
            // the reference's setting: J over the 4 s window, no settling term
            ("horizon = 20.0 ", "horizon = 4.0 "),
            ("dt = 0.01 ", "dt = 0.002 "),
            ("settle_weight = 1.0 ", "settle_weight = 0.0 "),
            ("horizon = \"infinite\"", "horizon = \"simulation\""),
        ],
    );
    let st = study(p.to_str().unwrap());
    let sweep = st["sweep"].as_array().unwrap();
    for (row, (k, j)) in sweep.iter().zip(SINE_SPRING_J) {
        assert_eq!(row["value"].as_f64().unwrap(), k);
        let got = row["J"].as_f64().unwrap();
        assert!((got - j).abs() < 1e-7 * j, "k = {k}: J {got} vs scipy {j}");
        assert_eq!(row["feasible"], true);
    }
    assert_eq!(st["verified"], true);
}

#[test]
fn a_user_law_with_two_parameters_runs_in_co_design_mode() {
    let p = physical_with(
        "sine_codesign",
        &[
            (
                "component = \"torsional_spring\"",
                "component = \"sine_spring\"\nparameters = [{ name = \"k\", grid = [0.0, 1.0], bounds = [0.0, 3.0] }, { name = \"c\", grid = [0.0, 0.2], bounds = [0.0, 1.0] }]\ncodesign = true",
            ),
            (
                "parameter = { name = \"k\", grid = [0.0, 0.5, 1.0, 1.5, 2.0], bounds = [0.0, 3.0] }\n",
                "",
            ),
        ],
    );
    let st = study(p.to_str().unwrap());
    assert_eq!(st["sweep"].as_array().unwrap().len(), 4);
    let opt = &st["optimum"];
    assert_eq!(opt["values"].as_array().unwrap().len(), 2);
    assert!(opt["J"].as_f64().unwrap() < st["baseline"]["J"].as_f64().unwrap());
    assert!(opt["j_codesign"].is_number(), "{opt}");
}

#[test]
fn user_laws_list_with_derived_classes_and_contradictions_warn() {
    let lib = user_library();
    let o = run(&["components", "--library", &lib]);
    assert!(o.status.success());
    let out = stdout(&o);
    for needle in [
        "F = -k * q",
        "F = -k * sin(q) - c * qd",
        "unit_spring_401.csv (401 points)",
        "(derived from the law)",
        "Classes derived from the law",
        "sine_spring: dF/dq = -1 < 0 and dF/dqd = -0.05 < 0 at q = 0, qd = 0: elastic potential with dissipation -> spiral, improper, node",
    ] {
        assert!(out.contains(needle), "lacks {needle:?}:\n{out}");
    }
    let err = crate::common::stderr(&o);
    assert!(
        err.contains("warning: ")
            && err.contains("\"declared_saddle_spring\": classes: declared primary class saddle"),
        "{err}"
    );
    let v = json(&["components", "--library", &lib, "--json"]);
    let comps = v["components"].as_array().unwrap();
    let table = comps.iter().find(|c| c["name"] == "spring_table").unwrap();
    assert_eq!(table["law"], "table");
    assert_eq!(table["classes_derived"], true);
    assert_eq!(table["class_derivation"]["form"], "elastic");
    assert_eq!(table["default_law"]["q"].as_array().unwrap().len(), 401);
    let sine = comps.iter().find(|c| c["name"] == "sine_spring").unwrap();
    assert_eq!(sine["force"], "-k * sin(q) - c * qd");
    assert_eq!(sine["default_law"]["constants"]["c"], 0.05);
    assert_eq!(v["warnings"].as_array().unwrap().len(), 1);
    // the ranking says where derived classes come from
    let r = json(&[
        "components",
        "--library",
        &lib,
        "--class",
        "spiral",
        "--angular",
        "--json",
    ]);
    let s = r["suggestions"].as_array().unwrap();
    let spring = s.iter().find(|x| x["component"] == "spring_expr").unwrap();
    assert!(
        spring["reason"]
            .as_str()
            .unwrap()
            .contains("classes derived from its law (dF/dq = -1 < 0"),
        "{spring}"
    );
}

/// Writes a one-component user library with `law` lines (and an optional table file).
fn bad_library(test: &str, law: &str, table: Option<&str>) -> String {
    let dir = temp_dir(test);
    if let Some(t) = table {
        std::fs::write(dir.join("curve.csv"), t).unwrap();
    }
    let text = format!(
        "[[component]]\nname = \"bad_law\"\ndomain = \"rotational\"\ndescription = \"d\"\n{law}\n\n[[component.parameter]]\nname = \"k\"\nunit = \"1\"\ndefault = 1.0\nbounds = [0.0, 2.0]\n"
    );
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn malformed_expressions_and_tables_exit_2_naming_the_component_or_file() {
    let cases: [(&str, &str, Option<&str>, &[&str]); 6] = [
        (
            "syntax",
            "law = \"expression\"\nforce = \"-k * (q\"",
            None,
            &[
                "bad.toml:6:",
                "component[0] \"bad_law\"",
                "force, column 8",
                "expected ')'",
            ],
        ),
        (
            "function",
            "law = \"expression\"\nforce = \"-k * sinh2(q)\"",
            None,
            &[
                "bad.toml:6:",
                "\"bad_law\"",
                "column 6",
                "unknown function \"sinh2\"",
            ],
        ),
        (
            "variable",
            "law = \"expression\"\nforce = \"-k * q - c * qd\"",
            None,
            &["\"bad_law\"", "column 10", "unknown variable \"c\""],
        ),
        (
            "unused",
            "law = \"expression\"\nforce = \"-3 * q\"",
            None,
            &["\"bad_law\"", "parameter k", "declared but not used"],
        ),
        (
            "monotone",
            "law = \"table\"\ntable = \"curve.csv\"\n[[component.parameter]]\nname = \"scale\"\nunit = \"1\"\ndefault = 1.0\nbounds = [0.0, 2.0]\n[[component.parameter]]\nname = \"k2\"\nunit = \"1\"\ndefault = 1.0\nbounds = [0.0, 2.0]\nfield = \"scale\"",
            Some("q,force\n0,0\n1,-1\n1,-2\n"),
            &["curve.csv:4:", "strictly increasing in q", "\"bad_law\""],
        ),
        (
            "cells",
            "law = \"table\"\ntable = \"curve.csv\"",
            Some("q,force\n0,0\n1,inf\n"),
            &[
                "curve.csv:3:",
                "force: 'inf' is not finite",
                "\"bad_law\"",
                "bad.toml",
            ],
        ),
    ];
    for (test, law, table, needles) in cases {
        let lib = bad_library(&format!("bad_law_{test}"), law, table);
        assert_input_error(&run(&["components", "--library", &lib]), needles);
    }
    // the same through a study: the problem's library is loaded before any work
    let lib = bad_library(
        "bad_law_study",
        "law = \"expression\"\nforce = \"-k * (q\"",
        None,
    );
    let p = physical_with("bad_law_problem", &[]);
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace(&user_library(), &lib);
    std::fs::write(&p, text).unwrap();
    assert_input_error(
        &run(&["run", p.to_str().unwrap(), "--no-write", "--quiet"]),
        &["bad.toml:6:", "\"bad_law\"", "force, column 8"],
    );
}

#[test]
fn outside_a_table_the_trial_fails_not_the_run() {
    // a unit spring tabulated on [-0.1, 0.1] rad only; the pendulum starts at 0.2 rad
    let dir = temp_dir("narrow_table");
    let mut csv = String::from("q,force\n");
    for i in 0..=20 {
        let q = -0.1 + 0.01 * i as f64;
        csv.push_str(&format!("{q:.2},{:.2}\n", -q));
    }
    std::fs::write(dir.join("narrow.csv"), csv).unwrap();
    let lib = dir.join("narrow.toml");
    std::fs::write(
        &lib,
        "[[component]]\nname = \"narrow\"\ndomain = \"rotational\"\ndescription = \"d\"\nlaw = \"table\"\ntable = \"narrow.csv\"\n\
         [[component.parameter]]\nname = \"scale\"\nunit = \"1\"\ndefault = 1.0\nbounds = [0.0, 3.0]\n",
    )
    .unwrap();
    let p = physical_with(
        "narrow_problem",
        &[
            ("component = \"torsional_spring\"", "component = \"narrow\""),
            (
                "parameter = { name = \"k\",",
                "parameter = { name = \"scale\",",
            ),
        ],
    );
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace(&user_library(), lib.to_str().unwrap());
    std::fs::write(&p, text).unwrap();
    let st = study(p.to_str().unwrap());
    let sweep = st["sweep"].as_array().unwrap();
    // no springs: no force anywhere, the trial runs
    assert_eq!(sweep[0]["feasible"], true, "{}", sweep[0]);
    for row in &sweep[1..] {
        assert_eq!(row["feasible"], false, "{row}");
        let d = &row["per_disturbance"][0];
        assert_eq!(d["failures"], 1);
        // the law's diagnosis, not a bare "diverged"
        let why = d["reasons"][0].as_str().unwrap();
        assert!(
            why.starts_with("undefined force at pendulum: q = ")
                && why.contains("is outside the table's range [-0.1, 0.1]"),
            "{d}"
        );
    }
    // with linear extrapolation the same table is the unit spring everywhere
    let text = std::fs::read_to_string(&lib).unwrap().replace(
        "law = \"table\"\n",
        "law = \"table\"\nextrapolate = \"linear\"\n",
    );
    std::fs::write(&lib, text).unwrap();
    let st = study(p.to_str().unwrap());
    let builtin = study("problems/paper-simulation-physical.toml");
    assert_same_study(&st, &builtin, 1e-5);
}
