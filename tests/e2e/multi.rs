//! Several components at several DoFs designed together (issue 23) through the real binary:
//! the shipped six-parameter chain (`problems/three-mass-chain-multi.toml`: infinite horizon,
//! eta = 0, initial-condition disturbances, margins and decay rate off) against its exact J
//! (x0' P x0 from a Lyapunov solve in this file, with scipy's LQR gain from
//! `tests/fixtures/multi/make_chain_reference.py`), against the best one-DoF design at every
//! mass, against scipy's multi-start minimisation wherever its point keeps every mass's class,
//! and against its +-2 % neighbours; located exit-2 errors for bad `components` entries; the
//! same JSON for `--jobs 1`, 2 and 3.

use serde_json::Value;

use crate::common::*;

const PROBLEM: &str = "problems/three-mass-chain-multi.toml";
const WIDTHS: [f64; 6] = [100.0, 10.0, 100.0, 10.0, 100.0, 10.0];

/// The shipped problem's text before its `[[study]]`.
fn header() -> String {
    let text = std::fs::read_to_string(root().join(PROBLEM)).unwrap();
    text[..text.find("[[study]]").unwrap()].to_string()
}

/// A grid-only multi-component study evaluating exactly the point `x` (k, c at m1, m2, m3).
fn point_study(x: &[f64]) -> String {
    let mut s = String::from("[[study]]\nsearch = { method = \"grid\" }\ncomponents = [\n");
    for (j, dof) in ["m1", "m2", "m3"].iter().enumerate() {
        s.push_str(&format!(
            "  {{ dof = \"{dof}\", component = \"visco_elastic_translational\", parameters = [{{ name = \"k\", grid = [{:?}], bounds = [0.0, 100.0] }}, {{ name = \"c\", grid = [{:?}], bounds = [0.0, 10.0] }}] }},\n",
            x[2 * j],
            x[2 * j + 1]
        ));
    }
    s.push_str("]\n");
    s
}

/// `(J, admissible)` of each point, by the same tool (one grid-only study per point).
fn judge(name: &str, points: &[Vec<f64>]) -> Vec<(f64, bool)> {
    let mut text = header();
    for x in points {
        text.push_str(&point_study(x));
    }
    let p = temp_dir(name).join("p.toml");
    std::fs::write(&p, text).unwrap();
    let v = run_file_json(p.to_str().unwrap(), &[]);
    v["studies"]
        .as_array()
        .unwrap()
        .iter()
        .zip(points)
        .map(|(st, x)| {
            let row = &st["sweep"][0];
            assert_eq!(floats(&row["values"]), *x);
            (f(&row["J"]), row["admissible"] == true)
        })
        .collect()
}

/// Solves `m x = r` (`m` is `n x n`, row-major) by Gaussian elimination with partial pivoting.
fn solve(mut m: Vec<f64>, mut r: Vec<f64>, n: usize) -> Vec<f64> {
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| m[i * n + c].abs().total_cmp(&m[j * n + c].abs()))
            .unwrap();
        for j in 0..n {
            m.swap(c * n + j, p * n + j);
        }
        r.swap(c, p);
        for i in c + 1..n {
            let f = m[i * n + c] / m[c * n + c];
            for j in c..n {
                m[i * n + j] -= f * m[c * n + j];
            }
            r[i] -= f * r[c];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| m[i * n + j] * x[j]).sum();
        x[i] = (r[i] - s) / m[i * n + i];
    }
    x
}

