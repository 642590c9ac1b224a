//! `[explore]` through the real binary: designs ranked by J, the best one reproduced by a plain
//! `[[study]]`, a one-pair exploration equal to its study, bit-identical results for any
//! `--jobs`, the unadapted loop simulated once for every pair, skipped pairs with their
//! reasons, the report's "Where to add what", the batch expansion (one job per pair), bad keys
//! (exit 2, naming the key), and the shipped explore problems.

use std::path::PathBuf;

use serde_json::Value;

use crate::common::*;

/// A small, fast problem: two masses on a rail (the motor on the first), one offset
/// disturbance, a 3 s horizon; then `tail` (the `[explore]` or `[[study]]` tables).
fn two_mass(tail: &str) -> String {
    format!(
        r#"name = "two-mass"
seed = 5

[plant]
kind = "mechanical"
dofs = ["m1", "m2"]
mass = [1.0, 0.5]
stiffness = [[40.0, -40.0], [-40.0, 40.0]]
damping = [[0.4, -0.2], [-0.2, 0.2]]
input = [[1.0], [0.0]]

[controller]
kind = "lqr"
q = [10.0, 10.0, 1.0, 1.0]
r = [[0.1]]

[simulation]
horizon = 3.0
dt = 0.01

[[disturbance]]
name = "m2 offset"
initial = {{ m2 = 0.1 }}

[cost]
state_weight = [10.0, 10.0, 1.0, 1.0]
input_weight = 0.1

{tail}"#
    )
}

