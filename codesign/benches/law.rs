//! The cost of a user-defined force law on the trial's hot path (issue 14): one 4 s trial of the
//! nonlinear cart-pole (LQR, continuous: Dormand-Prince; sampled at 500 Hz: RK4) with a pivot
//! spring, the law evaluated at every stage. Built-in laws against expressions restating them,
//! a nonlinear expression, and a 401-point table. Target: an expression costs at most 1.5x the
//! built-in law.

use std::collections::BTreeMap;
use std::sync::Arc;

use codesign::component_law::{
    AppliedForce, ExpressionLaw, ForceLaw, ForceTable, TableExtrapolation, TableLaw,
};
use codesign::control::{Controller, ControllerOrigin};
use codesign::plant::{CartPole, CartPoleParams, Plant};
use codesign::sim::{Disturbance, LoopSpec, Method, NoiseModel, Prepared, SimSettings};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use solvers::expr::Expr;

const K: [f64; 4] = [-3.16228, -6.59902, 66.48990, 14.80103];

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

fn expression(src: &str, constants: &[(&str, f64)]) -> ForceLaw {
    let c: BTreeMap<String, f64> = constants.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    ForceLaw::Expression(ExpressionLaw::new(Arc::new(Expr::parse(src).unwrap()), c).unwrap())
}

fn laws() -> Vec<(&'static str, ForceLaw)> {
    let q: Vec<f64> = (0..=400).map(|i| -1.0 + 0.005 * i as f64).collect();
    let f: Vec<f64> = q.iter().map(|v| -v).collect();
    let table = Arc::new(ForceTable::curve(q, f, TableExtrapolation::Linear).unwrap());
    vec![
        (
            "none",
            ForceLaw::Linear {
                k: 0.0,
                c: 0.0,
                q0: 0.0,
            },
        ),
        (
            "builtin_linear",
            ForceLaw::Linear {
                k: 0.5,
                c: 0.05,
                q0: 0.0,
            },
        ),
        (
            "expr_linear",
            expression("-k * q - c * qd", &[("k", 0.5), ("c", 0.05)]),
        ),
        (
            "builtin_duffing",
            ForceLaw::Duffing {
                k: 0.5,
                k3: 2.0,
                c: 0.05,
            },
        ),
        (
            "expr_duffing",
            expression(
                "-k * q - k3 * q^3 - c * qd",
                &[("k", 0.5), ("k3", 2.0), ("c", 0.05)],
            ),
        ),
        (
            "builtin_magnet",
            ForceLaw::Magnet {
                f_max: 0.3,
                d: 0.2,
                q0: 0.0,
                polarity: 1.0,
            },
        ),
        (
            "expr_magnet",
            expression(
                "-polarity * f_max * 2 * ((q - q0) / d) / (1 + ((q - q0) / d)^2)",
                &[("f_max", 0.3), ("d", 0.2), ("q0", 0.0), ("polarity", 1.0)],
            ),
        ),
        (
            "expr_sine",
            expression("-k * sin(q) - c * qd", &[("k", 0.5), ("c", 0.05)]),
        ),
        ("table_401", ForceLaw::Table(TableLaw::new(table, 0.5))),
    ]
}

/// The force alone, over 1,000 states on the pendulum's range.
fn force_eval(c: &mut Criterion) {
    let states: Vec<(f64, f64)> = (0..1000)
        .map(|i| {
            let t = i as f64 * 0.004;
            (0.2 * (3.0 * t).cos(), -0.6 * (3.0 * t).sin())
        })
        .collect();
    let mut g = c.benchmark_group("law_force_1000_states");
    for (name, law) in laws() {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut s = 0.0;
                for &(q, qd) in &states {
                    s += law.force(std::hint::black_box(q), qd);
                }
                s
            })
        });
    }
    g.finish();
}

