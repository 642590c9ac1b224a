//! One-thread classifications for instruction-count profiles (run by hand, e.g. under
//! `valgrind --tool=callgrind`): the criterion `fit` bench's inputs, `N` times each.
//!
//! ```text
//! cargo build --release -p codesign --example fit_profile
//! valgrind --tool=callgrind target/release/examples/fit_profile [classify|record] [N]
//! ```

use codesign::fit::synthetic::gauss;
use codesign::fit::{FitSettings, Portrait, Record, RecordSettings, classify, classify_record};
use nalgebra::Vector4;
use rand::SeedableRng;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).cloned().unwrap_or_else(|| "classify".into());
    let n: usize = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(1);
    let mut serial = FitSettings {
        parallel: false,
        ..FitSettings::default()
    };
    if let Some(t) = std::env::var("TOL").ok().and_then(|v| v.parse().ok()) {
        serial.tolerance = t;
    }
    if let Some(t) = std::env::var("ITER").ok().and_then(|v| v.parse().ok()) {
        serial.max_iterations = t;
    }
    match what.as_str() {
        "classify" => {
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
            let p = Portrait::new(&t, &q, &qd);
            for _ in 0..n {
                let c = classify(black_box(&p), &serial).unwrap();
                black_box(&c);
                if n == 1 {
                    for f in &c.fits {
                        println!(
                            "{:?} {:.17e} ev {} it {} {:?}",
                            f.family, f.cost, f.evaluations, f.iterations, f.params
                        );
                    }
                }
            }
        }
        _ => {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2000);
            let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.002).collect();
            let q: Vec<f64> = t
                .iter()
                .map(|&t| (-0.4 * t).exp() * (6.0 * t).cos() + 0.02 * gauss(&mut rng))
                .collect();
            let r = Record::position(&t, &q);
            let s = RecordSettings {
                fit: serial,
                ..RecordSettings::default()
            };
            for _ in 0..n {
                let c = classify_record(black_box(&r), &s).unwrap();
                black_box(&c);
            }
        }
    }
}
