//! Closed-loop trials against references: the exact path against expm, the RK4 and Dopri5 paths
//! against the exact path on a linear loop, pulses, limits and noise determinism.

#![allow(clippy::needless_range_loop)] // matrix indexing reads clearer in tests

use codesign::control::{Controller, ControllerOrigin};
use codesign::plant::{CartPole, CartPoleParams, Plant, StateSpace};
use codesign::sim::{
    Disturbance, FailReason, LimitKind, LoopSpec, Method, NoiseModel, Prepared, Pulse, SimSettings,
    StateLimit, StateNoise, TrialStatus,
};
use nalgebra::DMatrix;

fn paper_ab() -> (DMatrix<f64>, DMatrix<f64>) {
    (
        solvers::test_models::paper::a(),
        solvers::test_models::paper::b(),
    )
}

fn paper_plant() -> Plant {
    let (a, b) = paper_ab();
    Plant::StateSpace(StateSpace::new(a, b, None, vec![]).unwrap())
}

fn gain(k: &[f64], period: Option<f64>) -> Controller {
    Controller::new(
        DMatrix::from_row_slice(1, k.len(), k),
        vec![0.0; k.len()],
        vec![0.0],
        None,
        period,
        ControllerOrigin::Given,
    )
    .unwrap()
}

const K: [f64; 4] = [-3.16228, -6.59902, 66.48990, 14.80103];

/// Indices of the DoFs of the small plants here.
const EVERY_DOF: [usize; 8] = [0, 1, 2, 3, 4, 5, 6, 7];

fn spec<'a>(
    plant: &'a Plant,
    c: &'a Controller,
    limits: &'a [StateLimit],
    x_eq: &'a [f64],
) -> LoopSpec<'a> {
    LoopSpec {
        plant,
        controller: c,
        delta_a: None,
        forces: &[],
        limits,
        x_eq,
        task: None,
        // every DoF (the pulse tests push them)
        pushed: &EVERY_DOF[..plant.dofs().len()],
    }
}

#[test]
fn exact_path_matches_expm_of_the_closed_loop() {
    let p = paper_plant();
    let c = gain(&K, None);
    let x_eq = [0.0; 4];
    let s = SimSettings::default();
    let prep = Prepared::new(&spec(&p, &c, &[], &x_eq), &s).unwrap();
    assert!(prep.is_exact());
    let d = Disturbance {
        name: "t".into(),
        offset: vec![0.0, 0.0, 0.2, 0.0],
        pulses: vec![],
    };
    let tr = prep.run(&d, &NoiseModel::default(), 1);
    assert!(tr.status.is_ok());
    assert_eq!(tr.rows, 2001);
    let (a, b) = paper_ab();
    let acl = &a - &b * DMatrix::from_row_slice(1, 4, &K);
    let x0 = nalgebra::DVector::from_column_slice(&[0.0, 0.0, 0.2, 0.0]);
    for k in (0..2001).step_by(50) {
        let xt = (&acl * (k as f64 * 0.002)).exp() * &x0;
        for i in 0..4 {
            assert!((tr.x[k * 4 + i] - xt[i]).abs() < 1e-9, "k={k} i={i}");
        }
    }
}

