//! One closed-loop trial of the paper's system over 4 s at 2 ms: exact discretisation, Dormand-
//! Prince on the linear loop, Dormand-Prince and RK4 (sampled, 500 Hz) on the nonlinear
//! cart-pole. Targets (issue 2, this 2-core machine): exact <= 20 us, nonlinear <= 300 us.

use codesign::control::{Controller, ControllerOrigin};
use codesign::plant::{CartPole, CartPoleParams, Plant, StateSpace};
use codesign::sim::{Disturbance, LoopSpec, Method, NoiseModel, Prepared, SimSettings};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;

use solvers::test_models::paper::{self as reference, K};

fn paper() -> Plant {
    Plant::StateSpace(StateSpace::new(reference::a(), reference::b(), None, vec![]).unwrap())
}

fn controller(period: Option<f64>) -> Controller {
    Controller::new(
        DMatrix::from_row_slice(1, 4, &K),
        vec![0.0; 4],
        vec![0.0],
        None,
        period,
        ControllerOrigin::Given,
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let d = Disturbance {
        name: "theta0".into(),
        offset: vec![0.0, 0.0, 0.2, 0.0],
        pulses: vec![],
    };
    let noise = NoiseModel::default();
    let x_eq = [0.0; 4];
    let lin = paper();
    let cont = controller(None);
    let sampled = controller(Some(0.002));
    let cp = Plant::CartPole(CartPole::new(CartPoleParams::default()).unwrap());
    let mk = |plant: &Plant, ctl: &Controller, method: Method| {
        let spec = LoopSpec {
            plant,
            controller: ctl,
            delta_a: None,
            forces: &[],
            limits: &[],
            x_eq: &x_eq,
            task: None,
            pushed: &[],
        };
        Prepared::new(
            &spec,
            &SimSettings {
                method,
                rtol: 1e-6,
                atol: 1e-9,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let exact = mk(&lin, &cont, Method::Exact);
    let exact_sampled = mk(&lin, &sampled, Method::Exact);
    let dopri_lin = mk(&lin, &cont, Method::Dopri5);
    let dopri_nl = mk(&cp, &cont, Method::Dopri5);
    let rk4_nl = mk(&cp, &sampled, Method::Rk4);
    let mut g = c.benchmark_group("trial_4s_2ms");
    g.bench_function("exact_continuous_lqr", |b| {
        b.iter(|| exact.run(&d, &noise, 1))
    });
    g.bench_function("exact_sampled_lqr", |b| {
        b.iter(|| exact_sampled.run(&d, &noise, 1))
    });
    g.bench_function("dopri5_linear", |b| b.iter(|| dopri_lin.run(&d, &noise, 1)));
    g.bench_function("dopri5_nonlinear_cart_pole", |b| {
        b.iter(|| dopri_nl.run(&d, &noise, 1))
    });
    g.bench_function("rk4_sampled_nonlinear_cart_pole", |b| {
        b.iter(|| rk4_nl.run(&d, &noise, 1))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
