//! Riccati benchmarks: CARE on the paper's cart-pole (n = 4), CARE on a fixed pseudo-random
//! stabilisable system (n = 100, m = 10), DARE on the cart-pole sampled at 2 ms.
//!
//! scipy's figures for the same problems (`solve_continuous_are`, `solve_discrete_are`, one
//! thread, same machine) are in the report that introduced this file.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, dmatrix};
use solvers::riccati::{RiccatiSettings, care, dare};
use std::hint::black_box;

fn cart_pole() -> (DMatrix<f64>, DMatrix<f64>) {
    (
        solvers::test_models::paper::a(),
        solvers::test_models::paper::b(),
    )
}

#[path = "../tests/data/riccati_lcg.rs"]
mod riccati_lcg;
use riccati_lcg::lcg_system;

fn benches(c: &mut Criterion) {
    let settings = RiccatiSettings::default();
    let (a, b) = cart_pole();
    let (q, r) = (DMatrix::identity(4, 4), dmatrix![0.1]);
    c.bench_function("care_n4_cart_pole", |bench| {
        bench.iter(|| care(black_box(&a), black_box(&b), &q, &r, &settings).unwrap())
    });

    // 21 unstable open-loop modes, 10 inputs.
    let (a, b) = lcg_system(100, 10, 1, 0.3);
    let (q, r) = (DMatrix::identity(100, 100), DMatrix::identity(10, 10));
    let mut group = c.benchmark_group("care_n100");
    group.sample_size(20);
    group.bench_function("lcg_seed1_m10_shift0.3", |bench| {
        bench.iter(|| care(black_box(&a), black_box(&b), &q, &r, &settings).unwrap())
    });
    group.finish();

    // The sampled cart-pole of tests/data (Ad, Bd from scipy's expm at h = 2 ms).
    let v: Vec<f64> = include_str!("../tests/data/riccati_dare_cart_pole.txt")
        .lines()
        .filter(|l| !l.starts_with('#'))
        .flat_map(|l| l.split_whitespace().map(|x| x.parse::<f64>().unwrap()))
        .collect();
    let ad = DMatrix::from_row_slice(4, 4, &v[0..16]);
    let bd = DMatrix::from_row_slice(4, 1, &v[16..20]);
    let (q, r) = (DMatrix::identity(4, 4), dmatrix![0.1]);
    c.bench_function("dare_n4_cart_pole_2ms", |bench| {
        bench.iter(|| dare(black_box(&ad), black_box(&bd), &q, &r, &settings).unwrap())
    });
}

criterion_group!(riccati, benches);
criterion_main!(riccati);
