//! The URDF plant: loading the vendored robots (missing meshes), typed errors naming file,
//! element and joint, energy conservation of the frictionless simulation, the gravity
//! feed-forward holding a pose under LQR, opt-in limits, locking, the Coulomb term in the
//! linearisation, and an allocation-free right-hand side.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use codesign::control::{Controller, ControllerOrigin, LqrSpec, design_lqr};
use codesign::plant::{Plant, UrdfPlant, UrdfPlantSettings};
use codesign::urdf::{UrdfDoc, UrdfError};
use nalgebra::DMatrix;
use solvers::ode::{Dopri5, Dopri5Settings, FnSystem, NoEvents, OdeStatus};

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only adds a thread-local counter (const-initialised,
// so touching it does not allocate).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn robot_file(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../problems/robots")
        .join(rel)
}

fn ur5_file() -> PathBuf {
    robot_file("ur5/ur5_robot.urdf")
}

fn pendulum_file() -> PathBuf {
    robot_file("double_pendulum/double_pendulum.urdf")
}

fn settings(op: &[(&str, f64)]) -> UrdfPlantSettings {
    UrdfPlantSettings {
        operating_point: op.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        ..UrdfPlantSettings::default()
    }
}

/// The double pendulum with its `<dynamics damping>` removed (frictionless).
fn frictionless_pendulum() -> UrdfPlant {
    let text = std::fs::read_to_string(pendulum_file()).unwrap();
    let text = text.replace("damping=\"0.05\"", "damping=\"0\"");
    let doc = UrdfDoc::parse(&text, Path::new("double_pendulum.urdf")).unwrap();
    UrdfPlant::from_doc(&doc, UrdfPlantSettings::default()).unwrap()
}

/// Integrates `x' = f(x, u(x))` over `[0, t_end]` on a grid of step `dt`; returns the rows.
fn simulate(
    plant: &Plant,
    control: impl Fn(&[f64], &mut [f64]),
    x0: &[f64],
    t_end: f64,
    dt: f64,
    rtol: f64,
) -> Vec<f64> {
    let n = plant.nx();
    let m = plant.nu();
    let tau = vec![0.0; plant.dofs().len()];
    let sys = FnSystem::new(n, |_t: f64, x: &[f64], dx: &mut [f64]| {
        let mut u = [0.0; 16];
        control(x, &mut u[..m]);
        plant.rhs(x, &u[..m], &tau, dx);
    });
    let steps = (t_end / dt).round() as usize;
    let grid: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    let mut out = vec![0.0; grid.len() * n];
    let settings = Dopri5Settings::default().with_tolerances(rtol, rtol * 1e-3);
    let mut ode = Dopri5::new(n, settings).unwrap();
    let res = ode
        .integrate(&sys, 0.0, x0, &grid, &mut out, &NoEvents, &[])
        .unwrap();
    assert_eq!(res.status, OdeStatus::Completed);
    out
}

