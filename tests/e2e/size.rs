//! Large plants through the real binary: a 100-mass `mechanical` chain (200 states, one input)
//! runs a damper study end to end, and a generated 40-joint URDF chain runs a short study (the
//! CARE benchmark cases are in `lqr.rs`, the whole robots' linearisations in `urdf.rs`). The
//! 150-mass chain's timing is `tests/perf/time_chain_study.py`, which writes the same problem.

use serde_json::Value;

use crate::common::*;

/// `n` unit masses in a chain, fixed to the ground at m1, 40 N/m and 0.2 N s/m between
/// neighbours, the motor at m1 under LQR; the last mass starts 5 cm off; a damper at the last
/// mass over a short grid (the same problem as `tests/perf/time_chain_study.py`).
pub fn chain_problem(n: usize, horizon: f64) -> String {
    let tri = |diag: f64, off: f64, ground: f64| -> String {
        let rows: Vec<String> = (0..n)
            .map(|i| {
                let row: Vec<String> = (0..n)
                    .map(|j| {
                        let v = if i == j {
                            let neighbours = if i == 0 || i == n - 1 { 1.0 } else { 2.0 };
                            diag * neighbours + if i == 0 { ground } else { 0.0 }
                        } else if i.abs_diff(j) == 1 {
                            -off
                        } else {
                            0.0
                        };
                        format!("{v:?}")
                    })
                    .collect();
                format!("[{}]", row.join(", "))
            })
            .collect();
        format!("[{}]", rows.join(",\n  "))
    };
    let dofs: Vec<String> = (1..=n).map(|i| format!("\"m{i}\"")).collect();
    let input: Vec<String> = (0..n)
        .map(|i| if i == 0 { "[1.0]" } else { "[0.0]" }.to_string())
        .collect();
    let weights = |v: f64, w: f64| -> String {
        let mut q = vec![format!("{v:?}"); n];
        q.extend(vec![format!("{w:?}"); n]);
        format!("[{}]", q.join(", "))
    };
    format!(
        "name = \"chain{n}\"\nseed = 5\n\n[plant]\nkind = \"mechanical\"\ndofs = [{dofs}]\n\
         mass = [{mass}]\nstiffness = {k}\ndamping = {c}\ninput = [{input}]\n\n\
         [controller]\nkind = \"lqr\"\nq = {q}\nr = [[0.1]]\n\n\
         [simulation]\nhorizon = {horizon:?}\ndt = 0.01\n\n\
         [[disturbance]]\nname = \"m{n} offset\"\ninitial = {{ m{n} = 0.05 }}\n\n\
         [cost]\nstate_weight = {q}\ninput_weight = 0.1\n\n\
         [[study]]\ndof = \"m{n}\"\ncomponent = \"linear_damper\"\n\
         parameter = {{ name = \"c\", grid = [0.0, 1.0, 2.0], bounds = [0.0, 4.0] }}\n\
         search = {{ max_evals = 4 }}\n",
        dofs = dofs.join(", "),
        mass = vec!["1.0"; n].join(", "),
        k = tri(40.0, 40.0, 40.0),
        c = tri(0.2, 0.2, 0.0),
        input = input.join(", "),
        q = weights(10.0, 1.0),
    )
}

#[test]
fn hundred_mass_chain_runs_a_damper_study() {
    let dir = temp_dir("size_chain100");
    let p = dir.join("chain100.toml");
    std::fs::write(&p, chain_problem(100, 2.0)).unwrap();
    let out = dir.join("out");
    let o = run(&[
        "run",
        p.to_str().unwrap(),
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let s = &v["studies"][0];
    assert_eq!(s["dof"], "m100");
    let sweep = s["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 3);
    for row in sweep {
        assert!(row["J"].as_f64().unwrap().is_finite(), "{row}");
        assert!(row["spectral_abscissa"].as_f64().unwrap() < 0.0, "{row}");
    }
    // a damper at the far end takes energy out of the offset's oscillation: J falls
    let j0 = sweep[0]["J"].as_f64().unwrap();
    let opt = s["optimum"]["J"].as_f64().unwrap();
    assert!(opt < j0, "optimum J {opt} vs undamped {j0}");
    assert!(out.join("report.md").is_file() && out.join("result.json").is_file());
}

#[test]
fn forty_joint_urdf_chain_runs_a_short_study() {
    // the generated chain of tests/fixtures/urdf/ (make_fixtures.py), every joint actuated
    // under LQR at the zero pose (held by the gravity feed-forward), a rotary damper at the
    // last joint, a knock at the first
    let dir = temp_dir("size_chain40_urdf");
    let urdf = root().join("tests/fixtures/urdf/chain40.urdf");
    let ones = |k: usize| format!("[{}]", vec!["1.0"; k].join(", "));
    let text = format!(
        "name = \"chain40-urdf\"\nseed = 7\n\n[plant]\nkind = \"urdf\"\nfile = \"{}\"\n\n\
         [controller]\nkind = \"lqr\"\nq = {q}\nr = {r}\n\n\
         [simulation]\nhorizon = 1.0\ndt = 0.01\n\n\
         [[disturbance]]\nname = \"knock\"\n\
         pulse = [{{ dof = \"joint1\", magnitude = 0.5, start = 0.05, duration = 0.05 }}]\n\n\
         [cost]\nstate_weight = {q}\ninput_weight = 1.0\n\n\
         [[study]]\ndof = \"joint40\"\ncomponent = \"rotary_damper\"\n\
         parameter = {{ name = \"c\", grid = [0.0, 0.01, 0.02], bounds = [0.0, 0.05] }}\n\
         search = {{ max_evals = 6 }}\n",
        urdf.display(),
        q = ones(80),
        r = ones(40),
    );
    let p = dir.join("chain40.toml");
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let o = run(&[
        "run",
        p.to_str().unwrap(),
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    let s = &v["studies"][0];
    let sweep = s["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 3);
    for row in sweep {
        assert!(row["J"].as_f64().unwrap().is_finite(), "{row}");
        assert!(row["spectral_abscissa"].as_f64().unwrap() < 0.0, "{row}");
    }
    assert!(s["optimum"]["J"].as_f64().unwrap().is_finite(), "{s}");
    let channels = s["baseline"]["margins"]["channels"].as_array().unwrap();
    assert_eq!(channels.len(), 40, "a margin per input channel");
}
