//! Seeded synthetic trajectories of known class and parameters (all six classes, 1% and 5%
//! noise): the decided class and the recovered parameters against the truth.

use codesign::fit::{Family, FitSettings, Portrait, classify};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const PER_CLASS: usize = 12;
const N: usize = 2001;
const DT: f64 = 0.004;

/// A trajectory of known class: named true parameters and `(t, q, qdot)` without noise.
struct Case {
    family: Family,
    truth: Vec<(&'static str, f64)>,
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
}

fn u(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

fn sign(rng: &mut ChaCha8Rng) -> f64 {
    if rng.random::<bool>() { 1.0 } else { -1.0 }
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn case(family: Family, rng: &mut ChaCha8Rng) -> Case {
    let t: Vec<f64> = (0..N).map(|i| i as f64 * DT).collect();
    let exp2 = |l1: f64, l2: f64, a: f64, b: f64| -> (Vec<f64>, Vec<f64>) {
        let q = t
            .iter()
            .map(|&t| a * (l1 * t).exp() + b * (l2 * t).exp())
            .collect();
        let qd = t
            .iter()
            .map(|&t| a * l1 * (l1 * t).exp() + b * l2 * (l2 * t).exp())
            .collect();
        (q, qd)
    };
    let osc = |chi: f64, w: f64, a: f64, b: f64| -> (Vec<f64>, Vec<f64>) {
        let q = t
            .iter()
            .map(|&t| (chi * t).exp() * (a * (w * t).cos() + b * (w * t).sin()))
            .collect();
        let qd = t
            .iter()
            .map(|&t| {
                let (s, c) = (w * t).sin_cos();
                (chi * t).exp() * (chi * (a * c + b * s) + w * (b * c - a * s))
            })
            .collect();
        (q, qd)
    };
    let phase = u(rng, 0.0, 2.0 * std::f64::consts::PI);
    let (a, b) = (phase.cos(), phase.sin());
    let (truth, (q, qd)) = match family {
        Family::Spiral => {
            let (chi, w) = (-u(rng, 0.15, 0.6), u(rng, 1.5, 6.0));
            (
                vec![("chi", chi), ("w", w), ("a", a), ("b", b)],
                osc(chi, w, a, b),
            )
        }
        Family::Centre => {
            let w = u(rng, 1.5, 6.0);
            (vec![("w", w), ("a", a), ("b", b)], osc(0.0, w, a, b))
        }
        Family::Star => {
            let (l, a) = (-u(rng, 0.3, 1.5), sign(rng) * u(rng, 0.5, 2.0));
            (vec![("l", l), ("a", a)], exp2(l, l, 0.5 * a, 0.5 * a))
        }
        Family::Improper => {
            let l = -u(rng, 0.4, 1.5);
            let a = sign(rng) * u(rng, 0.5, 1.5);
            let b = a * l.abs() * sign(rng) * u(rng, 1.0, 3.0);
            let q = t.iter().map(|&t| (a + b * t) * (l * t).exp()).collect();
            let qd = t
                .iter()
                .map(|&t| (b + l * (a + b * t)) * (l * t).exp())
                .collect();
            (vec![("l", l), ("a", a), ("b", b)], (q, qd))
        }
        Family::Node => {
            let l1 = -u(rng, 0.2, 0.8);
            let l2 = l1 * u(rng, 3.0, 6.0);
            let a = sign(rng) * u(rng, 0.5, 1.5);
            let b = a * sign(rng) * u(rng, 0.5, 1.5);
            (
                vec![("l1", l1), ("l2", l2), ("a", a), ("b", b)],
                exp2(l1, l2, a, b),
            )
        }
        Family::Saddle => {
            let (l1, l2) = (-u(rng, 0.5, 2.0), u(rng, 0.2, 0.4));
            let a = sign(rng);
            let b = sign(rng) * u(rng, 0.02, 0.05);
            (
                vec![("l1", l1), ("l2", l2), ("a", a), ("b", b)],
                exp2(l1, l2, a, b),
            )
        }
    };
    Case {
        family,
        truth,
        t,
        q,
        qd,
    }
}

fn cases(seed: u64) -> Vec<Case> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Family::ALL
        .iter()
        .flat_map(|&f| {
            (0..PER_CLASS)
                .map(|_| case(f, &mut rng))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Adds Gaussian noise with standard deviation `level` times the peak of each signal.
fn noisy(c: &Case, level: f64, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (sq, sd) = (level * peak(&c.q), level * peak(&c.qd));
    let q = c.q.iter().map(|v| v + sq * gauss(rng)).collect();
    let qd = c.qd.iter().map(|v| v + sd * gauss(rng)).collect();
    (q, qd)
}

/// Largest parameter error: rates and frequencies relative to themselves, amplitudes relative
/// to the amplitude norm of the case.
fn param_error(c: &Case, got: &[(&'static str, f64)]) -> f64 {
    let amp = c
        .truth
        .iter()
        .filter(|(n, _)| *n == "a" || *n == "b")
        .map(|(_, v)| v * v)
        .sum::<f64>()
        .sqrt();
    c.truth
        .iter()
        .map(|(n, v)| {
            let g = got
                .iter()
                .find(|(m, _)| m == n)
                .map(|(_, x)| *x)
                .unwrap_or(f64::NAN);
            let scale = if *n == "a" || *n == "b" { amp } else { v.abs() };
            (g - v).abs() / scale
        })
        .fold(0.0, f64::max)
}

struct Score {
    right: [usize; 6],
    worst_param: f64,
}

fn run(level: f64, seed: u64) -> Score {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let settings = FitSettings::default();
    let mut right = [0; 6];
    let mut worst_param: f64 = 0.0;
    for c in cases(seed) {
        let (q, qd) = noisy(&c, level, &mut rng);
        let r = classify(&Portrait::new(&c.t, &q, &qd), &settings).unwrap();
        let k = Family::ALL.iter().position(|f| *f == c.family).unwrap();
        if r.best == c.family {
            right[k] += 1;
        }
        let fit = r.fit(c.family).unwrap();
        worst_param = worst_param.max(param_error(&c, &fit.params));
    }
    Score { right, worst_param }
}

#[test]
fn one_percent_noise_class_and_parameters() {
    let s = run(0.01, 11);
    let total: usize = s.right.iter().sum();
    let n = 6 * PER_CLASS;
    assert!(
        total as f64 >= 0.95 * n as f64,
        "right {total}/{n}: per class {:?}",
        s.right
    );
    assert!(
        s.worst_param < 0.02,
        "worst parameter error {}",
        s.worst_param
    );
}

#[test]
fn five_percent_noise_per_class_accuracy() {
    let s = run(0.05, 23);
    let total: usize = s.right.iter().sum();
    let n = 6 * PER_CLASS;
    // Observed: 71 of 72 right (one centre taken for a spiral); pin 95% overall and 9 of 12
    // in every class.
    assert!(
        total as f64 >= 0.95 * n as f64,
        "right {total}/{n}: per class {:?}",
        s.right
    );
    for (k, r) in s.right.iter().enumerate() {
        assert!(*r >= 9, "{}: {r}/{PER_CLASS}", Family::ALL[k]);
    }
}

#[test]
fn noise_free_cases_are_exact() {
    let settings = FitSettings::default();
    for c in cases(5).into_iter().step_by(3) {
        let r = classify(&Portrait::new(&c.t, &c.q, &c.qd), &settings).unwrap();
        assert_eq!(r.best, c.family, "{:?}", c.truth);
        let e = param_error(&c, &r.best_fit().params);
        assert!(
            e < 1e-5,
            "{}: error {e} {:?} vs {:?}",
            c.family,
            r.best_fit().params,
            c.truth
        );
    }
}
