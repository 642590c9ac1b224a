//! Rigid-body dynamics on the UR5 (6 revolute joints): ABA (forward dynamics), RNEA, CRBA and
//! the dual-number derivatives of forward dynamics. Target: ABA <= 2 us.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use solvers::rbd::{Workspace, aba, aba_derivatives, crba, rnea};

#[path = "../tests/common/ur5.rs"]
mod common_ur5;

fn bench(c: &mut Criterion) {
    let model = common_ur5::ur5();
    let n = model.nv();
    let mut ws = Workspace::new(n);
    let q = [0.1, -0.7, 1.2, 0.3, -0.4, 0.9];
    let v = [0.5, -0.2, 0.1, 0.3, 0.0, -0.6];
    let tau = [1.0, 20.0, 5.0, 0.5, 0.1, 0.0];
    let mut out = [0.0; 6];
    c.bench_function("rbd/aba_ur5", |b| {
        b.iter(|| {
            aba(
                &model,
                &mut ws,
                black_box(&q),
                black_box(&v),
                black_box(&tau),
                &mut out,
            );
            black_box(out[0])
        })
    });
    c.bench_function("rbd/rnea_ur5", |b| {
        b.iter(|| {
            rnea(
                &model,
                &mut ws,
                black_box(&q),
                black_box(&v),
                black_box(&tau),
                &mut out,
            );
            black_box(out[0])
        })
    });
    let mut m = DMatrix::zeros(n, n);
    c.bench_function("rbd/crba_ur5", |b| {
        b.iter(|| {
            crba(&model, &mut ws, black_box(&q), &mut m);
            black_box(m[(0, 0)])
        })
    });
    c.bench_function("rbd/aba_derivatives_ur5", |b| {
        b.iter(|| {
            aba_derivatives(&model, black_box(&q), black_box(&v), black_box(&tau))
                .map(|d| d.ddq_dq[(0, 0)])
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
