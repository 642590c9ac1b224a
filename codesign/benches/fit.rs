//! Benchmark of steps 1-2: classify a 2,001-sample trajectory (all six families), the paper's
//! simulated portrait (theta of the LQR closed loop, DESIGN.md), single-threaded and with the
//! families in parallel; and `classify_record` on position-only records (no velocity column):
//! 2,000 samples of a noisy decaying oscillation, and 10^6 rows (data in memory; loading is
//! not timed).

use codesign::fit::synthetic::gauss;
use codesign::fit::{FitSettings, Portrait, Record, RecordSettings, classify, classify_record};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector4;
use rand::SeedableRng;
use std::hint::black_box;
use std::time::Duration;

/// `n` samples every `dt` of `e^{chi t} cos(w t)` with white noise of 2 % of the peak.
fn noisy_spiral(n: usize, dt: f64, chi: f64, w: f64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2000);
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let q = t
        .iter()
        .map(|&t| (chi * t).exp() * (w * t).cos() + 0.02 * gauss(&mut rng))
        .collect();
    (t, q)
}

fn paper_portrait_full() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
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
    let (t, q, qd) = paper_portrait_full();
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
    let serial_record = RecordSettings {
        fit: serial.clone(),
        ..RecordSettings::default()
    };
    let parallel_record = RecordSettings::default();
    let (t, q) = noisy_spiral(2000, 0.002, -0.4, 6.0);
    let r = Record::position(&t, &q);
    c.bench_function("record_2000_position_only_one_thread", |b| {
        b.iter(|| black_box(classify_record(black_box(&r), &serial_record).unwrap()))
    });
    c.bench_function("record_2000_position_only_parallel", |b| {
        b.iter(|| black_box(classify_record(black_box(&r), &parallel_record).unwrap()))
    });
    let (t, q, _) = paper_portrait_full();
    let r = Record::position(&t, &q);
    c.bench_function("record_paper_theta_position_only_one_thread", |b| {
        b.iter(|| black_box(classify_record(black_box(&r), &serial_record).unwrap()))
    });
}

fn bench_million(c: &mut Criterion) {
    // 10^6 rows at 1 kHz: a lightly damped oscillation over 1,000 s.
    let (t, q) = noisy_spiral(1_000_000, 1e-3, -0.002, 1.3);
    let r = Record::position(&t, &q);
    let mut g = c.benchmark_group("record_1e6_rows");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("position_only_parallel", |b| {
        b.iter(|| black_box(classify_record(black_box(&r), &RecordSettings::default()).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench, bench_million);
criterion_main!(benches);