/// Writes `text` as `<name>.toml` in a fresh folder.
fn write(name: &str, text: &str) -> PathBuf {
    let d = temp_dir(&format!("explore_{name}"));
    let p = d.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn designs(v: &Value) -> &Vec<Value> {
    v["designs"].as_array().expect("designs")
}

const SUGGESTED: &str = r#"[explore]
dofs = "all"
components = "suggested"
top = 2
grid = 5
bounds = { linear_spring = { k = [0.0, 100.0] }, visco_elastic_translational = { k = [0.0, 100.0], c = [0.0, 10.0] } }
"#;

/// A `[[study]]` holding the design's component at the design's values (grid only).
fn plain_study(d: &Value, bounds: &[(&str, [f64; 2])]) -> String {
    let params: Vec<String> = d["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .zip(d["values"].as_array().unwrap())
        .map(|(n, v)| {
            let n = n.as_str().unwrap();
            let b = bounds.iter().find(|(k, _)| *k == n).unwrap().1;
            format!(
                "{{ name = \"{n}\", grid = [{:?}], bounds = [{:?}, {:?}] }}",
                f(v),
                b[0],
                b[1]
            )
        })
        .collect();
    format!(
        "[[study]]\ndof = {}\ncomponent = {}\nparameters = [{}]\nsearch = {{ method = \"grid\" }}\n",
        d["dof"],
        d["component"],
        params.join(", ")
    )
}

#[test]
fn designs_are_ranked_and_the_best_is_reproduced_by_a_plain_study() {
    let p = write("ranked", &two_mass(SUGGESTED));
    let v = run_file_json(&p, &[]);
    let ds = designs(&v);
    assert_eq!(ds.len(), 4, "2 DoFs x top 2");
    for (i, d) in ds.iter().enumerate() {
        assert_eq!(d["rank"], i + 1);
        assert_eq!(d["baseline_class"], "spiral");
        assert!(
            ["linear_spring", "visco_elastic_translational"]
                .contains(&d["component"].as_str().unwrap()),
            "{d}"
        );
    }
    // admissible designs first, by J
    let js: Vec<f64> = ds
        .iter()
        .take_while(|d| d["status"] == "admissible")
        .map(|d| f(&d["J"]))
        .collect();
    assert!(!js.is_empty());
    assert!(js.windows(2).all(|w| w[0] <= w[1]), "{js:?}");
    let best = &ds[0];
    assert!(f(&best["J"]) < f(&best["J_baseline"]), "{best}");
    assert!(f(&best["reduction_pct"]) > 0.0);
    assert_eq!(best["class_preserved"], true);
    assert_eq!(best["verified"], true);
    assert!(best["study"].is_object());
    // the same J from a plain study at the same DoF, component and values
    let bounds = [("k", [0.0, 100.0]), ("c", [0.0, 10.0])];
    let q = write("ranked_plain", &two_mass(&plain_study(best, &bounds)));
    let w = run_file_json(&q, &[]);
    let row = &w["studies"][0]["sweep"][0];
    let (a, b) = (f(&best["J"]), f(&row["J"]));
    assert!((a - b).abs() <= 1e-6 * a.abs().max(1e-12), "{a} vs {b}");
}

#[test]
fn one_pair_equals_its_study() {
    let ex = two_mass(
        "[explore]\ndofs = [\"m2\"]\ncomponents = [\"linear_spring\"]\n\
         bounds = { linear_spring = { k = [0.0, 80.0] } }\n",
    );
    let st = two_mass(
        "[[study]]\ndof = \"m2\"\ncomponent = \"linear_spring\"\n\
         parameter = { name = \"k\", bounds = [0.0, 80.0] }\n",
    );
    let v = run_file_json(write("pair", &ex), &[]);
    let w = run_file_json(write("pair_study", &st), &[]);
    let ds = designs(&v);
    assert_eq!(ds.len(), 1);
    assert_eq!(
        ds[0]["study"], w["studies"][0],
        "the pair's study is the plain study"
    );
    assert_eq!(ds[0]["J"], w["studies"][0]["optimum"]["J"]);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let p = write("jobs", &two_mass(SUGGESTED));
    let mut docs = Vec::new();
    for jobs in ["1", "2"] {
        let mut v = run_file_json(&p, &["--jobs", jobs]);
        v.as_object_mut().unwrap().remove("timing");
        docs.push(serde_json::to_string(&v).unwrap());
    }
    assert_eq!(docs[0], docs[1], "--jobs 1 and --jobs 2 differ");
}

#[test]
fn the_unadapted_loop_is_simulated_once_for_every_pair() {
    // 2 DoFs x 2 components on a 3-point grid (its first point, 0, is the baseline), no search
    let p = write(
        "shared",
        &two_mass(
            "[explore]\ncomponents = [\"linear_spring\", \"linear_damper\"]\ngrid = 3\n\
             search = { method = \"grid\" }\n\
             bounds = { linear_spring = { k = [0.0, 50.0] }, linear_damper = { c = [0.0, 4.0] } }\n",
        ),
    );
    let v = run_file_json(&p, &[]);
    assert_eq!(designs(&v).len(), 4);
    let t = &v["timing"];
    // one trial per candidate: the baseline once, then 2 new grid points per pair
    assert_eq!(f(&t["trials_simulated"]), 1.0 + 4.0 * 2.0, "{t}");
    // every other DoF's classification and every pair's baseline found it in the cache
    assert!(f(&t["trials_reused"]) >= 1.0 + 4.0, "{t}");
}

#[test]
fn pairs_that_cannot_act_are_skipped_with_the_reason() {
    // the physical pivot plant: a force acts at the pendulum only (no force_input for the cart)
    let text =
        std::fs::read_to_string(root().join("problems/paper-simulation-physical.toml")).unwrap();
    let head = &text[..text.find("[[study]]").unwrap()];
    let p = write(
        "skipped",
        &format!(
            "{}[explore]\ncomponents = [\"torsional_spring\", \"linear_spring\"]\ngrid = 3\n\
             search = {{ method = \"grid\" }}\nbounds = {{ torsional_spring = {{ k = [0.0, 1.0] }} }}\n",
            head.replace("horizon = 20.0", "horizon = 8.0")
        ),
    );
    let v = run_file_json(&p, &[]);
    let ds = designs(&v);
    assert_eq!(ds.len(), 4, "every pair is listed");
    assert_eq!(ds[0]["dof"], "pendulum");
    assert_eq!(ds[0]["component"], "torsional_spring");
    assert_eq!(ds[0]["status"], "admissible");
    let skipped: Vec<&Value> = ds.iter().filter(|d| d["status"] == "skipped").collect();
    assert_eq!(skipped.len(), 3);
    assert!(
        ds[1..].iter().all(|d| d["status"] == "skipped"),
        "skipped pairs come last"
    );
    let reason = |dof: &str, c: &str| -> String {
        let d = skipped
            .iter()
            .find(|d| d["dof"] == dof && d["component"] == c)
            .unwrap_or_else(|| panic!("{dof}/{c} not listed"));
        assert!(d["study"].is_null() && d["J"].is_null());
        d["reason"].as_str().unwrap().to_string()
    };
    assert!(reason("pendulum", "linear_spring").contains("transmission"));
    assert!(reason("cart", "torsional_spring").contains("transmission"));
    assert!(reason("cart", "linear_spring").contains("plant.force_input.cart"));
    // the summary lists them too and names the winner in one line
    let o = run(&["run", p.to_str().unwrap(), "--no-write", "--quiet"]);
    let out = stdout(&o);
    assert!(out.contains("skipped: "), "{out}");
    assert_eq!(
        out.lines()
            .filter(|l| l.starts_with("best design: torsional_spring at pendulum"))
            .count(),
        1,
        "{out}"
    );
}

#[test]
fn the_report_says_where_to_add_what() {
    let p = write("report", &two_mass(SUGGESTED));
    let out = p.parent().unwrap().join("out");
    let o = run(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Where to add what"), "{md}");
    assert!(md.contains("(explore_reduction.svg)"));
    assert!(md.contains("## Design 1: DoF"));
    let svg = std::fs::read_to_string(out.join("explore_reduction.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("J reduction (%)"));
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    let best = &designs(&v)[0];
    let tag = format!("design1_{}", best["dof"].as_str().unwrap());
    assert!(out.join(format!("cost_vs_p_{tag}.svg")).is_file());
    // the first line counts the designs, not the (absent) studies
    let n = designs(&v).len();
    assert!(n > 1);
    let first = format!("an exploration of {n} designs. Numbers are shown");
    assert!(md.contains(&first), "{}", md.lines().nth(2).unwrap_or(""));
    assert!(!md.contains("0 studies"));
}

#[test]
fn batch_runs_one_job_per_pair_with_the_same_results() {
    let p = write("batch", &two_mass(SUGGESTED));
    let dir = p.parent().unwrap().join("batch");
    let o = run(&[
        "batch",
        p.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["jobs"], 4);
    for r in s["results"].as_array().unwrap() {
        assert!(r["variant"]["explore.dof"].is_string(), "{r}");
        assert_eq!(r["result"]["studies"].as_array().unwrap().len(), 1);
    }
    let v = run_file_json(&p, &[]);
    let (a, b) = (designs(&v), s["designs"].as_array().unwrap());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert_eq!((&x["dof"], &x["component"]), (&y["dof"], &y["component"]));
        assert_eq!(x["study"], y["study"], "a job's study is the pair's");
    }
}

#[test]
fn bad_explore_keys_exit_2_naming_the_key() {
    let cases: &[(&str, &[&str])] = &[
        ("dofz = \"all\"", &["explore.dofz", "unknown field"]),
        ("dofs = [\"elbow\"]", &["explore.dofs", "elbow", "m1, m2"]),
        ("dofs = \"some\"", &["explore.dofs", "\"all\""]),
        ("dofs = []", &["explore.dofs", "empty"]),
        (
            "components = [\"flux_capacitor\"]",
            &["explore.components", "flux_capacitor"],
        ),
        (
            "components = [\"linear_spring\"]\ntop = 2",
            &["explore.top", "suggested"],
        ),
        ("top = 0", &["explore.top", "[1, 100]"]),
        ("grid = 1", &["explore.grid", "[2, 50]"]),
        (
            "search = { method = \"random\" }",
            &["explore.search.method"],
        ),
        ("objective = \"best\"", &["explore", "objective"]),
        (
            "constraints = { min_gain_margin_db = -1.0 }",
            &["explore.constraints.min_gain_margin_db"],
        ),
        (
            "bounds = { flux = { k = [0.0, 1.0] } }",
            &["explore.bounds.flux", "unknown component"],
        ),
        (
            "bounds = { linear_spring = { q = [0.0, 1.0] } }",
            &["explore.bounds.linear_spring.q", "no tunable parameter"],
        ),
        (
            "bounds = { linear_spring = { k = [0.0, 1e9] } }",
            &["explore.bounds.linear_spring.k", "inside the bounds"],
        ),
        (
            "bounds = { linear_spring = { k = [5.0, 1.0] } }",
            &["explore.bounds.linear_spring.k", "lo < hi"],
        ),
        (
            "bounds = { linear_spring = { k = [10.0, 50.0] } }",
            &["explore.bounds.linear_spring", "unadapted loop"],
        ),
        (
            "fixed = { linear_spring = { k = -1.0 } }",
            &["explore.fixed.linear_spring.k", "outside"],
        ),
        (
            "components = [\"linear_spring\"]\nbounds = { linear_damper = { c = [0.0, 1.0] } }",
            &[
                "explore.bounds.linear_damper",
                "not among explore.components",
            ],
        ),
    ];
    for (i, (body, needles)) in cases.iter().enumerate() {
        let p = write(
            &format!("bad_{i}"),
            &two_mass(&format!("[explore]\n{body}\n")),
        );
        let o = run(&["check", p.to_str().unwrap()]);
        assert_input_error(&o, needles);
        let o = run(&["run", p.to_str().unwrap(), "--no-write", "--quiet"]);
        assert_input_error(&o, needles);
    }
    // [explore] and [batch] in one file
    let p = write(
        "bad_batch",
        &two_mass("[explore]\n\n[batch]\nvary = { \"cost.input_weight\" = [0.1, 1.0] }\n"),
    );
    assert_input_error(
        &run(&["check", p.to_str().unwrap()]),
        &["explore", "[batch]"],
    );
}

#[test]
fn shipped_physical_pivot_exploration_puts_an_elastic_rotational_component_first() {
    let v = run_file_json(
        root().join("problems/paper-simulation-physical-explore.toml"),
        &[],
    );
    let best = &designs(&v)[0];
    assert_eq!(best["dof"], "pendulum", "{best}");
    let elastic_rotational = [
        "torsional_spring",
        "visco_elastic_rotational",
        "duffing_spring_rotational",
        "magnetic_torsion_spring",
    ];
    assert!(
        elastic_rotational.contains(&best["component"].as_str().unwrap()),
        "{best}"
    );
    assert!(f(&best["reduction_pct"]) > 10.0, "{best}");
    assert_eq!(best["verified"], true);
    // the linear torsional spring is there too, held near 0.73 N m/rad by the decay constraint
    let ts = designs(&v)
        .iter()
        .find(|d| d["component"] == "torsional_spring")
        .unwrap();
    let k = f(&ts["values"][0]);
    assert!(k > 0.5 && k < 1.0, "{ts}");
}

#[test]
fn shipped_three_mass_chain_exploration_best_design_is_a_plain_study() {
    let p = root().join("problems/three-mass-chain-explore.toml");
    let v = run_file_json(&p, &["--jobs", "2"]);
    let ds = designs(&v);
    assert_eq!(ds.len(), 9, "3 DoFs x top 3");
    let js: Vec<f64> = ds.iter().map(|d| f(&d["J"])).collect();
    assert!(js.windows(2).all(|w| w[0] <= w[1]), "{js:?}");
    let text = std::fs::read_to_string(&p).unwrap();
    let head = &text[..text.find("# The library's bounds").unwrap()];
    let bounds = [
        ("k", [0.0, 200.0]),
        ("c", [0.0, 20.0]),
        ("k3", [0.0, 10000.0]),
    ];
    let q = write(
        "tmc_plain",
        &format!("{head}{}", plain_study(&ds[0], &bounds)),
    );
    let w = run_file_json(&q, &[]);
    let (a, b) = (f(&ds[0]["J"]), f(&w["studies"][0]["sweep"][0]["J"]));
    assert!((a - b).abs() <= 1e-6 * a, "{a} vs {b}");
}

/// The UR5 of `problems/ur5-shoulder-spring.toml` without its study, its library and URDF
/// named by absolute paths (the file is written elsewhere), then `tail`.
fn ur5(tail: &str) -> String {
    let text = std::fs::read_to_string(root().join("problems/ur5-shoulder-spring.toml")).unwrap();
    let head = &text[..text.find("[[study]]").expect("the study")];
    let problems = root().join("problems");
    let dir = problems.to_str().unwrap();
    head.replace("\"libraries/", &format!("\"{dir}/libraries/"))
        .replace("\"robots/", &format!("\"{dir}/robots/"))
        + tail
}

#[test]
fn operating_point_holds_a_fixed_parameter_at_each_joints_pose() {
    // A preloaded spring at the shoulder (held at -1 rad) and the elbow (+1 rad), q_pose held at
    // each joint's own operating point: each pair equals the study with q_pose fixed to it.
    let search = "search = { max_evals = 6 }";
    let p = write(
        "ur5_operating_point",
        &ur5(&format!(
            "[explore]\ndofs = [\"shoulder_lift_joint\", \"elbow_joint\"]\n\
             components = [\"preloaded_torsion_spring\"]\ngrid = 2\n{search}\n\
             fixed = {{ preloaded_torsion_spring = {{ q_pose = \"operating_point\" }} }}\n"
        )),
    );
    let ex = run_file_json(&p, &[]);
    let ds = designs(&ex);
    assert_eq!(ds.len(), 2);
    for (dof, pose) in [("shoulder_lift_joint", -1.0), ("elbow_joint", 1.0)] {
        let d = ds
            .iter()
            .find(|d| d["dof"] == dof)
            .expect("a design at the DoF");
        let study = format!(
            "[[study]]\ndof = \"{dof}\"\ncomponent = \"preloaded_torsion_spring\"\n\
             fixed = {{ q_pose = {pose:?} }}\nparameters = [\
             {{ name = \"t0\", grid = [0.0, 80.0], bounds = [0.0, 80.0] }}, \
             {{ name = \"k\", grid = [0.0, 100.0], bounds = [0.0, 100.0] }}]\n{search}\n"
        );
        let s = run_file_json(write(&format!("ur5_study_{dof}"), &ur5(&study)), &[]);
        let opt = &s["studies"][0]["optimum"];
        assert_eq!(d["values"], opt["values"], "{dof}");
        assert_eq!(f(&d["J"]), f(&opt["J"]), "{dof}");
    }
    // Not a number nor the word; the word where a joint's pose lies outside the bounds (t0 in
    // [0, 80] at the shoulder's -1 rad).
    let cases: &[(&str, &[&str])] = &[
        (
            "q_pose = \"home\"",
            &[
                "explore.fixed.preloaded_torsion_spring.q_pose",
                "\"home\"",
                "operating_point",
            ],
        ),
        (
            "t0 = \"operating_point\"",
            &[
                "explore.fixed.preloaded_torsion_spring.t0",
                "shoulder_lift_joint",
                "outside",
            ],
        ),
    ];
    for (i, (body, needles)) in cases.iter().enumerate() {
        let p = write(
            &format!("ur5_bad_fixed_{i}"),
            &ur5(&format!(
                "[explore]\ncomponents = [\"preloaded_torsion_spring\"]\n\
                 fixed = {{ preloaded_torsion_spring = {{ {body} }} }}\n"
            )),
        );
        assert_input_error(&run(&["check", p.to_str().unwrap()]), needles);
    }
}