#[test]
fn vendored_robots_load_although_their_meshes_are_missing() {
    for rel in [
        "double_pendulum/double_pendulum.urdf",
        "ur5/ur5_robot.urdf",
        "allegro_hand/allegro_right_hand.urdf",
        "kinova/kinova.urdf",
        "baxter/baxter.urdf",
        "panda/panda.urdf",
    ] {
        let file = robot_file(rel);
        let text = std::fs::read_to_string(&file).unwrap();
        let mesh = text
            .split("filename=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .expect("the file references a mesh");
        assert!(!Path::new(mesh).exists(), "{mesh}");
        let plant = UrdfPlant::load(&file, UrdfPlantSettings::default()).unwrap();
        assert_eq!(plant.nx(), 2 * plant.model().nv());
    }
}

#[test]
fn states_inputs_and_dofs_are_named_after_joints() {
    let p = Plant::Urdf(UrdfPlant::load(&ur5_file(), UrdfPlantSettings::default()).unwrap());
    assert_eq!(p.kind(), "urdf");
    assert!(!p.is_linear());
    assert_eq!((p.nx(), p.nu(), p.dofs().len()), (12, 6, 6));
    assert_eq!(p.state_names()[2], "elbow_joint");
    assert_eq!(p.state_names()[8], "elbow_joint_dot");
    let d = &p.dofs()[p.dof_index("elbow_joint").unwrap()];
    assert_eq!(
        (d.position, d.velocity, d.angular, d.accepts_force),
        (2, 8, true, true)
    );
}

#[test]
fn unknown_joint_in_operating_point_names_file_key_and_joint() {
    let e = UrdfPlant::load(&ur5_file(), settings(&[("elbow", 1.0)])).unwrap_err();
    match &e {
        UrdfError::UnknownJoint {
            file,
            key,
            joint,
            known,
        } => {
            assert_eq!(file, &ur5_file());
            assert_eq!((key.as_str(), joint.as_str()), ("operating_point", "elbow"));
            assert!(known.contains("elbow_joint"));
        }
        other => panic!("{other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("ur5_robot.urdf")
            && msg.contains("operating_point")
            && msg.contains("\"elbow\"")
    );
    let e = UrdfPlant::load(
        &ur5_file(),
        UrdfPlantSettings {
            actuated: Some(vec!["wrist_9".into()]),
            ..UrdfPlantSettings::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, UrdfError::UnknownJoint { ref key, .. } if key == "actuated"));
}

#[test]
fn unsupported_joint_type_names_file_line_and_joint() {
    let text = std::fs::read_to_string(ur5_file()).unwrap();
    for kind in ["floating", "planar"] {
        let bad = text.replace(
            "<joint name=\"elbow_joint\" type=\"revolute\">",
            &format!("<joint name=\"elbow_joint\" type=\"{kind}\">"),
        );
        let doc = UrdfDoc::parse(&bad, Path::new("robots/ur5.urdf")).unwrap();
        let e = UrdfPlant::from_doc(&doc, UrdfPlantSettings::default()).unwrap_err();
        assert_eq!(
            e,
            UrdfError::UnsupportedJoint {
                file: "robots/ur5.urdf".into(),
                line: 108,
                joint: "elbow_joint".into(),
                kind: kind.into(),
            }
        );
        assert!(
            e.to_string()
                .starts_with("robots/ur5.urdf:108: <joint name=\"elbow_joint\">")
        );
    }
}

#[test]
fn malformed_files_are_errors_naming_the_file() {
    let text = std::fs::read_to_string(ur5_file()).unwrap();
    let e = UrdfDoc::parse(&text[..text.len() / 2], Path::new("half.urdf")).unwrap_err();
    assert!(matches!(e, UrdfError::Xml { .. }));
    assert!(e.to_string().starts_with("half.urdf: malformed XML"), "{e}");
    let bad = text.replacen("<mass value=\"3.7\"/>", "<mass value=\"heavy\"/>", 1);
    let e = UrdfDoc::parse(&bad, Path::new("m.urdf"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.urdf:") && e.contains("<link name=\"shoulder_link\"> <inertial> <mass>"),
        "{e}"
    );
    let e = UrdfPlant::load(
        Path::new("/no/such/robot.urdf"),
        UrdfPlantSettings::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/no/such/robot.urdf: cannot read"),
        "{e}"
    );
}

#[test]
fn frictionless_free_motion_conserves_energy() {
    for plant in [
        frictionless_pendulum(),
        UrdfPlant::load(&ur5_file(), UrdfPlantSettings::default()).unwrap(),
    ] {
        let n = plant.model().nv();
        let mut x0 = vec![0.0; 2 * n];
        for i in 0..n {
            x0[i] = 0.4 + 0.3 * i as f64;
            x0[n + i] = 1.0 - 0.25 * i as f64;
        }
        let e0 = plant.energy(&x0);
        let p = Plant::Urdf(plant);
        let out = simulate(&p, |_, u| u.fill(0.0), &x0, 3.0, 0.01, 1e-10);
        let Plant::Urdf(plant) = &p else {
            unreachable!()
        };
        let scale = out
            .chunks(2 * n)
            .map(|x| plant.energy(&[&x[..n], &vec![0.0; n][..]].concat()) - e0)
            .fold(0.0f64, |a, e| a.max(e.abs()))
            .max(1e-3);
        let drift = out
            .chunks(2 * n)
            .map(|x| (plant.energy(x) - e0).abs())
            .fold(0.0, f64::max);
        assert!(
            drift < 1e-6 * scale,
            "nv = {n}: energy drift {drift:e} vs exchange {scale:e}"
        );
    }
}

#[test]
fn damping_dissipates_energy() {
    let plant = UrdfPlant::load(&pendulum_file(), UrdfPlantSettings::default()).unwrap();
    let x0 = [0.5, -0.3, 2.0, 1.0];
    let p = Plant::Urdf(plant.clone());
    let out = simulate(&p, |_, u| u.fill(0.0), &x0, 2.0, 0.01, 1e-10);
    let e: Vec<f64> = out.chunks(4).map(|x| plant.energy(x)).collect();
    assert!(e.windows(2).all(|w| w[1] <= w[0] + 1e-9));
    assert!(e[e.len() - 1] < e[0] - 1e-3);
}

#[test]
fn gravity_feedforward_and_lqr_hold_the_ur5_at_a_pose() {
    let op = [
        ("shoulder_lift_joint", -1.2),
        ("elbow_joint", 1.4),
        ("wrist_1_joint", -0.6),
    ];
    let p = Plant::Urdf(UrdfPlant::load(&ur5_file(), settings(&op)).unwrap());
    let (x0, u0) = (p.default_equilibrium(), p.default_feedforward());
    assert!(
        u0[1].abs() > 10.0,
        "the shoulder carries the arm: {}",
        u0[1]
    );
    // At (x0, u0) the plant is at rest.
    let mut dx = vec![1.0; 12];
    p.rhs(&x0, &u0, &[0.0; 6], &mut dx);
    assert!(dx.iter().all(|d| d.abs() < 1e-10), "{dx:?}");
    let lin = p.linearise(&x0, &u0);
    let spec = LqrSpec {
        q: DMatrix::from_diagonal(&nalgebra::DVector::from_fn(12, |i, _| {
            if i < 6 { 1e4 } else { 1.0 }
        })),
        r: DMatrix::identity(6, 6) * 0.01,
        discrete_period: None,
    };
    let design = design_lqr(&lin.a, &lin.b, &spec).unwrap();
    let hold = |u_ref: Vec<f64>| {
        let c = Controller::new(
            design.k.clone(),
            x0.clone(),
            u_ref,
            None,
            None,
            ControllerOrigin::Given,
        )
        .unwrap();
        let mut start = x0.clone();
        start[2] += 0.1;
        start[6] = 0.5;
        let out = simulate(&p, |x, u| c.control(x, u), &start, 5.0, 0.001, 1e-8);
        let last = &out[out.len() - 12..];
        last.iter()
            .zip(&x0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let with_ff = hold(u0.clone());
    let without_ff = hold(vec![0.0; 6]);
    assert!(with_ff < 1e-6, "with u0: {with_ff}");
    assert!(without_ff > 1e-3, "without u0 the arm sags: {without_ff}");
}

#[test]
fn operating_point_of_an_unactuated_joint_must_be_an_equilibrium() {
    // Acrobot-like: only the elbow is actuated. Upright (q = 0) is an equilibrium (the CAD
    // centres of mass sit microns off the axis; within the tolerance); 0.3 rad is not.
    let acrobot = |op: &[(&str, f64)]| {
        UrdfPlant::load(
            &pendulum_file(),
            UrdfPlantSettings {
                actuated: Some(vec!["joint2".into()]),
                ..settings(op)
            },
        )
    };
    let p = acrobot(&[]).unwrap();
    assert_eq!((p.nu(), p.u0().len()), (1, 1));
    assert!(p.gravity_at_operating_point()[0].abs() < 1e-4);
    let e = acrobot(&[("joint1", 0.3)]).unwrap_err().to_string();
    assert!(
        e.contains("not an equilibrium") && e.contains("\"joint1\""),
        "{e}"
    );
    let lin = Plant::Urdf(p).linearise(&[0.0; 4], &[0.0]);
    assert_eq!(lin.b.shape(), (4, 1));
    // Upright is unstable: A has an eigenvalue with positive real part.
    let eig = lin.a.complex_eigenvalues();
    assert!(eig.iter().any(|l| l.re > 1.0), "{eig}");
}

#[test]
fn limits_are_opt_in_and_checked() {
    let off = UrdfPlant::load(&ur5_file(), UrdfPlantSettings::default()).unwrap();
    assert_eq!(off.input_saturation().unwrap(), None);
    assert!(off.state_limits().is_empty());
    let on = UrdfPlantSettings {
        effort_limits: true,
        position_limits: true,
        ..UrdfPlantSettings::default()
    };
    let p = UrdfPlant::load(&ur5_file(), on.clone()).unwrap();
    assert_eq!(
        p.input_saturation().unwrap(),
        Some(vec![150.0, 150.0, 150.0, 28.0, 28.0, 28.0])
    );
    let lim = p.state_limits();
    assert_eq!(lim.len(), 6);
    assert_eq!((lim[2].name.as_str(), lim[2].state), ("elbow_joint", 2));
    assert!((lim[2].hi - std::f64::consts::PI).abs() < 1e-9);
    let outside = UrdfPlantSettings {
        operating_point: BTreeMap::from([("elbow_joint".into(), 4.0)]),
        ..on.clone()
    };
    let e = UrdfPlant::load(&ur5_file(), outside)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("operating_point.elbow_joint") && e.contains("outside"),
        "{e}"
    );
    // The double pendulum writes effort = 0 and lower = upper = 0: no usable limits.
    let dp = UrdfPlant::load(&pendulum_file(), on).unwrap();
    assert!(dp.state_limits().is_empty());
    let e = dp.input_saturation().unwrap_err().to_string();
    assert!(e.contains("joint1") && e.contains("effort"), "{e}");
}

#[test]
fn locked_joints_leave_the_state() {
    let s = UrdfPlantSettings {
        locked: BTreeMap::from([("wrist_2_joint".into(), 0.3), ("wrist_3_joint".into(), 0.0)]),
        ..UrdfPlantSettings::default()
    };
    let p = UrdfPlant::load(&ur5_file(), s.clone()).unwrap();
    assert_eq!(p.nx(), 8);
    assert!(!p.states.iter().any(|n| n.starts_with("wrist_2")));
    let e = UrdfPlant::load(
        &ur5_file(),
        UrdfPlantSettings {
            operating_point: BTreeMap::from([("wrist_3_joint".into(), 1.0)]),
            ..s
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("operating_point.wrist_3_joint") && e.contains("locked"),
        "{e}"
    );
}

#[test]
fn coulomb_friction_is_left_out_of_the_linearisation_unless_asked() {
    let file = robot_file("allegro_hand/allegro_right_hand.urdf");
    let lin = |keep: bool| {
        let s = UrdfPlantSettings {
            coulomb_in_linearisation: keep,
            ..UrdfPlantSettings::default()
        };
        let p = Plant::Urdf(UrdfPlant::load(&file, s).unwrap());
        p.linearise(&p.default_equilibrium(), &p.default_feedforward())
    };
    let (without, with) = (lin(false), lin(true));
    let Plant::Urdf(p) = Plant::Urdf(UrdfPlant::load(&file, UrdfPlantSettings::default()).unwrap())
    else {
        unreachable!()
    };
    let n = p.model().nv();
    let eps = p.model().coulomb_smoothing();
    // with = without - Minv diag(F / eps) in the velocity block.
    let minv = without.e.rows(n, n).into_owned();
    let f = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        n,
        p.model().joints().iter().map(|j| j.friction.coulomb / eps),
    ));
    let expect = without.a.view((n, n), (n, n)) - &minv * f;
    let got = with.a.view((n, n), (n, n));
    assert!((got - &expect).norm() < 1e-9 * expect.norm());
}

#[test]
fn rhs_does_not_allocate_after_the_first_call() {
    let p = Plant::Urdf(UrdfPlant::load(&ur5_file(), UrdfPlantSettings::default()).unwrap());
    let x = [
        0.1, -0.7, 1.2, 0.3, -0.4, 0.9, 0.5, -0.2, 0.1, 0.3, 0.0, -0.6,
    ];
    let u = [1.0, 20.0, 5.0, 0.5, 0.1, 0.0];
    let tau = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let mut dx = [0.0; 12];
    p.rhs(&x, &u, &tau, &mut dx);
    let before = ALLOCS.with(Cell::get);
    for _ in 0..100 {
        p.rhs(&x, &u, &tau, &mut dx);
    }
    assert_eq!(ALLOCS.with(Cell::get) - before, 0);
    assert!(dx.iter().all(|v| v.is_finite()));
}
