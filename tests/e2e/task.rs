//! `[task]` and the tracking controllers through the real binary: `check` accepts valid tasks
//! (expressions, waypoints, recordings) and `run` simulates them (an infinite horizon along a
//! task is refused with exit 2); bad references and controller keys exit 2 naming the key; a PD
//! regulation loop runs and equals the same gains given as state feedback.

use serde_json::Value;

use super::common::{assert_input_error, fixture, run, stderr, stdout, temp_dir};

/// A problem on the one-link pendulum fixture (1 kg at 0.5 m, damping 0.1, limits +-1 rad).
fn pendulum(plant_extra: &str, controller: &str, rest: &str) -> String {
    format!(
        "[plant]\nkind = \"urdf\"\nfile = \"{}\"\n{plant_extra}\n\n[controller]\n{controller}\n\n[simulation]\nhorizon = 2.0\ndt = 0.01\n\n{rest}\n",
        fixture("urdf/pendulum.urdf").display()
    )
}

const PD: &str = "kind = \"pd\"\nkp = 300.0\nkd = 11.0\nfeedforward = \"inverse_dynamics\"";

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn check_accepts_tasks_and_run_simulates_them() {
    let dir = temp_dir("task_check_run");
    let cases = [
        "[task]\nreference = { pivot = \"0.3*sin(2*pi*1.2*t)\" }",
        "[task]\nduration = 1.5\nreference = { pivot = { waypoints = [[0.0, 0.0], [0.5, 0.4], [1.5, -0.2]] } }",
        "[task]\nperiodic = true\n[task.reference.pivot]\nwaypoints = [[0.0, 0.0], [0.4, 0.5], [1.0, 0.0]]\nprofile = \"spline\"",
    ];
    for (i, task) in cases.iter().enumerate() {
        let f = write(&dir, &format!("t{i}.toml"), &pendulum("", PD, task));
        let o = run(&["check", &f]);
        assert!(o.status.success(), "{task}: {}", stderr(&o));
        assert!(stdout(&o).contains(": ok (urdf plant"), "{}", stdout(&o));
        let o = run(&["run", &f, "--quiet", "--no-write"]);
        assert!(o.status.success(), "{task}: {}", stderr(&o));
    }
    // a PID's integral and computed torque are simulated too
    let pid = "kind = \"pd\"\nkp = 300.0\nkd = 11.0\nki = 50.0";
    let ct = "kind = \"computed_torque\"\nkp = 100.0\nkd = 20.0";
    for (name, c) in [("pid", pid), ("ct", ct)] {
        let f = write(&dir, &format!("{name}.toml"), &pendulum("", c, ""));
        assert!(run(&["check", &f]).status.success());
        let o = run(&["run", &f, "--quiet", "--no-write"]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
    }
    // what is still not simulated is refused with exit 2 naming the key
    let inf = "[task]\nreference = { pivot = \"0.1*sin(t)\" }\n[cost]\nhorizon = \"infinite\"";
    let f = write(&dir, "inf.toml", &pendulum("", PD, inf));
    assert!(run(&["check", &f]).status.success());
    assert_input_error(
        &run(&["run", &f, "--quiet", "--no-write"]),
        &["cost.horizon", "not simulated along a task"],
    );
}

#[test]
fn bad_references_exit_2_naming_the_key() {
    let dir = temp_dir("task_bad_references");
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "",
            "[task]\nreference = { knee = \"0.1*t\" }",
            &[
                "task.reference.knee",
                "unknown joint \"knee\"",
                "joints: pivot",
            ],
        ),
        (
            "",
            "[task]\nreference = { pivot = { waypoints = [[0.0, 0.0], [1.0, 0.5], [0.8, 0.2]] } }",
            &[
                "task.reference.pivot.waypoints[2]",
                "waypoint times must increase",
            ],
        ),
        (
            "",
            "[task]\nreference = { pivot = \"A*sin(w*t)\" }",
            &[
                "task.reference.pivot",
                "unknown name \"A\"",
                "an expression in t",
            ],
        ),
        (
            "",
            "[task]\nreference = { pivot = \"0.3*sin(t\" }",
            &["task.reference.pivot", "column"],
        ),
        (
            "position_limits = true",
            "[task]\nreference = { pivot = \"1.5*sin(2*t)\" }",
            &["task.reference.pivot", "outside the limits (-1, 1)", "URDF"],
        ),
        (
            "",
            "[limits]\npivot_dot = 0.5\n\n[task]\nreference = { pivot = \"0.3*sin(2*pi*t)\" }",
            &[
                "task.reference.pivot",
                "velocity reaches",
                "limits.pivot_dot",
            ],
        ),
        (
            "",
            "[task]\nduration = 3.0\nreference = { pivot = \"0.1*t\" }",
            &["task.duration", "longer than simulation.horizon = 2 s"],
        ),
        (
            "",
            "[task]\nreference = { pivot = \"sqrt(1 - t)\" }",
            &["task.reference.pivot", "not finite at t ="],
        ),
        (
            "",
            "[task]\nperiodic = true\nreference = { pivot = { waypoints = [[0.0, 0.0], [1.0, 0.3]] } }",
            &["task.reference.pivot.waypoints", "must end where it starts"],
        ),
        (
            "",
            "[task]\nreference = { pivot = { waypoints = [[0.0, 0.0], [1.0, 0.3]], profile = \"spline\" } }",
            &[
                "task.reference.pivot.waypoints",
                "before task.duration = 2 s",
            ],
        ),
        (
            "",
            "[task]\nreference = { pivot = { waypoints = [[0.0, 0.0], [1.0, 0.3]], profile = \"cubic\" } }",
            &[
                "task.reference.pivot.profile",
                "\"minimum_jerk\" or \"spline\"",
            ],
        ),
        (
            "",
            "[task]\nreference = { pivot = { points = [[0.0, 0.0]] } }",
            &[
                "task.reference.pivot.points",
                "not a key of a waypoint reference",
            ],
        ),
        (
            "",
            "[task]\nreference = { pivot = 0.3 }",
            &["task.reference.pivot", "expected an expression in t"],
        ),
        (
            "",
            "[task]\nspeed = 2.0\nreference = { pivot = \"t\" }",
            &["task.speed", "unknown field"],
        ),
        ("", "[task]\nduration = 1.0", &["task.reference", "missing"]),
    ];
    for (i, (plant, rest, needles)) in cases.iter().enumerate() {
        let f = write(&dir, &format!("bad{i}.toml"), &pendulum(plant, PD, rest));
        for cmd in ["check", "run"] {
            assert_input_error(&run(&[cmd, &f]), needles);
        }
    }
}