#[test]
fn rk4_and_dopri5_paths_match_the_exact_path_on_a_linear_loop() {
    let p = paper_plant();
    let x_eq = [0.0; 4];
    let d = Disturbance {
        name: "pulse".into(),
        offset: vec![0.0, 0.0, 0.05, 0.0],
        pulses: vec![],
    };
    // sampled: exact vs RK4 (held input)
    let cs = gain(&K, Some(0.002));
    let exact = Prepared::new(&spec(&p, &cs, &[], &x_eq), &SimSettings::default()).unwrap();
    let rk = Prepared::new(
        &spec(&p, &cs, &[], &x_eq),
        &SimSettings {
            method: Method::Rk4,
            substeps: 4,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(exact.is_exact() && !rk.is_exact());
    let a = exact.run(&d, &NoiseModel::default(), 1);
    let b = rk.run(&d, &NoiseModel::default(), 1);
    assert!(
        a.status.is_ok() && b.status.is_ok(),
        "{:?} {:?}",
        a.status,
        b.status
    );
    let err =
        a.x.iter()
            .zip(&b.x)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    assert!(err < 1e-7, "rk4 vs exact {err}");
    // continuous: exact vs Dopri5
    let cc = gain(&K, None);
    let exact = Prepared::new(&spec(&p, &cc, &[], &x_eq), &SimSettings::default()).unwrap();
    let dp = Prepared::new(
        &spec(&p, &cc, &[], &x_eq),
        &SimSettings {
            method: Method::Dopri5,
            ..Default::default()
        },
    )
    .unwrap();
    let a = exact.run(&d, &NoiseModel::default(), 1);
    let b = dp.run(&d, &NoiseModel::default(), 1);
    let err =
        a.x.iter()
            .zip(&b.x)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    assert!(err < 1e-6, "dopri5 vs exact {err}");
}

#[test]
fn nonlinear_cart_pole_under_gains_stays_near_upright_after_a_small_pulse() {
    let p = Plant::CartPole(
        CartPole::new(CartPoleParams {
            cart_mass: 1.4,
            ..Default::default()
        })
        .unwrap(),
    );
    let c = gain(&[-10.0, -30.0, 100.0, 25.0], Some(0.002));
    let x_eq = [0.0; 4];
    let limits = [StateLimit {
        state: 0,
        name: "x".into(),
        lo: -0.35,
        hi: 0.35,
        kind: LimitKind::Rail,
    }];
    let prep = Prepared::new(
        &spec(&p, &c, &limits, &x_eq),
        &SimSettings {
            horizon: 6.0,
            ..Default::default()
        },
    )
    .unwrap();
    let d = Disturbance {
        name: "p".into(),
        offset: vec![0.0; 4],
        pulses: vec![Pulse {
            dof: 0,
            magnitude: 5.68,
            start: 0.5,
            duration: 0.2,
        }],
    };
    let tr = prep.run(&d, &NoiseModel::default(), 1);
    let xmax = tr.state(0).map(f64::abs).fold(0.0, f64::max);
    let thmax = tr.state(2).map(f64::abs).fold(0.0, f64::max);
    let last: Vec<f64> = (0..4).map(|i| tr.state(i).last().unwrap()).collect();
    assert!(
        tr.status.is_ok(),
        "{:?} xmax {xmax} thmax {thmax}",
        tr.status
    );
    assert_eq!(tr.rows, 3001, "the whole 6 s horizon");
    // the 5.68 N, 0.2 s pulse tips the pole by a few degrees (it acts: > 0.01 rad) and the
    // loop keeps it near upright (< 0.1 rad) and the cart well inside its 0.35 m rail
    assert!(thmax > 0.01 && thmax < 0.1, "peak angle {thmax} rad");
    assert!(xmax < 0.2, "peak cart travel {xmax} m");
    // and after 5.3 s it is back upright, at rest, near the middle of the rail
    assert!(last[2].abs() < 1e-3 && last[3].abs() < 1e-2, "{last:?}");
    assert!(last[0].abs() < 0.02 && last[1].abs() < 0.02, "{last:?}");
}

#[test]
fn noise_is_deterministic_per_seed_and_differs_between_seeds() {
    let p = paper_plant();
    let c = gain(&K, Some(0.002));
    let x_eq = [0.0; 4];
    let prep = Prepared::new(&spec(&p, &c, &[], &x_eq), &SimSettings::default()).unwrap();
    let noise = NoiseModel {
        states: vec![
            StateNoise {
                std: 1e-3,
                resolution: 0.0
            };
            4
        ],
    };
    let d = Disturbance {
        name: "n".into(),
        offset: vec![0.0, 0.0, 0.1, 0.0],
        pulses: vec![],
    };
    let a = prep.run(&d, &noise, 42);
    let b = prep.run(&d, &noise, 42);
    let c2 = prep.run(&d, &noise, 43);
    assert_eq!(a.x, b.x);
    assert_ne!(a.x, c2.x);
}

#[test]
fn pulses_on_the_exact_path_match_dopri5_with_breakpoints() {
    let (a, b) = paper_ab();
    let dof = codesign::plant::state_space::StateSpaceDof {
        name: "pendulum".into(),
        position: 2,
        velocity: 3,
        force_input: Some(vec![0.0, 1.0352, 0.0, 10.352]),
        angular: true,
    };
    let p = Plant::StateSpace(StateSpace::new(a, b, None, vec![dof]).unwrap());
    let c = gain(&K, None);
    let x_eq = [0.0; 4];
    let d = Disturbance {
        name: "torque".into(),
        offset: vec![0.0; 4],
        pulses: vec![
            Pulse {
                dof: 0,
                magnitude: 0.3,
                start: 0.5,
                duration: 0.2,
            },
            Pulse {
                dof: 0,
                magnitude: -0.1,
                start: 1.001,
                duration: 0.3,
            },
        ],
    };
    let exact = Prepared::new(&spec(&p, &c, &[], &x_eq), &SimSettings::default()).unwrap();
    let dp = Prepared::new(
        &spec(&p, &c, &[], &x_eq),
        &SimSettings {
            method: Method::Dopri5,
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(exact.is_exact());
    let a = exact.run(&d, &NoiseModel::default(), 1);
    let b = dp.run(&d, &NoiseModel::default(), 1);
    let peak = a.x.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(peak > 1e-3);
    // edges on the grid are exact; the off-grid edge (1.001) is averaged over its step
    let err =
        a.x.iter()
            .zip(&b.x)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    assert!(err < 2e-4 * peak, "exact vs dopri5 {err} (peak {peak})");
    let on_grid: f64 = (0..500)
        .map(|k| (a.x[k * 4 + 2] - b.x[k * 4 + 2]).abs())
        .fold(0.0, f64::max);
    assert!(on_grid < 1e-8, "{on_grid}");
}

#[test]
fn a_pulse_at_a_dof_the_exact_path_was_not_prepared_for_fails_the_trial() {
    // the loop prepared for no pulsed DoF (its forcing columns left out), then run with a pulse
    let (a, b) = paper_ab();
    let dof = codesign::plant::state_space::StateSpaceDof {
        name: "pendulum".into(),
        position: 2,
        velocity: 3,
        force_input: Some(vec![0.0, 1.0352, 0.0, 10.352]),
        angular: true,
    };
    let p = Plant::StateSpace(StateSpace::new(a, b, None, vec![dof]).unwrap());
    let c = gain(&K, None);
    let x_eq = [0.0; 4];
    let unprepared = LoopSpec {
        pushed: &[],
        ..spec(&p, &c, &[], &x_eq)
    };
    let prep = Prepared::new(&unprepared, &SimSettings::default()).unwrap();
    assert!(prep.is_exact());
    let push = Disturbance {
        name: "torque".into(),
        offset: vec![0.0; 4],
        pulses: vec![Pulse {
            dof: 0,
            magnitude: 0.3,
            start: 0.5,
            duration: 0.2,
        }],
    };
    let tr = prep.run(&push, &NoiseModel::default(), 1);
    assert_eq!(
        tr.status,
        TrialStatus::Failed {
            reason: FailReason::UnpreparedPulse { dof: 0 },
            t: 0.0
        }
    );
    // a release without pulses runs on the same loop, and equals the one prepared for the pulse
    let release = Disturbance {
        name: "release".into(),
        offset: vec![0.0, 0.0, 0.05, 0.0],
        pulses: vec![],
    };
    let full = Prepared::new(&spec(&p, &c, &[], &x_eq), &SimSettings::default()).unwrap();
    let a = prep.run(&release, &NoiseModel::default(), 1);
    let b = full.run(&release, &NoiseModel::default(), 1);
    assert!(a.status.is_ok());
    let d =
        a.x.iter()
            .zip(&b.x)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    assert!(d < 1e-12, "{d}");
}
