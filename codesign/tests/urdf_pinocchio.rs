//! The URDF loader and `solvers::rbd` against Pinocchio 4.1: reference values committed in
//! `tests/data/pinocchio/*.json`, made by `tests/data/pinocchio/make_reference.py` from the
//! vendored URDFs in `problems/robots/` (CI needs no Pinocchio).
//!
//! Checked at seeded random states inside the joint limits, to 1e-9 relative (Frobenius norm):
//! joint order; M(q), g(q), RNEA and ABA; the derivatives of forward dynamics with the URDF's
//! viscous and Coulomb friction; and the plant's `u0` and linearisation `(A, B)` about random
//! operating points (damping entering as `-M^-1 D`). The double pendulum and the UR5 were the
//! robots the code was developed on; the hand (a tree), Kinova (continuous joints), Baxter (a
//! tree with prismatic joints) and Panda (prismatic, mimic) were held out.

use std::collections::BTreeMap;
use std::path::PathBuf;

use codesign::plant::{Plant, UrdfPlant, UrdfPlantSettings};
use codesign::urdf::{BuildOptions, UrdfDoc, build_robot};
use nalgebra::DMatrix;
use serde::Deserialize;
use solvers::rbd::{Workspace, aba, aba_derivatives, crba, gravity_torque, rnea};

const TOL: f64 = 1e-9;

#[derive(Deserialize)]
struct Reference {
    urdf: String,
    coulomb_smoothing: f64,
    joints: Vec<String>,
    damping: Vec<f64>,
    friction: Vec<f64>,
    states: Vec<State>,
    operating_points: Vec<OperatingPoint>,
}

#[derive(Deserialize)]
struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    gravity_torque: Vec<f64>,
    rnea: Vec<f64>,
    aba: Vec<f64>,
    qdd: Vec<f64>,
    ddq_dq: Vec<Vec<f64>>,
    ddq_dv: Vec<Vec<f64>>,
    minv: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct OperatingPoint {
    q0: Vec<f64>,
    u0: Vec<f64>,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn reference(robot: &str) -> Reference {
    let path = root().join(format!("codesign/tests/data/pinocchio/{robot}.json"));
    let text = std::fs::read_to_string(&path).expect("reference file");
    serde_json::from_str(&text).expect("reference JSON")
}

fn mat(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows.first().map_or(0, Vec::len), |i, j| {
        rows[i][j]
    })
}

fn vec_mat(v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(v.len(), 1, v)
}

/// Relative Frobenius error (absolute where the reference is zero).
fn rel(got: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    assert_eq!(got.shape(), want.shape());
    (got - want).norm() / want.norm().max(1e-12)
}

/// Worst relative error per quantity over all states and operating points of one robot.
fn check_robot(robot: &str) -> BTreeMap<&'static str, f64> {
    let r = reference(robot);
    let file = root().join(&r.urdf);
    let doc = UrdfDoc::read(&file).expect("vendored URDF loads (meshes are missing)");
    let opts = BuildOptions {
        coulomb_smoothing: r.coulomb_smoothing,
        ..BuildOptions::default()
    };
    let robot_model = build_robot(&doc, &opts).expect("model");
    let names: Vec<&str> = robot_model.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, r.joints, "{robot}: joint order");
    let model = &robot_model.model;
    let n = model.nv();
    for (i, j) in model.joints().iter().enumerate() {
        assert!(
            (j.friction.damping - r.damping[i]).abs() < 1e-15,
            "{robot}: damping"
        );
        assert!(
            (j.friction.coulomb - r.friction[i]).abs() < 1e-15,
            "{robot}: friction"
        );
    }
    let mut worst: BTreeMap<&'static str, f64> = BTreeMap::new();
    let mut note = |what: &'static str, e: f64| {
        let w = worst.entry(what).or_insert(0.0);
        *w = w.max(e);
    };
    let mut ws = Workspace::new(n);
    for s in &r.states {
        let mut m = DMatrix::zeros(n, n);
        crba(model, &mut ws, &s.q, &mut m);
        note("M", rel(&m, &mat(&s.mass_matrix)));
        let mut out = vec![0.0; n];
        gravity_torque(model, &mut ws, &s.q, &mut out);
        note("g", rel(&vec_mat(&out), &vec_mat(&s.gravity_torque)));
        rnea(model, &mut ws, &s.q, &s.v, &s.a, &mut out);
        note("rnea", rel(&vec_mat(&out), &vec_mat(&s.rnea)));
        aba(model, &mut ws, &s.q, &s.v, &s.tau, &mut out);
        note("aba", rel(&vec_mat(&out), &vec_mat(&s.aba)));
        let d = aba_derivatives(model, &s.q, &s.v, &s.tau).expect("derivatives");
        note(
            "qdd (friction)",
            rel(&vec_mat(d.qdd.as_slice()), &vec_mat(&s.qdd)),
        );
        note("ddq_dq", rel(&d.ddq_dq, &mat(&s.ddq_dq)));
        note("ddq_dv", rel(&d.ddq_dv, &mat(&s.ddq_dv)));
        note("Minv", rel(&d.minv, &mat(&s.minv)));
    }
    for op in &r.operating_points {
        let settings = UrdfPlantSettings {
            operating_point: r
                .joints
                .iter()
                .cloned()
                .zip(op.q0.iter().copied())
                .collect(),
            coulomb_smoothing: r.coulomb_smoothing,
            ..UrdfPlantSettings::default()
        };
        let plant = Plant::Urdf(UrdfPlant::from_doc(&doc, settings).expect("plant"));
        let u0 = plant.default_feedforward();
        note("u0", rel(&vec_mat(&u0), &vec_mat(&op.u0)));
        let lin = plant.linearise(&plant.default_equilibrium(), &u0);
        note("A", rel(&lin.a, &mat(&op.a)));
        note("B", rel(&lin.b, &mat(&op.b)));
    }
    println!("{robot} (nv = {n}): {worst:?}");
    for (what, e) in &worst {
        assert!(
            *e < TOL,
            "{robot}: {what} differs from Pinocchio by {e:e} (relative)"
        );
    }
    worst
}

#[test]
fn double_pendulum_matches_pinocchio() {
    check_robot("double_pendulum");
}

#[test]
fn ur5_matches_pinocchio() {
    check_robot("ur5");
}

#[test]
fn held_out_allegro_hand_tree_matches_pinocchio() {
    check_robot("allegro_hand");
}

#[test]
fn held_out_kinova_continuous_joints_match_pinocchio() {
    check_robot("kinova");
}

#[test]
fn held_out_baxter_tree_with_prismatic_joints_matches_pinocchio() {
    check_robot("baxter");
}

#[test]
fn held_out_panda_matches_pinocchio() {
    check_robot("panda");
}

// The large fixed-base robots of example-robot-data (stripped of meshes in tests/fixtures/urdf/,
// make_fixtures.py) and a generated 40-joint chain: past the 16 channels the simulator once had.

#[test]
fn unitree_g1_29_joints_matches_pinocchio() {
    check_robot("g1");
}

#[test]
fn icub_32_joints_with_unaligned_axes_matches_pinocchio() {
    check_robot("icub");
}

#[test]
fn talos_44_joints_with_mimic_and_coulomb_friction_matches_pinocchio() {
    check_robot("talos");
}

#[test]
fn generated_40_joint_chain_matches_pinocchio() {
    check_robot("chain40");
}
