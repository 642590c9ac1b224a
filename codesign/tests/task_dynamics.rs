//! Inverse dynamics of the nominal plant along task references, against Pinocchio 4.1: the
//! reference values in `tests/data/pinocchio/task_reference.json` were made by
//! `tests/data/pinocchio/make_task_reference.py` (numpy for the references, `pin.rnea` plus the
//! URDF's joint damping for the torques; CI needs no Pinocchio).
//!
//! Each case goes through a real problem file ([task] and [controller] tables parsed and
//! validated): the task's reference (`q`, `qd`, `qdd`) against the closed forms, the inverse
//! dynamics and both feed-forwards against Pinocchio, and the controllers at zero tracking
//! error (a PD with `inverse_dynamics` feed-forward and computed torque both apply exactly the
//! torque the reference needs).

use std::path::PathBuf;

use codesign::control::Feedforward;
use codesign::problem::{Problem, Source};
use codesign::task::ReferencePoint;
use serde::Deserialize;

#[derive(Deserialize)]
struct Reference {
    ur5: Case,
    double_pendulum: Case,
}

#[derive(Deserialize)]
struct Case {
    joints: Vec<String>,
    damping: Vec<f64>,
    samples: Vec<Sample>,
}

#[derive(Deserialize)]
struct Sample {
    t: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
    gravity: Vec<f64>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn reference() -> Reference {
    let path = root().join("codesign/tests/data/pinocchio/task_reference.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn load(text: &str) -> Problem {
    let src = Source {
        name: "task.toml",
        text,
    };
    Problem::from_source(&src, "task", Some(&root().join("problems")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// `|a - b| / max(|b|, 1)` over the entries.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

const UR5: &str = r#"
[plant]
kind = "urdf"
file = "robots/ur5/ur5_robot.urdf"
operating_point = { shoulder_lift_joint = -1.0, elbow_joint = 1.0, wrist_1_joint = -1.5708, wrist_2_joint = -1.5708 }

[controller]
kind = "pd"
kp = [400.0, 3000.0, 2000.0, 100.0, 100.0, 50.0]
kd = [40.0, 110.0, 90.0, 10.0, 10.0, 5.0]
feedforward = "inverse_dynamics"

[simulation]
horizon = 3.0

[task]
duration = 3.0
reference = { shoulder_lift_joint = { waypoints = [[0.0, -1.0], [0.8, -0.4], [1.4, -0.4], [2.4, -1.2], [3.0, -1.0]], profile = "minimum_jerk" }, elbow_joint = { waypoints = [[0.0, 1.0], [0.8, 0.3], [1.4, 0.3], [2.4, 1.3], [3.0, 1.0]] } }
"#;

const DOUBLE_PENDULUM: &str = r#"
[plant]
kind = "urdf"
file = "robots/double_pendulum/double_pendulum.urdf"

[controller]
kind = "computed_torque"
kp = 100.0
kd = 20.0

[simulation]
horizon = 3.0

[task]
reference = { joint1 = "0.5*sin(2*pi*0.8*t)", joint2 = "0.3*cos(3*t) - 0.3*exp(-t)" }
"#;

/// The task's reference, the inverse dynamics, the feed-forwards and the controller at zero
/// error, sample by sample.
fn check(case: &Case, text: &str) {
    let p = load(text);
    let codesign::plant::Plant::Urdf(robot) = &p.plant else {
        panic!("a URDF plant")
    };
    let names: Vec<&str> = robot
        .robot()
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(names, case.joints, "joint order");
    let model = robot.model();
    let damping: Vec<f64> = model.joints().iter().map(|j| j.friction.damping).collect();
    assert_eq!(damping, case.damping);
    let task = p.task.as_ref().expect("the task");
    let dynamics = p.controller.law().dynamics().expect("nominal dynamics");
    let n = case.joints.len();
    let mut point = ReferencePoint::at_rest(&p.x_eq);
    let mut s = p.controller.scratch();
    let mut ws = solvers::rbd::Workspace::new(n);
    let (mut tau, mut u, mut dz) = (vec![0.0; n], vec![0.0; n], vec![]);
    let mut worst = [0.0f64; 5];
    for smp in &case.samples {
        task.point_at(smp.t, &mut point);
        let (q, v) = point.x.split_at(n);
        let a = &point.xdot[n..];
        worst[0] = worst[0].max(rel(q, &smp.q)).max(rel(v, &smp.v));
        worst[1] = worst[1].max(rel(a, &smp.a));
        dynamics.inverse_dynamics(&smp.q, &smp.v, &smp.a, &mut ws, &mut tau);
        worst[2] = worst[2].max(rel(&tau, &smp.tau));
        dynamics.feedforward(Feedforward::InverseDynamics, &point, &mut s, &mut u);
        worst[3] = worst[3].max(rel(&u, &smp.tau));
        dynamics.feedforward(Feedforward::Gravity, &point, &mut s, &mut u);
        worst[3] = worst[3].max(rel(&u, &smp.gravity));
        // on the reference the feedback is zero: the controller applies what the motion needs
        let x = point.x.clone();
        p.controller.track(&x, &point, &[], &mut s, &mut u, &mut dz);
        worst[4] = worst[4].max(rel(&u, &smp.tau));
    }
    assert!(worst[0] < 1e-13, "q, qd of the reference: {worst:?}");
    assert!(worst[1] < 1e-12, "qdd of the reference: {worst:?}");
    assert!(worst[2] < 1e-12, "inverse dynamics: {worst:?}");
    assert!(worst[3] < 1e-12, "feed-forward: {worst:?}");
    assert!(worst[4] < 1e-12, "controller on the reference: {worst:?}");
}

#[test]
fn ur5_pick_and_place_torques_match_pinocchio() {
    let r = reference();
    assert!(r.ur5.samples.len() > 60);
    // the motion is not trivial: the shoulder needs tens of N m, changing along the cycle
    let shoulder: Vec<f64> = r.ur5.samples.iter().map(|s| s.tau[1]).collect();
    let (lo, hi) = shoulder
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    assert!(hi - lo > 10.0, "{lo} .. {hi}");
    check(&r.ur5, UR5);
}

#[test]
fn double_pendulum_with_damping_matches_pinocchio_plus_damping() {
    let r = reference();
    assert!(r.double_pendulum.damping.iter().all(|&d| d > 0.0));
    check(&r.double_pendulum, DOUBLE_PENDULUM);
}
