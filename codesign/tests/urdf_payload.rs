//! `plant.payload` against Pinocchio 4.1: the UR5 with a point mass at a point of a link frame
//! (the tool flange `tool0`, reached through fixed joints, and the forearm), reference values
//! committed in `tests/data/pinocchio/payload_reference.json` by `make_payload_reference.py`
//! (Pinocchio adds the mass to the parent joint's inertia; CI needs no Pinocchio). RNEA, the
//! gravity torque and M(q) agree to 1e-9 relative at seeded random states, and the nominal
//! model (no payload) differs from the loaded one by far more than that.

use std::path::PathBuf;

use codesign::plant::{UrdfPlant, UrdfPlantSettings};
use codesign::urdf::Payload;
use nalgebra::DMatrix;
use serde::Deserialize;
use solvers::rbd::{Workspace, crba, gravity_torque, rnea};

const TOL: f64 = 1e-9;

#[derive(Deserialize)]
struct Reference {
    urdf: String,
    joints: Vec<String>,
    payloads: Vec<Payload>,
    states: Vec<State>,
}

#[derive(Deserialize)]
struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    nominal: Figures,
    payloads: Vec<Figures>,
}

#[derive(Deserialize)]
struct Figures {
    rnea: Vec<f64>,
    gravity_torque: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn rel(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let d: f64 = got.iter().zip(want).map(|(g, w)| (g - w).powi(2)).sum();
    let n: f64 = want.iter().map(|w| w * w).sum();
    (d / n.max(1e-300)).sqrt()
}

fn figures(plant: &UrdfPlant, s: &State) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let model = plant.model();
    let n = model.nv();
    let mut ws = Workspace::new(n);
    let mut tau = vec![0.0; n];
    rnea(model, &mut ws, &s.q, &s.v, &s.a, &mut tau);
    let mut g = vec![0.0; n];
    gravity_torque(model, &mut ws, &s.q, &mut g);
    let mut m = DMatrix::zeros(n, n);
    crba(model, &mut ws, &s.q, &mut m);
    (tau, g, m.transpose().as_slice().to_vec())
}

fn plant(r: &Reference, payload: Option<Payload>) -> UrdfPlant {
    let settings = UrdfPlantSettings {
        payload,
        ..Default::default()
    };
    let p = UrdfPlant::load(&root().join(&r.urdf), settings).expect("UR5 loads");
    let names: Vec<&str> = p.robot().joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, r.joints, "joint order is Pinocchio's");
    p
}

#[test]
fn ur5_with_a_payload_matches_pinocchio_with_the_same_payload() {
    let text = std::fs::read_to_string(
        root().join("codesign/tests/data/pinocchio/payload_reference.json"),
    )
    .expect("reference file");
    let r: Reference = serde_json::from_str(&text).expect("reference JSON");
    let nominal = plant(&r, None);
    for (k, p) in r.payloads.iter().enumerate() {
        let loaded = plant(&r, Some(p.clone()));
        for (i, s) in r.states.iter().enumerate() {
            let want = &s.payloads[k];
            let (tau, g, m) = figures(&loaded, s);
            let flat: Vec<f64> = want.mass_matrix.iter().flatten().copied().collect();
            let e = [
                rel(&tau, &want.rnea),
                rel(&g, &want.gravity_torque),
                rel(&m, &flat),
            ];
            assert!(e.iter().all(|&e| e < TOL), "payload {k}, state {i}: {e:?}");
            // the payload matters: the nominal model is far from the loaded reference
            let (tau0, g0, _) = figures(&nominal, s);
            assert!(rel(&tau0, &s.nominal.rnea) < TOL, "nominal state {i}");
            assert!(
                rel(&g0, &want.gravity_torque) > 1e-3,
                "payload {k} changes g(q)"
            );
            assert!(rel(&tau0, &want.rnea) > 1e-4, "payload {k} changes RNEA");
        }
    }
}

#[test]
fn a_payload_on_an_unknown_link_or_with_a_bad_mass_is_refused_by_name() {
    let r: Reference = serde_json::from_str(
        &std::fs::read_to_string(
            root().join("codesign/tests/data/pinocchio/payload_reference.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let load = |p: Payload| {
        UrdfPlant::load(
            &root().join(&r.urdf),
            UrdfPlantSettings {
                payload: Some(p),
                ..Default::default()
            },
        )
        .unwrap_err()
        .to_string()
    };
    let e = load(Payload {
        link: "gripper".into(),
        mass: 1.0,
        com: [0.0; 3],
    });
    assert!(
        e.contains("payload.link") && e.contains("\"gripper\"") && e.contains("tool0"),
        "{e}"
    );
    let e = load(Payload {
        link: "tool0".into(),
        mass: -1.0,
        com: [0.0; 3],
    });
    assert!(e.contains("payload.mass") && e.contains(">= 0"), "{e}");
    let e = load(Payload {
        link: "tool0".into(),
        mass: 1.0,
        com: [f64::NAN, 0.0, 0.0],
    });
    assert!(e.contains("payload.com"), "{e}");
}
