//! The UR5 from URDF under LQR about a pose, held by the gravity feed-forward `u0 = g(q0)`:
//! one 5 s nonlinear trial at 1 ms output (5,001 rows) through the study's simulator
//! (`sim::Prepared`, Dormand-Prince, rtol 1e-6) and with `Dopri5` driven directly; plus one
//! right-hand side evaluation (ABA through `Plant::rhs`) and the exact linearisation.
//! Targets (issue 13): trial <= 20 ms.

use std::path::PathBuf;

use codesign::control::{Controller, ControllerOrigin, LqrSpec, design_lqr};
use codesign::plant::{Plant, UrdfPlant, UrdfPlantSettings};
use codesign::sim::{Disturbance, LoopSpec, Method, NoiseModel, Prepared, SimSettings};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};
use solvers::ode::{Dopri5, Dopri5Settings, FnSystem, NoEvents};

fn ur5() -> Plant {
    let file =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems/robots/ur5/ur5_robot.urdf");
    let settings = UrdfPlantSettings {
        operating_point: [
            ("shoulder_lift_joint", -1.2),
            ("elbow_joint", 1.4),
            ("wrist_1_joint", -0.6),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect(),
        ..UrdfPlantSettings::default()
    };
    Plant::Urdf(UrdfPlant::load(&file, settings).expect("UR5 loads"))
}

fn bench(c: &mut Criterion) {
    let plant = ur5();
    let (x0, u0) = (plant.default_equilibrium(), plant.default_feedforward());
    let lin = plant.linearise(&x0, &u0);
    let spec = LqrSpec {
        q: DMatrix::from_diagonal(&DVector::from_fn(12, |i, _| if i < 6 { 1e4 } else { 1.0 })),
        r: DMatrix::identity(6, 6) * 0.01,
        discrete_period: None,
    };
    let k = design_lqr(&lin.a, &lin.b, &spec).expect("LQR").k;
    let ctl = Controller::new(
        k,
        x0.clone(),
        u0.clone(),
        None,
        None,
        ControllerOrigin::Given,
    )
    .unwrap();
    let mut offset = vec![0.0; 12];
    offset[2] = 0.1;
    offset[6] = 0.5;
    let d = Disturbance {
        name: "elbow".into(),
        offset: offset.clone(),
        pulses: vec![],
    };
    let loop_spec = LoopSpec {
        plant: &plant,
        controller: &ctl,
        delta_a: None,
        forces: &[],
        limits: &[],
        x_eq: &x0,
        task: None,
        pushed: &[],
    };
    let settings = SimSettings {
        horizon: 5.0,
        dt: 0.001,
        method: Method::Dopri5,
        rtol: 1e-6,
        atol: 1e-9,
        ..Default::default()
    };
    let prepared = Prepared::new(&loop_spec, &settings).unwrap();
    let noise = NoiseModel::default();
    let mut g = c.benchmark_group("urdf_ur5");
    g.sample_size(20);
    g.bench_function("trial_5s_1ms_sim_prepared", |b| {
        b.iter(|| prepared.run(&d, &noise, 1))
    });

    let tau = [0.0; 6];
    let sys = FnSystem::new(12, |_t: f64, x: &[f64], dx: &mut [f64]| {
        let mut u = [0.0; 6];
        ctl.control(x, &mut u);
        plant.rhs(x, &u, &tau, dx);
    });
    let grid: Vec<f64> = (0..=5000).map(|i| i as f64 * 0.001).collect();
    let mut out = vec![0.0; grid.len() * 12];
    let mut ode = Dopri5::new(12, Dopri5Settings::default()).unwrap();
    let start: Vec<f64> = x0.iter().zip(&offset).map(|(a, b)| a + b).collect();
    g.bench_function("trial_5s_1ms_dopri5_direct", |b| {
        b.iter(|| {
            ode.integrate(&sys, 0.0, &start, &grid, &mut out, &NoEvents, &[])
                .unwrap()
                .stats
        })
    });
    let mut dx = [0.0; 12];
    g.sample_size(100);
    g.bench_function("rhs", |b| {
        b.iter(|| {
            plant.rhs(std::hint::black_box(&start), &u0, &tau, &mut dx);
            dx[6]
        })
    });
    g.bench_function("linearise", |b| b.iter(|| plant.linearise(&x0, &u0)));
    g.finish();
    let stats = ode
        .integrate(&sys, 0.0, &start, &grid, &mut out, &NoEvents, &[])
        .unwrap()
        .stats;
    eprintln!("dopri5 direct: {stats:?}");
}

criterion_group!(benches, bench);
criterion_main!(benches);