/// The exact infinite-horizon J of the chain at `x` with the fixed gain `k`: the mean of
/// x0' P x0 over the three initial offsets of 0.1 m, `A_cl' P + P A_cl + Q + K' R K = 0` solved
/// as its 36 x 36 Kronecker system.
fn exact_j(x: &[f64], k: &[f64]) -> f64 {
    let m = [1.0, 0.5, 0.8];
    let stiff = [[40.0, -40.0, 0.0], [-40.0, 65.0, -25.0], [0.0, -25.0, 25.0]];
    let damp = [[0.4, -0.2, 0.0], [-0.2, 0.4, -0.2], [0.0, -0.2, 0.2]];
    let n = 6;
    let mut a = vec![0.0; n * n];
    for i in 0..3 {
        a[i * n + 3 + i] = 1.0;
        for j in 0..3 {
            let (add_k, add_c) = if i == j {
                (x[2 * i], x[2 * i + 1])
            } else {
                (0.0, 0.0)
            };
            a[(3 + i) * n + j] = -(stiff[i][j] + add_k) / m[i];
            a[(3 + i) * n + 3 + j] = -(damp[i][j] + add_c) / m[i];
        }
    }
    // the motor pushes m1: B = e_4 / m1
    for j in 0..n {
        a[3 * n + j] -= k[j] / m[0];
    }
    let q = [10.0, 10.0, 10.0, 1.0, 1.0, 1.0];
    let mut w = vec![0.0; n * n];
    for i in 0..n {
        w[i * n + i] = q[i];
        for j in 0..n {
            w[i * n + j] += 0.1 * k[i] * k[j];
        }
    }
    // (I (x) A' + A' (x) I) vec(P) = -vec(W)
    let nn = n * n;
    let mut big = vec![0.0; nn * nn];
    for i in 0..n {
        for j in 0..n {
            let row = i * n + j;
            for l in 0..n {
                big[row * nn + l * n + j] += a[l * n + i];
                big[row * nn + i * n + l] += a[l * n + j];
            }
        }
    }
    let p = solve(big, w.iter().map(|v| -v).collect(), nn);
    (0..3).map(|d| 0.01 * p[d * n + d]).sum::<f64>() / 3.0
}

