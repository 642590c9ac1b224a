//! `[plant] kind = "urdf"` in a problem file: the keys reach the plant, the opt-in limits become
//! the controller's saturation and state limits (explicit settings win), the feed-forward is the
//! controller's `u_ref` and the LQR is designed at it, locking brings a large robot under the
//! simulator's channel limit, and errors are located at the key that caused them.

use std::path::PathBuf;

use codesign::plant::Plant;
use codesign::problem::{Problem, ProblemError, Source};
use codesign::sim::LimitKind;

fn robots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems/robots")
}

fn load(text: &str) -> Result<Problem, ProblemError> {
    let src = Source {
        name: "test.toml",
        text,
    };
    Problem::from_source(&src, "test", Some(&robots()))
}

const UR5_POSE: &str = "operating_point = { shoulder_lift_joint = -1.0, elbow_joint = 1.0 }";

fn ur5(plant_extra: &str, rest: &str) -> String {
    format!(
        "[plant]\nkind = \"urdf\"\nfile = \"ur5/ur5_robot.urdf\"\n{UR5_POSE}\n{plant_extra}\n\n[controller]\nkind = \"lqr\"\nq = 1.0\nr = 0.01\n{rest}\n"
    )
}

#[test]
fn effort_limits_become_the_saturation_unless_the_controller_sets_one() {
    let p = load(&ur5("effort_limits = true", "")).unwrap();
    assert_eq!(
        p.controller.saturation,
        Some(vec![150.0, 150.0, 150.0, 28.0, 28.0, 28.0])
    );
    let p = load(&ur5("effort_limits = true", "saturation = 100.0")).unwrap();
    assert_eq!(p.controller.saturation, Some(vec![100.0; 6]));
    let p = load(&ur5("", "")).unwrap();
    assert_eq!(p.controller.saturation, None);
}

