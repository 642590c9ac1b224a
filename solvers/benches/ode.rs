//! Benchmarks of the `ode` module on the paper's closed loop (section IV): 4 s sampled every
//! 2 ms (2,001 output rows).
//!
//! (a) exact discretisation of the sampled loop: open-loop `(Ad, Bd)` with `u_k = -K x_k`;
//! (b) Dopri5 (rtol 1e-6) on the linear closed loop `x' = (A - BK) x`;
//! (c) Dopri5 (rtol 1e-6) on the nonlinear cart-pole with `f = -K x`;
//! (d) RK4, one step per 2 ms sample, on the same nonlinear cart-pole.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use solvers::ode::{DiscreteLti, Dopri5, Dopri5Settings, NoEvents, OdeSystem, Rk4};

use solvers::test_models::paper::{B, DT as H, K, X0};

const A: [f64; 16] = flat(solvers::test_models::paper::A);

const fn flat(a: [[f64; 4]; 4]) -> [f64; 16] {
    let mut out = [0.0; 16];
    let mut k = 0;
    while k < 16 {
        out[k] = a[k / 4][k % 4];
        k += 1;
    }
    out
}
const STEPS: usize = 2000;

/// `x' = Acl x`, row-major 4x4.
struct Linear4 {
    a: [f64; 16],
}

impl OdeSystem for Linear4 {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        for (d, r) in dx.iter_mut().zip(self.a.chunks_exact(4)) {
            *d = r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + r[3] * x[3];
        }
    }
}

/// Cart-pole with theta measured from upright, state (x, xd, theta, thetad), force f = -K x:
/// (M+m) xdd - m l cos(th) thdd + m l sin(th) thd^2 = f - Bx xd,
/// -m l cos(th) xdd + (I + m l^2) thdd - m g l sin(th) = 0.
struct CartPole {
    k: [f64; 4],
}

impl OdeSystem for CartPole {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        const MT: f64 = 2.1; // M + m
        const ML: f64 = 0.5 * 0.42; // m l
        const J: f64 = 0.0294 + 0.5 * 0.42 * 0.42; // I + m l^2
        const BX: f64 = 0.3;
        const G: f64 = 9.81;
        let f = -(self.k[0] * x[0] + self.k[1] * x[1] + self.k[2] * x[2] + self.k[3] * x[3]);
        let (s, c) = x[2].sin_cos();
        let r1 = f - BX * x[1] - ML * s * x[3] * x[3];
        let r2 = ML * G * s;
        let det = MT * J - (ML * c) * (ML * c);
        dx[0] = x[1];
        dx[1] = (J * r1 + ML * c * r2) / det;
        dx[2] = x[3];
        dx[3] = (ML * c * r1 + MT * r2) / det;
    }
}

fn closed_loop() -> [f64; 16] {
    let mut acl = A;
    for i in 0..4 {
        for j in 0..4 {
            acl[4 * i + j] -= B[i] * K[j];
        }
    }
    acl
}

fn benches(c: &mut Criterion) {
    let t_out: Vec<f64> = (0..=STEPS).map(|i| H * i as f64).collect();
    let mut out = vec![0.0; 4 * t_out.len()];

    let a = DMatrix::from_row_slice(4, 4, &A);
    let b = DMatrix::from_row_slice(4, 1, &B);
    let lti = DiscreteLti::from_continuous(&a, &b, H).unwrap();
    c.bench_function("ode/discrete_lti_sampled_loop_4s_2ms", |bch| {
        bch.iter(|| {
            lti.simulate(
                black_box(&X0),
                STEPS,
                |_, x, u| u[0] = -((K[0] * x[0] + K[2] * x[2]) + (K[1] * x[1] + K[3] * x[3])),
                &mut out,
            )
            .unwrap();
            black_box(out[4 * STEPS + 2])
        })
    });

    let ad_cl = (&a - &b * DMatrix::from_row_slice(1, 4, &K)) * H;
    let cl =
        DiscreteLti::from_matrices(&solvers::ode::expm(&ad_cl).unwrap(), &DMatrix::zeros(4, 0))
            .unwrap();
    c.bench_function("ode/discrete_lti_closed_loop_4s_2ms", |bch| {
        bch.iter(|| {
            cl.simulate(black_box(&X0), STEPS, |_, _, _| {}, &mut out)
                .unwrap();
            black_box(out[4 * STEPS + 2])
        })
    });

    let settings = Dopri5Settings::default();
    let mut dopri = Dopri5::new(4, settings).unwrap();
    let linear = Linear4 { a: closed_loop() };
    c.bench_function("ode/dopri5_linear_closed_loop_4s_2ms", |bch| {
        bch.iter(|| {
            let r = dopri
                .integrate(
                    &linear,
                    0.0,
                    black_box(&X0),
                    &t_out,
                    &mut out,
                    &NoEvents,
                    &[],
                )
                .unwrap();
            black_box(r.n_out)
        })
    });

    let cart = CartPole { k: K };
    c.bench_function("ode/dopri5_cartpole_4s_2ms", |bch| {
        bch.iter(|| {
            let r = dopri
                .integrate(&cart, 0.0, black_box(&X0), &t_out, &mut out, &NoEvents, &[])
                .unwrap();
            black_box(r.n_out)
        })
    });

    let mut rk = Rk4::new(4).unwrap();
    c.bench_function("ode/rk4_cartpole_4s_2ms", |bch| {
        bch.iter(|| {
            let r = rk
                .integrate(&cart, 0.0, black_box(&X0), &t_out[1..], 1, &mut out)
                .unwrap();
            black_box(r.n_out)
        })
    });
}

criterion_group!(ode, benches);
criterion_main!(ode);
