//! Components at the joints of a URDF robot: the torque enters at its joint in the nonlinear
//! trial and in the linearisation, checked against an independent computation (Pinocchio's
//! `aba` integrated by scipy, and `computeABADerivatives` with the spring's stiffness by the chain
//! rule: `tests/data/pinocchio/make_spring_reference.py`, output committed); the feed-forward of
//! an arm with a preloaded spring at an actuated joint holds it still with less torque; and a
//! component force that turns undefined fails the trial with the law's diagnosis.

use std::path::PathBuf;
use std::sync::Arc;

use codesign::component_law::{AppliedForce, ForceLaw, ForceTable, TableExtrapolation, TableLaw};
use codesign::control::{Controller, ControllerOrigin};
use codesign::plant::{Plant, UrdfPlant, UrdfPlantSettings};
use codesign::sim::{
    Disturbance, FailReason, LoopSpec, NoiseModel, Prepared, SimSettings, TrialStatus,
    effective_linear,
};
use nalgebra::DMatrix;
use serde::Deserialize;

#[derive(Deserialize)]
struct Reference {
    q0: Vec<f64>,
    u0: Vec<f64>,
    trial: TrialRef,
    linearisation: LinRef,
}

#[derive(Deserialize)]
struct TrialRef {
    k: f64,
    q_rest: f64,
    x0: Vec<f64>,
    dt: f64,
    horizon: f64,
    x: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct LinRef {
    k: f64,
    q_rest: f64,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    e: Vec<Vec<f64>>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn reference() -> Reference {
    let p = root().join("codesign/tests/data/pinocchio/spring_reference.json");
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

fn matrix(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

/// The hanging acrobot of the reference (joint2 actuated, elbow bent, joint1 balanced).
fn acrobot(q0: &[f64]) -> Plant {
    let file = root().join("problems/robots/double_pendulum/double_pendulum.urdf");
    let settings = UrdfPlantSettings {
        actuated: Some(vec!["joint2".into()]),
        operating_point: [("joint1".to_string(), q0[0]), ("joint2".to_string(), q0[1])]
            .into_iter()
            .collect(),
        ..Default::default()
    };
    Plant::Urdf(UrdfPlant::load(&file, settings).unwrap())
}

/// The feed-forward-only controller: `u = u0` (zero gain).
fn feedforward_only(plant: &Plant) -> Controller {
    Controller::new(
        DMatrix::zeros(plant.nu(), plant.nx()),
        plant.default_equilibrium(),
        plant.default_feedforward(),
        None,
        None,
        ControllerOrigin::Given,
    )
    .unwrap()
}

fn spring(plant: &Plant, dof: usize, k: f64, q0: f64) -> AppliedForce {
    let d = &plant.dofs()[dof];
    AppliedForce {
        dof,
        position: d.position,
        velocity: d.velocity,
        law: ForceLaw::Linear { k, c: 0.0, q0 },
    }
}

fn offset_from(x_eq: &[f64], x0: &[f64]) -> Disturbance {
    Disturbance {
        name: "release".into(),
        offset: x0.iter().zip(x_eq).map(|(a, b)| a - b).collect(),
        pulses: Vec::new(),
    }
}

#[test]
fn a_spring_at_a_joint_moves_the_trial_as_pinocchio_says() {
    let r = reference();
    let plant = acrobot(&r.q0);
    assert!((plant.default_feedforward()[0] - r.u0[0]).abs() < 1e-12);
    let c = feedforward_only(&plant);
    let x_eq = plant.default_equilibrium();
    let forces = [spring(&plant, 1, r.trial.k, r.trial.q_rest)];
    let spec = LoopSpec {
        plant: &plant,
        controller: &c,
        delta_a: None,
        forces: &forces,
        limits: &[],
        x_eq: &x_eq,
        task: None,
        pushed: &every_dof(&plant),
    };
    let settings = SimSettings {
        horizon: r.trial.horizon,
        dt: r.trial.dt,
        rtol: 1e-11,
        atol: 1e-13,
        ..Default::default()
    };
    let prep = Prepared::new(&spec, &settings).unwrap();
    assert!(!prep.is_exact());
    let tr = prep.run(&offset_from(&x_eq, &r.trial.x0), &NoiseModel::default(), 1);
    assert_eq!(tr.status, TrialStatus::Completed);
    assert_eq!(tr.rows, r.trial.x.len());
    let mut worst: f64 = 0.0;
    for (k, want) in r.trial.x.iter().enumerate() {
        for (i, w) in want.iter().enumerate() {
            worst = worst.max((tr.x[k * 4 + i] - w).abs());
        }
    }
    assert!(
        worst < 1e-7,
        "trial differs from Pinocchio + scipy by {worst:e}"
    );
    // without the spring the trial is a different one (the spring did act)
    let spec0 = LoopSpec {
        forces: &[],
        ..spec.clone()
    };
    let tr0 = Prepared::new(&spec0, &settings).unwrap().run(
        &offset_from(&x_eq, &r.trial.x0),
        &NoiseModel::default(),
        1,
    );
    let last = r.trial.x.len() - 1;
    assert!((tr0.x[last * 4 + 1] - r.trial.x[last][1]).abs() > 1e-3);
}

#[test]
fn a_preloaded_spring_at_an_unactuated_joint_enters_the_linearisation() {
    let r = reference();
    let plant = acrobot(&r.q0);
    let c = feedforward_only(&plant);
    let x_eq = plant.default_equilibrium();
    let l = &r.linearisation;
    let forces = [spring(&plant, 0, l.k, l.q_rest)];
    let spec = LoopSpec {
        plant: &plant,
        controller: &c,
        delta_a: None,
        forces: &forces,
        limits: &[],
        x_eq: &x_eq,
        task: None,
        pushed: &every_dof(&plant),
    };
    // joint1 is not actuated: the preload cannot be compensated, the feed-forward stays u0
    assert_eq!(spec.feedforward(), plant.default_feedforward());
    let (a, b, e, _) = effective_linear(&spec);
    for (got, want, what) in [(&a, &l.a, "A"), (&b, &l.b, "B"), (&e, &l.e, "E")] {
        let d = rel(got, &matrix(want));
        assert!(
            d < 1e-9,
            "{what} differs from Pinocchio by {d:e} (relative)"
        );
    }
    // the static torque matters: linearising as if it were not there is off
    let bare = plant.linearise(&x_eq, &plant.default_feedforward());
    let mut a_bare = bare.a.clone();
    for i in 0..4 {
        a_bare[(i, 0)] -= bare.e[(i, 0)] * l.k;
    }
    assert!(rel(&a_bare, &matrix(&l.a)) > 1e-4);
}

/// The UR5 holding a pose, every joint actuated.
fn ur5() -> Plant {
    let file = root().join("problems/robots/ur5/ur5_robot.urdf");
    let settings = UrdfPlantSettings {
        operating_point: [
            ("shoulder_lift_joint".to_string(), -1.0),
            ("elbow_joint".to_string(), 1.0),
        ]
        .into_iter()
        .collect(),
        ..Default::default()
    };
    Plant::Urdf(UrdfPlant::load(&file, settings).unwrap())
}

#[test]
fn a_preloaded_spring_at_an_actuated_joint_takes_its_static_torque_off_the_feed_forward() {
    let plant = ur5();
    let u0 = plant.default_feedforward();
    assert!(u0[1] < -30.0, "the shoulder holds the arm up: {u0:?}");
    let x_eq = plant.default_equilibrium();
    // a spring whose torque at the pose is exactly the shoulder's gravity torque, with a little
    // stiffness of its own: t = -k (q - q_rest), q_rest = q0 + u0 / k
    let k = 40.0;
    let forces = [spring(&plant, 1, k, -1.0 + u0[1] / k)];
    let c = feedforward_only(&plant);
    let spec = LoopSpec {
        plant: &plant,
        controller: &c,
        delta_a: None,
        forces: &forces,
        limits: &[],
        x_eq: &x_eq,
        task: None,
        pushed: &every_dof(&plant),
    };
    let ff = spec.feedforward();
    assert!(
        ff[1].abs() < 1e-9,
        "the spring carries the shoulder: {ff:?}"
    );
    for i in [0, 2, 3, 4, 5] {
        assert_eq!(ff[i], u0[i]);
    }
    // with the spring and the reduced feed-forward the arm stays at its pose, no feedback
    let settings = SimSettings {
        horizon: 1.0,
        dt: 0.01,
        ..Default::default()
    };
    let still = Disturbance {
        name: "none".into(),
        offset: vec![0.0; 12],
        pulses: Vec::new(),
    };
    let tr = Prepared::new(&spec, &settings)
        .unwrap()
        .run(&still, &NoiseModel::default(), 1);
    assert_eq!(tr.status, TrialStatus::Completed);
    let last = &tr.x[(tr.rows - 1) * 12..];
    for (i, (x, e)) in last.iter().zip(&x_eq).enumerate() {
        assert!((x - e).abs() < 1e-9, "state {i} drifted: {x} vs {e}");
    }
    assert!(tr.u[(tr.rows - 1) * 6 + 1].abs() < 1e-9);
    // the linearisation is the bare robot's at u0 with the spring's stiffness through M^-1
    let (a, ..) = effective_linear(&spec);
    let bare = plant.linearise(&x_eq, &u0);
    let mut want = bare.a.clone();
    for i in 0..12 {
        want[(i, 1)] -= bare.e[(i, 1)] * k;
    }
    assert!(rel(&a, &want) < 1e-12);
    // opting out keeps the bare feed-forward: then the spring pushes the arm off its pose
    let file = root().join("problems/robots/ur5/ur5_robot.urdf");
    let Plant::Urdf(p) = &plant else {
        unreachable!()
    };
    let settings_off = UrdfPlantSettings {
        feedforward_includes_components: false,
        ..p.settings().clone()
    };
    let plant_off = Plant::Urdf(UrdfPlant::load(&file, settings_off).unwrap());
    let spec_off = LoopSpec {
        plant: &plant_off,
        ..spec.clone()
    };
    assert_eq!(spec_off.feedforward(), u0);
}

/// A one-DoF arm hanging from the shoulder, pushed past a table's range.
#[test]
fn an_undefined_component_force_fails_the_trial_with_the_laws_diagnosis() {
    let file = root().join("tests/fixtures/urdf/pendulum.urdf");
    let plant = Plant::Urdf(UrdfPlant::load(&file, UrdfPlantSettings::default()).unwrap());
    let c = feedforward_only(&plant);
    let x_eq = plant.default_equilibrium();
    let q: Vec<f64> = (0..=20).map(|i| -0.2 + 0.02 * i as f64).collect();
    let f: Vec<f64> = q.iter().map(|q| -2.0 * q).collect();
    let table = ForceTable::curve(q, f, TableExtrapolation::Error).unwrap();
    let d = &plant.dofs()[0];
    let law = ForceLaw::Table(TableLaw::new(Arc::new(table), 1.0));
    let forces = [AppliedForce {
        dof: 0,
        position: d.position,
        velocity: d.velocity,
        law,
    }];
    let spec = LoopSpec {
        plant: &plant,
        controller: &c,
        delta_a: None,
        forces: &forces,
        limits: &[],
        x_eq: &x_eq,
        task: None,
        pushed: &every_dof(&plant),
    };
    let swing = Disturbance {
        name: "swing".into(),
        offset: vec![0.5, 0.0],
        pulses: Vec::new(),
    };
    for settings in [
        SimSettings {
            horizon: 2.0,
            dt: 0.01,
            ..Default::default()
        },
        SimSettings {
            horizon: 2.0,
            dt: 0.01,
            method: codesign::sim::Method::Rk4,
            ..Default::default()
        },
    ] {
        let tr = Prepared::new(&spec, &settings)
            .unwrap()
            .run(&swing, &NoiseModel::default(), 1);
        let TrialStatus::Failed { reason, t } = &tr.status else {
            panic!("the trial should fail: {:?}", tr.status);
        };
        assert!(
            *t < 0.05,
            "fails at once (q = 0.5 is outside the table): t = {t}"
        );
        match reason {
            FailReason::Force { dof, message } => {
                assert_eq!(dof, "pivot");
                assert!(message.contains("outside the table"), "{message}");
            }
            other => panic!("expected a force failure, got {other}"),
        }
        assert!(reason.to_string().starts_with("undefined force at pivot: "));
    }
    // inside the table the same law runs to the end
    let small = Disturbance {
        offset: vec![0.1, 0.0],
        ..swing
    };
    let tr = Prepared::new(
        &spec,
        &SimSettings {
            horizon: 2.0,
            dt: 0.01,
            ..Default::default()
        },
    )
    .unwrap()
    .run(&small, &NoiseModel::default(), 1);
    assert_eq!(tr.status, TrialStatus::Completed);
}

/// Every DoF of `plant` (the exact path's forcing columns for pulses at any of them: the
/// linearisation's full `E`).
fn every_dof(plant: &Plant) -> Vec<usize> {
    (0..plant.dofs().len()).collect()
}
