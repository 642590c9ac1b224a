//! Benchmark of steps 1-2: classify a 2,001-sample trajectory (all six families), the paper's
//! simulated portrait (theta of the LQR closed loop, DESIGN.md), single-threaded and with the
//! families in parallel.

use codesign::fit::{FitSettings, Portrait, classify};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector4;
use std::hint::black_box;

fn paper_portrait() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    use solvers::test_models::paper;
    let acl = paper::a4() - paper::b4() * paper::k4().transpose();
    let x0 = Vector4::from_column_slice(&paper::X0);
    let (mut t, mut q, mut qd) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..=2000 {
        let ti = i as f64 * 0.002;
        let x = (acl * ti).exp() * x0;
        t.push(ti);
        q.push(x[2]);
        qd.push(x[3]);
    }
    (t, q, qd)
}

fn bench(c: &mut Criterion) {
    let (t, q, qd) = paper_portrait();
    let p = Portrait::new(&t, &q, &qd);
    let serial = FitSettings {
        parallel: false,
        ..FitSettings::default()
    };
    let parallel = FitSettings::default();
    c.bench_function("classify_2001_samples_one_thread", |b| {
        b.iter(|| black_box(classify(black_box(&p), &serial).unwrap()))
    });
    c.bench_function("classify_2001_samples_parallel", |b| {
        b.iter(|| black_box(classify(black_box(&p), &parallel).unwrap()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
