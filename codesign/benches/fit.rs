//! Benchmark of steps 1-2: classify a 2,001-sample trajectory (all six families), the paper's
//! simulated portrait (theta of the LQR closed loop, DESIGN.md), single-threaded and with the
//! families in parallel.

use codesign::fit::{FitSettings, Portrait, classify};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix4, Vector4};
use std::hint::black_box;

fn paper_portrait() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        0.0, -0.1739, 2.1326, -0.2899,
        0.0, 0.0, 0.0, 1.0,
        0.0, -0.3106, 21.3261, -0.5176,
    );
    let b = Vector4::new(0.0, 0.5797, 0.0, 1.0352);
    let k = Vector4::new(-3.16228, -6.59902, 66.48990, 14.80103);
    let acl = a - b * k.transpose();
    let x0 = Vector4::new(0.0, 0.0, 0.2, 0.0);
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
