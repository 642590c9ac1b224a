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