/// Built-in law against its expression, interleaved trial by trial so that the load of a shared
/// machine hits both alike: prints the ratio of the medians and of the minima of 301 rounds.
fn interleaved(_c: &mut Criterion) {
    let d = Disturbance {
        name: "theta0".into(),
        offset: vec![0.0, 0.0, 0.2, 0.0],
        pulses: vec![],
    };
    let noise = NoiseModel::default();
    let x_eq = [0.0; 4];
    let plant = Plant::CartPole(CartPole::new(CartPoleParams::default()).unwrap());
    let all = laws();
    let law = |n: &str| all.iter().find(|(m, _)| *m == n).unwrap().1.clone();
    for (label, ctl, method) in [
        ("dopri5", controller(None), Method::Dopri5),
        ("rk4", controller(Some(0.002)), Method::Rk4),
    ] {
        let prep = |l: ForceLaw| {
            let forces = [AppliedForce {
                dof: 1,
                position: 2,
                velocity: 3,
                law: l,
            }];
            let spec = LoopSpec {
                plant: &plant,
                controller: &ctl,
                delta_a: None,
                forces: &forces,
                limits: &[],
                x_eq: &x_eq,
                task: None,
                pushed: &[],
            };
            let settings = SimSettings {
                method,
                rtol: 1e-6,
                atol: 1e-9,
                ..Default::default()
            };
            Prepared::new(&spec, &settings).unwrap()
        };
        for (b, e) in [
            ("builtin_linear", "expr_linear"),
            ("builtin_duffing", "expr_duffing"),
            ("builtin_magnet", "expr_magnet"),
            ("builtin_linear", "table_401"),
        ] {
            let (pb, pe) = (prep(law(b)), prep(law(e)));
            let (mut tb, mut te) = (Vec::new(), Vec::new());
            for _ in 0..301 {
                let t = std::time::Instant::now();
                std::hint::black_box(pb.run(&d, &noise, 1));
                tb.push(t.elapsed().as_secs_f64());
                let t = std::time::Instant::now();
                std::hint::black_box(pe.run(&d, &noise, 1));
                te.push(t.elapsed().as_secs_f64());
            }
            tb.sort_by(f64::total_cmp);
            te.sort_by(f64::total_cmp);
            eprintln!(
                "interleaved {label}: {e} / {b}: median {:.1} / {:.1} us = {:.3}, min {:.1} / {:.1} us = {:.3}",
                te[150] * 1e6,
                tb[150] * 1e6,
                te[150] / tb[150],
                te[0] * 1e6,
                tb[0] * 1e6,
                te[0] / tb[0]
            );
        }
    }
}

fn bench(c: &mut Criterion) {
    let d = Disturbance {
        name: "theta0".into(),
        offset: vec![0.0, 0.0, 0.2, 0.0],
        pulses: vec![],
    };
    let noise = NoiseModel::default();
    let x_eq = [0.0; 4];
    let plant = Plant::CartPole(CartPole::new(CartPoleParams::default()).unwrap());
    for (group, ctl, method) in [
        ("law_dopri5_cart_pole", controller(None), Method::Dopri5),
        ("law_rk4_cart_pole", controller(Some(0.002)), Method::Rk4),
    ] {
        let mut g = c.benchmark_group(group);
        for (name, law) in laws() {
            let forces = [AppliedForce {
                dof: 1,
                position: 2,
                velocity: 3,
                law,
            }];
            let spec = LoopSpec {
                plant: &plant,
                controller: &ctl,
                delta_a: None,
                forces: &forces,
                limits: &[],
                x_eq: &x_eq,
                task: None,
                pushed: &[],
            };
            let settings = SimSettings {
                method,
                rtol: 1e-6,
                atol: 1e-9,
                ..Default::default()
            };
            let p = Prepared::new(&spec, &settings).unwrap();
            assert!(p.run(&d, &noise, 1).status.is_ok(), "{name}");
            g.bench_function(name, |b| b.iter(|| p.run(&d, &noise, 1)));
        }
        g.finish();
    }
}

criterion_group!(benches, interleaved, force_eval, bench);
criterion_main!(benches);