#[test]
fn references_from_recordings() {
    let dir = temp_dir("task_recordings");
    // a logger's file: time from 5 s, the angle in degrees, another column beside it
    let mut csv = String::from("# swing log\ntime,current,angle [deg]\n");
    for k in 0..=300 {
        let t = 5.0 + 0.01 * k as f64;
        let deg = 10.0 * (2.0 * std::f64::consts::PI * (t - 5.0)).sin();
        csv.push_str(&format!("{t:.3},0.5,{deg:.6}\n"));
    }
    std::fs::write(dir.join("swing.csv"), csv).unwrap();
    let task = "[task]\nreference = { file = \"swing.csv\", time = \"time\", columns = { pivot = \"angle\" } }";
    let f = write(&dir, "rec.toml", &pendulum("", PD, task));
    let o = run(&["check", &f]);
    assert!(o.status.success(), "{}", stderr(&o));
    // the record lasts 3 s; a 2.5 s horizon fits, a periodic task repeats it
    let cases: &[(&str, &[&str])] = &[
        (
            "[task]\nreference = { file = \"swing.csv\", columns = { elbow = \"angle\" } }",
            &["task.reference.columns.elbow", "unknown joint"],
        ),
        (
            "[task]\nreference = { file = \"swing.csv\", columns = { pivot = \"angel\" } }",
            &["task.reference.columns.pivot", "angel"],
        ),
        (
            "[task]\nreference = { file = \"nowhere.csv\", columns = { pivot = \"angle\" } }",
            &["task.reference.file", "nowhere.csv"],
        ),
        (
            "[task]\nreference = { file = \"swing.csv\", columns = { pivot = \"angle\" }, pivot = \"t\" }",
            &["task.reference.pivot", "columns = { joint = \"column\" }"],
        ),
        (
            "[task]\nreference = { file = \"swing.csv\" }",
            &["task.reference.columns", "missing"],
        ),
    ];
    for (i, (task, needles)) in cases.iter().enumerate() {
        let f = write(&dir, &format!("bad{i}.toml"), &pendulum("", PD, task));
        assert_input_error(&run(&["check", &f]), needles);
    }
    // a record shorter than the task
    let long = pendulum("", PD, task).replace("horizon = 2.0", "horizon = 4.0");
    let f = write(&dir, "long.toml", &long);
    assert_input_error(
        &run(&["check", &f]),
        &["task.reference.columns.pivot", "before task.duration = 4 s"],
    );
    let periodic = long.replace("[task]\n", "[task]\nperiodic = true\n");
    let f = write(&dir, "periodic.toml", &periodic);
    let o = run(&["check", &f]);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn json(o: &std::process::Output) -> Value {
    assert!(o.status.success(), "stderr: {}", stderr(o));
    serde_json::from_str(&stdout(o)).expect("JSON")
}

#[test]
fn a_pd_regulation_loop_runs_as_the_same_gains_given_as_state_feedback() {
    let dir = temp_dir("task_pd_regulation");
    let rest = "[[disturbance]]\ninitial = { pivot = 0.2 }\n\n[[study]]\ndof = \"pivot\"\ncomponent = \"torsional_spring\"\nparameter = { name = \"k\", grid = [0.0, 1.0, 2.0], bounds = [0.0, 4.0] }\nsearch = { method = \"grid\" }";
    let pd = write(
        &dir,
        "pd.toml",
        &pendulum("", "kind = \"pd\"\nkp = 30.0\nkd = 4.0", rest),
    );
    let gains = write(
        &dir,
        "gains.toml",
        &pendulum("", "kind = \"gains\"\nk = [30.0, 4.0]", rest),
    );
    let a = json(&run(&["run", &pd, "--json", "--quiet", "--no-write"]));
    let b = json(&run(&["run", &gains, "--json", "--quiet", "--no-write"]));
    assert_eq!(a["controller"]["gain"], b["controller"]["gain"]);
    assert_eq!(a["studies"], b["studies"]);
    let j = a["studies"][0]["baseline"]["J"].as_f64().unwrap();
    assert!(j.is_finite() && j > 0.0, "{}", a["studies"][0]["baseline"]);
}

#[test]
fn controller_keys_of_another_kind_and_plants_without_joints_exit_2() {
    let dir = temp_dir("task_controller_keys");
    let cases: &[(&str, &[&str])] = &[
        (
            "kind = \"lqr\"\nq = 1.0\nr = 1.0\nkp = 3.0",
            &["controller.kp", "is not a key of an lqr controller"],
        ),
        (
            "kind = \"pd\"\nkp = 3.0\nkd = 1.0\nq = 1.0",
            &["controller.q", "is not a key of a pd controller"],
        ),
        (
            "kind = \"computed_torque\"\nkp = 3.0\nkd = 1.0\nfeedforward = \"gravity\"",
            &[
                "controller.feedforward",
                "is not a key of a computed_torque controller",
            ],
        ),
        ("kind = \"pd\"\nkp = 3.0", &["controller.kd", "missing"]),
        (
            "kind = \"pd\"\nkp = -3.0\nkd = 1.0",
            &["controller.kp", "negative"],
        ),
        (
            "kind = \"pd\"\nkp = [3.0, 1.0]\nkd = 1.0",
            &["controller.kp", "has 2 values, expected 1"],
        ),
        (
            "kind = \"pd\"\nkp = 3.0\nkd = 1.0\nfeedforward = \"model\"",
            &["controller.feedforward", "unknown variant"],
        ),
    ];
    for (i, (ctl, needles)) in cases.iter().enumerate() {
        let f = write(&dir, &format!("c{i}.toml"), &pendulum("", ctl, ""));
        assert_input_error(&run(&["check", &f]), needles);
    }
    let ss = "[plant]\nkind = \"state_space\"\na = [[0.0, 1.0], [0.0, 0.0]]\nb = [[0.0], [1.0]]\n\n[controller]\nkind = \"pd\"\nkp = 1.0\nkd = 1.0\n";
    let f = write(&dir, "ss.toml", ss);
    assert_input_error(
        &run(&["check", &f]),
        &[
            "controller.kind",
            "needs a plant with joints",
            "state_space",
        ],
    );
}