#[test]
fn the_six_parameter_chain_is_exact_and_no_worse_than_its_parts_scipy_or_its_neighbours() {
    let reference: Value = serde_json::from_slice(
        &std::fs::read(root().join("tests/fixtures/multi/chain_reference.json")).unwrap(),
    )
    .unwrap();
    let k_ref = floats(&reference["K"][0]);
    let v = run_file_json(PROBLEM, &[]);
    // the fixed LQR gain is scipy's
    for (a, b) in floats(&v["controller"]["gain"][0]).iter().zip(&k_ref) {
        assert!((a - b).abs() <= 1e-8 * b.abs().max(1.0), "K {a} vs {b}");
    }
    let st = &v["studies"][0];
    let names: Vec<&str> = st["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(names, ["m1.k", "m1.c", "m2.k", "m2.c", "m3.k", "m3.c"]);
    let opt = &st["optimum"];
    let x = floats(&opt["values"]);
    let j = f(&opt["J"]);
    assert_eq!(x.len(), 6);
    assert_eq!(st["verified"], true);
    // 1. the reported J is the exact x0' P x0 (and the baseline is scipy's)
    let j_exact = exact_j(&x, &k_ref);
    assert!(
        (j - j_exact).abs() <= 1e-6 * j_exact,
        "J {j} vs exact {j_exact}"
    );
    // the optimum's gradient (formed on request, like the trust region's at its accepted
    // steps) is the exact J's: central differences of x0' P x0
    for (i, name) in names.iter().enumerate() {
        let h = 1e-4 * WIDTHS[i];
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[i] += h;
        xm[i] -= h;
        let fd = (exact_j(&xp, &k_ref) - exact_j(&xm, &k_ref)) / (2.0 * h);
        let g = f(&opt["gradient"][name]);
        assert!(
            (g - fd).abs() <= 1e-3 * fd.abs() + 1e-8,
            "dJ/d{name} {g} vs central differences {fd}"
        );
    }
    // the global sample's rows (nothing reads their gradient) do not pay for one
    for row in st["sweep"].as_array().unwrap() {
        assert_eq!(row["gradient_note"], "not_requested", "{row}");
    }
    let j0 = f(&st["baseline"]["J"]);
    let j0_ref = f(&reference["baseline_J"]);
    assert!((j0 - j0_ref).abs() <= 1e-9 * j0_ref, "J0 {j0} vs {j0_ref}");
    let probe = &reference["probe"];
    let jp = exact_j(&floats(&probe["x"]), &k_ref);
    assert!(
        (jp - f(&probe["J"])).abs() <= 1e-9 * jp,
        "the Lyapunov solve here vs scipy"
    );
    // the parts: each alone at the optimum's values, in the file's order
    let parts = st["components"].as_array().unwrap();
    assert_eq!(parts.len(), 3);
    for (i, p) in parts.iter().enumerate() {
        assert_eq!(floats(&p["values"]), x[2 * i..2 * i + 2]);
        let mut alone = vec![0.0; 6];
        alone[2 * i..2 * i + 2].copy_from_slice(&x[2 * i..2 * i + 2]);
        let ja = f(&p["alone"]["J"]);
        let je = exact_j(&alone, &k_ref);
        assert!((ja - je).abs() <= 1e-6 * je, "part {i} alone: {ja} vs {je}");
    }
    // 2. no worse than the best one-DoF design at any mass
    let mut text = header();
    for dof in ["m1", "m2", "m3"] {
        text.push_str(&format!(
            "[[study]]\ndof = \"{dof}\"\ncomponent = \"visco_elastic_translational\"\nparameters = [{{ name = \"k\", bounds = [0.0, 100.0] }}, {{ name = \"c\", bounds = [0.0, 10.0] }}]\n"
        ));
    }
    let p = temp_dir("multi_singles").join("p.toml");
    std::fs::write(&p, text).unwrap();
    let singles = run_file_json(p.to_str().unwrap(), &[]);
    for s in singles["studies"].as_array().unwrap() {
        let js = f(&s["optimum"]["J"]);
        eprintln!("single at {}: J = {js}", s["dof"]);
        assert!(
            j <= js * (1.0 + 1e-9),
            "combined {j} vs single at {}: {js}",
            s["dof"]
        );
    }
    // 3. scipy's distinct local minima, and the optimum's +-2 % neighbours, judged by the tool
    let mut minima: Vec<(Vec<f64>, f64)> = Vec::new();
    for m in reference["minima"].as_array().unwrap() {
        let xs = floats(&m["x"]);
        let close = |y: &Vec<f64>| {
            y.iter()
                .zip(&xs)
                .zip(WIDTHS)
                .all(|((a, b), w)| (a - b).abs() <= 1e-3 * w)
        };
        if !minima.iter().any(|(y, _)| close(y)) {
            minima.push((xs, f(&m["J"])));
        }
    }
    let mut points: Vec<Vec<f64>> = minima.iter().map(|(x, _)| x.clone()).collect();
    for i in 0..6 {
        for s in [-1.0, 1.0] {
            let mut y = x.clone();
            y[i] = (y[i] + s * 0.02 * WIDTHS[i]).clamp(0.0, WIDTHS[i]);
            if y[i] != x[i] {
                points.push(y);
            }
        }
    }
    let judged = judge("multi_points", &points);
    let mut compared = 0;
    for ((xs, js), (jt, admissible)) in minima.iter().zip(&judged) {
        assert!(
            (jt - js).abs() <= 1e-6 * js,
            "the tool's J {jt} vs scipy's {js} at {xs:?}"
        );
        eprintln!("scipy minimum J = {js} at {xs:?}: admissible {admissible}");
        if *admissible {
            compared += 1;
            assert!(
                j <= js * (1.0 + 1e-4),
                "combined {j} vs scipy's {js} at {xs:?}"
            );
        }
    }
    eprintln!("{compared} of {} scipy minima admissible", minima.len());
    let mut admissible_neighbours = 0;
    for (y, (jn, admissible)) in points[minima.len()..].iter().zip(&judged[minima.len()..]) {
        if *admissible {
            admissible_neighbours += 1;
            assert!(*jn >= j * (1.0 - 1e-12), "neighbour {y:?}: J {jn} < {j}");
        }
    }
    assert!(
        admissible_neighbours > 0,
        "no admissible neighbour to compare with"
    );
}

/// A variant of the shipped problem: two components (m2, m3), a 32-point sample.
fn small_variant(name: &str) -> std::path::PathBuf {
    let mut text = header();
    text.push_str(
        "[[study]]\nsearch = { samples = 32, max_evals = 40 }\ncomponents = [\n  { dof = \"m2\", component = \"visco_elastic_translational\", parameters = [{ name = \"k\", bounds = [0.0, 100.0] }, { name = \"c\", bounds = [0.0, 10.0] }] },\n  { dof = \"m3\", component = \"linear_damper\", parameter = { name = \"c\", bounds = [0.0, 10.0] } },\n]\n",
    );
    let p = temp_dir(name).join("p.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_multi_component_study_is_identical_for_one_two_and_three_jobs() {
    let p = small_variant("multi_jobs");
    let path = p.to_str().unwrap();
    let mut a = run_file_json(path, &["--jobs", "1"]);
    let mut b = run_file_json(path, &["--jobs", "2"]);
    // three workers fit a candidate's portraits three at a time (two: two at a time) before
    // the refuse-early rule reads them: the same outcome
    let mut c = run_file_json(path, &["--jobs", "3"]);
    for v in [&mut a, &mut b, &mut c] {
        v.as_object_mut().unwrap().remove("timing");
    }
    assert_eq!(a, b);
    assert_eq!(a, c);
    let st = &a["studies"][0];
    assert_eq!(
        st["parameters"],
        serde_json::json!(["m2.k", "m2.c", "m3.c"])
    );
    // the sweep is the global sample (no grids), every row with three values and every
    // disturbance's class at both DoFs
    let rows = st["sweep"].as_array().unwrap();
    assert_eq!(rows.len(), 32);
    for r in rows {
        assert_eq!(r["values"].as_array().unwrap().len(), 3);
        for d in r["per_disturbance"].as_array().unwrap() {
            let dofs: Vec<&str> = d["dof_classes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c["dof"].as_str().unwrap())
                .collect();
            assert_eq!(dofs, ["m2", "m3"]);
        }
    }
    assert!(st["optimum"]["J"].as_f64().unwrap() < st["baseline"]["J"].as_f64().unwrap());
}

#[test]
fn bad_components_entries_exit_2_naming_the_entry() {
    let entry = |dof: &str, comp: &str, params: &str| {
        format!("  {{ dof = \"{dof}\", component = \"{comp}\", parameters = [{params}] }},\n")
    };
    let kc = "{ name = \"k\", bounds = [0.0, 100.0] }, { name = \"c\", bounds = [0.0, 10.0] }";
    let study = |entries: &[String]| format!("[[study]]\ncomponents = [\n{}]\n", entries.concat());
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            study(&[
                entry("m1", "visco_elastic_translational", kc),
                entry(
                    "m1",
                    "linear_damper",
                    "{ name = \"c\", bounds = [0.0, 1.0] }",
                ),
            ]),
            vec![
                "study[0].components[1].dof",
                "already adapted by study[0].components[0]",
            ],
        ),
        (
            study(&[
                entry("m1", "visco_elastic_translational", kc),
                entry("m2", "no_such_part", kc),
            ]),
            vec![
                "study[0].components[1].component",
                "unknown component \"no_such_part\"",
            ],
        ),
        (
            study(&[entry(
                "m3",
                "visco_elastic_translational",
                "{ name = \"kk\", bounds = [0.0, 1.0] }",
            )]),
            vec![
                "study[0].components[0].parameters[0].name",
                "no tunable parameter \"kk\"",
            ],
        ),
        (
            study(&[entry(
                "m9",
                "linear_damper",
                "{ name = \"c\", bounds = [0.0, 1.0] }",
            )]),
            vec!["study[0].components[0].dof", "unknown DoF \"m9\""],
        ),
        (
            study(&[entry(
                "m2",
                "linear_damper",
                "{ name = \"c\", bounds = [0.0, 1.0], grid = [0.0, 2.0] }",
            )]),
            vec!["study[0].components[0].parameters[0].grid", "inside bounds"],
        ),
        (
            format!(
                "[[study]]\ndof = \"m1\"\ncomponents = [\n{}]\n",
                entry(
                    "m1",
                    "linear_damper",
                    "{ name = \"c\", bounds = [0.0, 1.0] }"
                )
            ),
            vec!["study[0].dof", "not with components"],
        ),
        (
            "[[study]]\ncomponents = []\n".to_string(),
            vec!["study[0].components", "at least one component"],
        ),
    ];
    let dir = temp_dir("multi_bad");
    for (i, (text, needles)) in cases.iter().enumerate() {
        let p = dir.join(format!("bad{i}.toml"));
        std::fs::write(&p, format!("{}{text}", header())).unwrap();
        let o = run(&["check", p.to_str().unwrap()]);
        assert_input_error(&o, needles);
    }
}

#[test]
fn seventeen_tuned_parameters_exit_2_naming_the_entry_past_sixteen() {
    // nine masses on springs to ground, a visco-elastic element (k, c) at eight, a damper (c)
    // at the ninth: 17 parameters
    let n = 9;
    let dofs: Vec<String> = (1..=n).map(|i| format!("\"q{i}\"")).collect();
    let mut text = format!(
        "name = \"nine\"\n[plant]\nkind = \"mechanical\"\ndofs = [{}]\nmass = [{}]\nstiffness = [{}]\ndamping = [{}]\ninput = [{}]\n\n[controller]\nkind = \"lqr\"\nq = [{}]\nr = [[1.0]]\n\n[[disturbance]]\nname = \"q1 offset\"\ninitial = {{ q1 = 0.1 }}\n\n[[study]]\ncomponents = [\n",
        dofs.join(", "),
        vec!["1.0"; n].join(", "),
        vec!["10.0"; n].join(", "),
        vec!["0.1"; n].join(", "),
        (0..n)
            .map(|i| if i == 0 { "[1.0]" } else { "[0.0]" })
            .collect::<Vec<_>>()
            .join(", "),
        vec!["1.0"; 2 * n].join(", "),
    );
    for i in 1..n {
        text.push_str(&format!(
            "  {{ dof = \"q{i}\", component = \"visco_elastic_translational\", parameters = [{{ name = \"k\", bounds = [0.0, 10.0] }}, {{ name = \"c\", bounds = [0.0, 1.0] }}] }},\n"
        ));
    }
    text.push_str(&format!(
        "  {{ dof = \"q{n}\", component = \"linear_damper\", parameter = {{ name = \"c\", bounds = [0.0, 1.0] }} }},\n"
    ));
    text.push_str("]\n");
    let p = temp_dir("multi_seventeen").join("p.toml");
    std::fs::write(&p, &text).unwrap();
    let o = run(&["check", p.to_str().unwrap()]);
    // entries 0-7 tune 16; entry 8 would make 17
    assert_input_error(
        &o,
        &[
            "study[0].components[8].parameters",
            "17 parameters: at most 16",
        ],
    );
    // eight entries (16 parameters) pass
    let cut = text.rfind("  { dof = \"q9\"").unwrap();
    let ok = format!("{}]\n", &text[..cut]);
    std::fs::write(&p, ok).unwrap();
    let o = run(&["check", p.to_str().unwrap()]);
    assert!(o.status.success(), "stderr: {}", stderr(&o));
}