#[test]
fn a_feed_forward_beyond_the_effort_limit_is_an_error() {
    // the double pendulum's file writes effort="0" (no limit): the key names the joint
    let text = "[plant]\nkind = \"urdf\"\nfile = \"double_pendulum/double_pendulum.urdf\"\neffort_limits = true\n[controller]\nkind = \"gains\"\nk = [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]\n";
    let e = load(text).unwrap_err().to_string();
    assert!(
        e.contains("plant.effort_limits") && e.contains("joint1"),
        "{e}"
    );
    // the UR5's wrist would need more than its 28 N m to hold a heavier arm: fake it by
    // stronger gravity
    let e = load(&ur5(
        "effort_limits = true\ngravity = [0.0, 0.0, -60.0]",
        "",
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("plant.effort_limits") && e.contains("beyond its <limit effort> 150"),
        "{e}"
    );
}

#[test]
fn position_limits_become_state_limits_and_explicit_limits_win() {
    let p = load(&ur5(
        "position_limits = true",
        "[limits]\nelbow_joint = [0.5, 1.5]",
    ))
    .unwrap();
    let find = |name: &str| p.limits.iter().find(|l| l.name == name).unwrap();
    let elbow = find("elbow_joint");
    assert_eq!((elbow.lo, elbow.hi), (0.5, 1.5));
    let lift = find("shoulder_lift_joint");
    assert!(
        (lift.lo + 2.0 * std::f64::consts::PI).abs() < 1e-9,
        "{lift:?}"
    );
    assert_eq!(lift.kind, LimitKind::Angle);
    assert_eq!(p.limits.len(), 6, "every joint of the UR5 has a range");
    assert_eq!(
        p.limits.iter().filter(|l| l.name == "elbow_joint").count(),
        1
    );
    // off by default
    assert!(load(&ur5("", "")).unwrap().limits.is_empty());
    // with them on, the pose must lie strictly inside
    let e = load(&ur5(
        "position_limits = true\nlocked = { wrist_1_joint = 0.0 }",
        "",
    ));
    assert!(e.is_ok());
    let text = ur5("position_limits = true", "").replace("elbow_joint = 1.0", "elbow_joint = 3.2");
    let e = load(&text).unwrap_err().to_string();
    assert!(
        e.contains("plant.operating_point.elbow_joint") && e.contains("outside"),
        "{e}"
    );
}

#[test]
fn the_lqr_is_designed_at_the_feed_forward() {
    let p = load(&ur5("", "")).unwrap();
    let u0 = p.plant.default_feedforward();
    assert_eq!(p.controller.u_ref, u0);
    assert!(u0[1] < -30.0);
    assert_eq!(p.x_eq, p.plant.default_equilibrium());
    let lin = p.plant.linearise(&p.x_eq, &u0);
    let codesign::control::ControllerOrigin::Lqr(d) = &p.controller.origin else {
        panic!("lqr")
    };
    let again = codesign::control::design_lqr(&lin.a, &lin.b, &d.spec).unwrap();
    assert!((&again.k - &p.controller.k).norm() < 1e-9 * again.k.norm());
    // at u = 0 the linearisation differs (the robot is not at rest there)
    let at_zero = p.plant.linearise(&p.x_eq, &[0.0; 6]);
    assert!((&at_zero.a - &lin.a).norm() > 1e-3 * lin.a.norm());
}

#[test]
fn plant_keys_reach_the_plant() {
    let p = load(&ur5(
        "actuated = [\"shoulder_lift_joint\", \"elbow_joint\"]\nlocked = { shoulder_pan_joint = 0.0, wrist_1_joint = -1.5708, wrist_2_joint = -1.5708, wrist_3_joint = 0.0 }\ngravity = [0.0, 0.0, -9.80665]\ncoulomb_smoothing = 0.02\nfeedforward_includes_components = false",
        "",
    ))
    .unwrap();
    let Plant::Urdf(u) = &p.plant else {
        panic!("urdf")
    };
    assert_eq!(u.inputs(), ["shoulder_lift_joint", "elbow_joint"]);
    assert_eq!(p.plant.dofs().len(), 2);
    assert_eq!(p.plant.state_names()[0], "shoulder_lift_joint");
    assert_eq!(p.plant.state_names()[2], "shoulder_lift_joint_dot");
    assert!(p.plant.dofs().iter().all(|d| d.angular && d.accepts_force));
    assert_eq!(u.model().gravity()[2], -9.80665);
    assert_eq!(u.settings().coulomb_smoothing, 0.02);
    assert!(!u.settings().feedforward_includes_components);
    assert_eq!(p.plant.input_names(), u.inputs());
}

#[test]
fn prismatic_joints_are_not_angular() {
    let plant =
        codesign::plant::UrdfPlant::load(&robots().join("panda/panda.urdf"), Default::default())
            .unwrap();
    let angular: Vec<bool> = Plant::Urdf(plant)
        .dofs()
        .iter()
        .map(|d| d.angular)
        .collect();
    assert_eq!(
        angular,
        [true, true, true, true, true, true, true, false, false]
    );
}

#[test]
fn baxter_loads_whole_and_locking_freezes_joints() {
    let joints = [
        "head_pan",
        "left_s0",
        "left_s1",
        "left_e0",
        "left_e1",
        "left_w0",
        "left_w1",
        "left_w2",
        "l_gripper_l_finger_joint",
        "l_gripper_r_finger_joint",
    ];
    let base = "[plant]\nkind = \"urdf\"\nfile = \"baxter/baxter.urdf\"\n";
    let gains = |n: usize| {
        let row = format!("[{}]", vec!["0.0"; 2 * n].join(", "));
        format!(
            "[controller]\nkind = \"gains\"\nk = [{}]\n",
            vec![row; n].join(", ")
        )
    };
    // 19 DoFs (past the 16 channels the simulator once had)
    let p = load(&format!("{base}{}", gains(19))).unwrap();
    assert_eq!(
        (p.plant.dofs().len(), p.plant.nx(), p.plant.nu()),
        (19, 38, 19)
    );
    let locked: Vec<String> = joints.iter().map(|j| format!("{j} = 0.0")).collect();
    let text = format!("{base}locked = {{ {} }}\n{}", locked.join(", "), gains(9));
    let p = load(&text).unwrap();
    assert_eq!(p.plant.dofs().len(), 9);
}

#[test]
fn errors_are_located_at_the_key() {
    let at = |text: &str| load(text).unwrap_err();
    let e = at("[plant]\nkind = \"urdf\"\n[controller]\nkind = \"gains\"\nk = 0.0\n");
    assert_eq!(e.key.as_deref(), Some("plant.file"));
    assert!(e.message.contains("missing"));
    let e = at(&ur5("gravity = [0.0, -9.81]", ""));
    assert_eq!(e.key.as_deref(), Some("plant.gravity"));
    assert!(e.message.contains("expected 3"));
    let e = at(&ur5("locked = { elbow = 0.0 }", ""));
    assert_eq!(e.key.as_deref(), Some("plant.locked"));
    assert!(
        e.message.contains("\"elbow\"") && e.message.contains("elbow_joint"),
        "{e}"
    );
    let e = at(&ur5("coulomb_smoothing = -1.0", ""));
    assert_eq!(e.key.as_deref(), Some("plant.coulomb_smoothing"));
    assert!(e.location.is_some());
    let e = at(&ur5("actuated = [\"elbow_joint\"]", ""));
    // the shoulder carries gravity and is not actuated: no equilibrium
    assert_eq!(e.key.as_deref(), Some("plant.operating_point"));
    assert!(e.message.contains("shoulder_lift_joint"), "{e}");
}
