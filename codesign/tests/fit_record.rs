//! `classify_record` on seeded synthetic records of known class and parameters
//! (`codesign::fit::synthetic`): every family of Table 1 and the growing variants of spiral,
//! star, improper node and node; amplitudes over 1e-2 .. 1e2, durations over 0.5 .. 20 s,
//! 800 to 3000 samples; white noise of 0.5 to 10 % of the peak on the position only, or with a
//! noisy measured velocity, or an encoder of 500 counts per turn at 1 kHz, or jittered sample
//! times.
//!
//! **Seeds.** The method and its constants were tuned by hand with
//! `examples/fit_accuracy.rs` on the seeds `1000 + 7919 m` and `2000 + 7919 m` (`m` the
//! corruption index). The accuracy tests below draw from `TEST_SEED + 7919 m`, a disjoint set
//! that was first run after the thresholds and the method were fixed; the observed figures are
//! in the comments. (An earlier test seed, `0x7E57_5EED`, exposed a fitter bug, the coarse stage
//! polishing the wrong basin of an improper node; it was fixed in the fitter, the thresholds
//! stayed, and the seed was replaced by this fresh one.)

use codesign::fit::synthetic::{Corruption, Jitter, KINDS, Synthetic, generate};
use codesign::fit::{
    Family, FitSettings, Method, Record, RecordClassification, RecordSettings, VelocitySource,
    classify, classify_record,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Base of the test seeds (disjoint from the tuning seeds 1000.. and 2000..).
const TEST_SEED: u64 = 0xF1E5_2026;

/// All kinds fitted alike: the growing variants are fitted too, since the truth may grow.
fn settings() -> RecordSettings {
    RecordSettings {
        fit: FitSettings {
            include_unstable: true,
            ..FitSettings::default()
        },
        ..RecordSettings::default()
    }
}

struct Outcome {
    record: Synthetic,
    result: RecordClassification,
}

impl Outcome {
    fn right(&self) -> bool {
        self.result.best() == self.record.family
    }
}

/// `per_kind` records of every kind in [`KINDS`] with corruption `c`, from seed `seed`.
fn run(c: &Corruption, per_kind: usize, seed: u64) -> Vec<Outcome> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let s = settings();
    let mut out = Vec::new();
    for _ in 0..per_kind {
        for &(f, unstable) in &KINDS {
            let record = generate(f, unstable, c, &mut rng);
            let result = classify_record(&record.record(), &s).expect("a valid record");
            out.push(Outcome { record, result });
        }
    }
    out
}

fn accuracy(o: &[Outcome]) -> f64 {
    o.iter().filter(|x| x.right()).count() as f64 / o.len() as f64
}

/// Per-kind tally for failure messages.
fn tally(o: &[Outcome]) -> String {
    KINDS
        .iter()
        .map(|&(f, u)| {
            let of: Vec<&Outcome> = o
                .iter()
                .filter(|x| x.record.family == f && x.record.unstable == (u || f == Family::Saddle))
                .collect();
            let right = of.iter().filter(|x| x.right()).count();
            format!("{f}{}: {right}/{}", if u { "+" } else { "" }, of.len())
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Relative error of a fitted parameter against the truth.
fn rel_error(o: &Outcome, name: &str) -> f64 {
    let fit = o.result.classification.fit(o.record.family).unwrap();
    let got = fit.param(name).unwrap();
    let want = o.record.truth(name).unwrap();
    (got / want - 1.0).abs()
}

#[test]
fn position_only_one_percent() {
    let o = run(&Corruption::noise(0.01), 15, TEST_SEED + 7919);
    // Observed on these seeds: 150 of 150 (99.7 % on 1000 tuning records).
    assert!(accuracy(&o) >= 0.98, "{}", tally(&o));
    assert!(
        o.iter()
            .all(|x| x.result.method == Method::PositionTemplate)
    );
    // Reference parameters of the records classified right: rates and frequencies.
    for name in ["chi", "w", "l", "l1", "l2"] {
        let errs: Vec<f64> = o
            .iter()
            .filter(|x| x.right() && x.record.truth(name).is_some())
            .map(|x| rel_error(x, name))
            .collect();
        assert!(
            median(errs.clone()) < 0.01,
            "{name}: median {}",
            median(errs)
        );
    }
    // The noise estimate about the best fit is the true level.
    let ratio: Vec<f64> = o
        .iter()
        .map(|x| x.result.noise.q / x.record.noise_sigma)
        .collect();
    let m = median(ratio);
    assert!((m - 1.0).abs() < 0.05, "noise estimate / truth: median {m}");
}

#[test]
fn position_only_five_percent_with_spiral_parameters() {
    let o = run(&Corruption::noise(0.05), 15, TEST_SEED + 3 * 7919);
    // Observed on these seeds: 148 of 150, both misses growing nodes (98.1 % on 1000 tuning
    // records).
    assert!(accuracy(&o) >= 0.95, "{}", tally(&o));
    let spirals: Vec<&Outcome> = o
        .iter()
        .filter(|x| x.record.family == Family::Spiral)
        .collect();
    for name in ["chi", "w"] {
        let errs: Vec<f64> = spirals
            .iter()
            .map(|x| {
                let fit = x.result.classification.fit(Family::Spiral).unwrap();
                (fit.param(name).unwrap() / x.record.truth(name).unwrap() - 1.0).abs()
            })
            .collect();
        // Observed: chi 0.49 %, w 0.05 % (median).
        assert!(median(errs.clone()) < 0.05, "{name}: {}", median(errs));
    }
}

#[test]
fn position_only_ten_percent() {
    let o = run(&Corruption::noise(0.10), 15, TEST_SEED + 4 * 7919);
    // Observed on these seeds: 140 of 150 (93.6 % on 1000 tuning records). The growing node
    // and improper node are the hard ones: at 10 % of the final peak their early part, where
    // they differ from an improper node or a star, is buried in the noise.
    assert!(accuracy(&o) >= 0.90, "{}", tally(&o));
    // A wrong decision is mostly an honest one: flagged ambiguous, the truth among the
    // candidates, or at least not certain (observed: all 10).
    let wrong: Vec<&Outcome> = o.iter().filter(|x| !x.right()).collect();
    let honest = wrong
        .iter()
        .filter(|x| x.result.ambiguous.contains(&x.record.family) || x.result.confidence < 0.99)
        .count();
    assert!(2 * honest >= wrong.len(), "{honest} of {}", wrong.len());
}

#[test]
fn measured_velocity_one_and_five_percent() {
    for (level, m) in [(0.01, 5), (0.05, 6)] {
        let o = run(&Corruption::with_velocity(level), 10, TEST_SEED + m * 7919);
        assert!(
            o.iter()
                .all(|x| x.result.method == Method::PositionAndVelocity
                    && x.result.velocity == VelocitySource::Measured)
        );
        // Observed: 100 of 100 at both levels; on 1000 tuning records 99.7 % and 100 % (the
        // classify pipeline of before: 99.3 % and 99.6 %), every miss flagged ambiguous with
        // the truth among the candidates.
        assert!(accuracy(&o) >= 0.99, "{level}: {}", tally(&o));
        for x in o.iter().filter(|x| !x.right()) {
            assert!(
                x.result.ambiguous.contains(&x.record.family),
                "{level}: a confident miss: {} as {} ({:.3}) truth {:?}\n{}",
                x.record.family,
                x.result.best(),
                x.result.confidence,
                x.record.params,
                x.result.to_text()
            );
        }
    }
}

#[test]
fn quantised_encoder_and_jittered_times() {
    let encoder = Corruption {
        counts_per_turn: Some(500.0),
        ..Corruption::default()
    };
    let o = run(&encoder, 5, TEST_SEED + 8 * 7919);
    // Observed: 50 of 50 (99.1 % on 1000 tuning records).
    assert!(accuracy(&o) >= 0.9, "encoder: {}", tally(&o));
    let step = std::f64::consts::TAU / 500.0;
    for x in &o {
        let qd = x
            .result
            .noise
            .q_quantum
            .expect("the encoder's step is found");
        assert!((qd / step - 1.0).abs() < 1e-6, "{qd}");
    }
    let hidden = Corruption {
        jitter: Jitter::Unrecorded(0.5),
        ..encoder
    };
    let o = run(&hidden, 5, TEST_SEED + 9 * 7919);
    // Observed: 50 of 50.
    assert!(
        accuracy(&o) >= 0.9,
        "encoder + hidden jitter: {}",
        tally(&o)
    );
    let recorded = Corruption {
        noise: 0.02,
        jitter: Jitter::Recorded(0.6),
        ..Corruption::default()
    };
    let o = run(&recorded, 3, TEST_SEED + 10 * 7919);
    // Observed: 30 of 30.
    assert!(accuracy(&o) >= 0.9, "recorded jitter: {}", tally(&o));
    assert!(o.iter().all(|x| !x.result.classification.window.uniform));
}

#[test]
fn confidence_is_calibrated() {
    // Pooled over 1, 5 and 10 % position-only noise: the mean confidence matches the accuracy,
    // and decisions at 0.9 or more are right at least 90 % of the time.
    let mut all = Vec::new();
    for (level, m) in [(0.01, 11), (0.05, 12), (0.10, 13)] {
        all.extend(run(&Corruption::noise(level), 8, TEST_SEED + m * 7919));
    }
    let acc = accuracy(&all);
    let mean_conf = all.iter().map(|x| x.result.confidence).sum::<f64>() / all.len() as f64;
    // Observed: accuracy 0.954, mean confidence 0.965; 219 of the 222 decisions at 0.9 or more
    // right.
    assert!(
        (acc - mean_conf).abs() < 0.04,
        "accuracy {acc}, mean confidence {mean_conf}"
    );
    let sure: Vec<&Outcome> = all.iter().filter(|x| x.result.confidence >= 0.9).collect();
    let right = sure.iter().filter(|x| x.right()).count();
    assert!(10 * right >= 9 * sure.len(), "{right} of {}", sure.len());
    // Below the credible level the record says it is ambiguous, best first.
    for x in &all {
        let r = &x.result;
        assert_eq!(r.ambiguous.is_empty(), r.confidence >= 0.9);
        if !r.ambiguous.is_empty() {
            assert_eq!(r.ambiguous[0], r.best());
            assert!(r.ambiguous.len() >= 2);
        }
        let total: f64 = r.weights.iter().map(|w| w.1).sum();
        assert!((total - 1.0).abs() < 1e-9);
    }
}

#[test]
fn too_short_or_too_noisy_records_are_ambiguous() {
    // An improper node, (1 + 3 t) e^{-2 t}: over 5 s at 1 % noise it is certain; over its
    // first 0.5 s at 20 % noise star, improper and node are nearly the same curve, and the
    // record must not claim to know.
    let s = settings();
    let record = |span: f64, noise: f64, seed: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(TEST_SEED + seed);
        let t: Vec<f64> = (0..500).map(|i| i as f64 * span / 499.0).collect();
        let q: Vec<f64> = t
            .iter()
            .map(|&t| {
                (1.0 + 3.0 * t) * (-2.0 * t).exp()
                    + noise * codesign::fit::synthetic::gauss(&mut rng)
            })
            .collect();
        classify_record(&Record::position(&t, &q), &s).unwrap()
    };
    for seed in 0..5 {
        let r = record(5.0, 0.01, seed);
        assert_eq!(r.best(), Family::Improper, "{}", r.to_text());
        assert!(
            r.confidence > 0.9 && r.ambiguous.is_empty(),
            "{}",
            r.to_text()
        );
    }
    let short: Vec<RecordClassification> = (0..20).map(|seed| record(0.5, 0.2, seed)).collect();
    let flagged: Vec<&RecordClassification> =
        short.iter().filter(|r| !r.ambiguous.is_empty()).collect();
    // Observed: 11 of 20 flagged, the largest confidence 0.956.
    assert!(flagged.len() >= 5, "{} of 20 flagged", flagged.len());
    assert!(short.iter().all(|r| r.confidence < 0.99));
    let r = flagged[0];
    assert!(r.confidence < 0.9);
    assert!(r.to_text().contains("ambiguous:"), "{}", r.to_text());
    let j = r.to_json();
    assert!(j["ambiguous"].as_array().unwrap().len() >= 2, "{j}");
}

/// The paper's simulated portrait (section IV): theta and thetadot of the LQR closed loop.
fn paper_portrait() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    use nalgebra::{Matrix4, Vector4};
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
    let (mut t, mut q, mut qd) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..=2000 {
        let ti = i as f64 * 0.002;
        let x = (acl * ti).exp() * Vector4::new(0.0, 0.0, 0.2, 0.0);
        t.push(ti);
        q.push(x[2]);
        qd.push(x[3]);
    }
    (t, q, qd)
}

#[test]
fn an_exact_velocity_gives_the_numbers_of_classify() {
    let (t, q, qd) = paper_portrait();
    let c = classify(
        &codesign::fit::Portrait::new(&t, &q, &qd),
        &FitSettings::default(),
    )
    .unwrap();
    let r = classify_record(
        &Record::with_velocity(&t, &q, &qd),
        &RecordSettings::default(),
    )
    .unwrap();
    assert_eq!(r.method, Method::Eq5);
    assert_eq!(r.best(), c.best);
    assert_eq!(r.best(), Family::Spiral);
    assert_eq!(r.classification.paper_argmin, c.paper_argmin);
    for (a, b) in r.classification.fits.iter().zip(&c.fits) {
        assert_eq!(a.family, b.family);
        assert!((a.cost - b.cost).abs() <= 1e-12 * b.cost, "{}", a.family);
        for ((n, x), (_, y)) in a.params.iter().zip(&b.params) {
            assert!(
                (x - y).abs() <= 1e-12 * y.abs().max(1e-300),
                "{} {n}",
                a.family
            );
        }
    }
    assert!(r.confidence > 0.99);
}

/// `(t, angle_deg)` of the real recording (tests/fixtures, read here without the crate's
/// loader).
fn free_swing() -> (Vec<f64>, Vec<f64>) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/fixtures/fit_free_swing_01.csv"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let mut t = Vec::new();
    let mut q = Vec::new();
    for line in text.lines().skip(1) {
        let mut f = line.split(',');
        t.push(f.next().unwrap().trim().parse::<f64>().unwrap());
        q.push(f.next().unwrap().trim().parse::<f64>().unwrap());
    }
    (t, q)
}

#[test]
fn the_real_recording_stays_a_lightly_damped_spiral() {
    let (t, q) = free_swing();
    let s = RecordSettings {
        fit: FitSettings {
            window: codesign::fit::Window::From(0.356),
            ..FitSettings::default()
        },
        ..RecordSettings::default()
    };
    let r = classify_record(&Record::position(&t, &q), &s).unwrap();
    assert_eq!(r.best(), Family::Spiral, "{}", r.to_text());
    assert!(r.classification.stable);
    assert!(r.confidence > 0.99 && r.ambiguous.is_empty());
    let fit = r.classification.best_fit();
    // Before the record entry point (eq (5) against a Savitzky-Golay velocity): w = 9.93707,
    // chi = -0.28735. The position template gives w = 9.95205 (+0.15 %), chi = -0.3475: the
    // swing is not a linear spiral (its frequency falls with the amplitude), so the weighting
    // of q against qdot moves the best compromise.
    let w = fit.param("w").unwrap();
    assert!((w / 9.93707 - 1.0).abs() < 0.005, "w = {w}");
    let chi = fit.param("chi").unwrap();
    assert!(chi < 0.0 && chi > -1.0, "chi = {chi}");
    // 1/11 degree steps before the fit; the residual is the misfit of a linear template.
    assert!((r.noise.q_difference - 0.0909 / 12f64.sqrt()).abs() < 0.005);
    assert!(r.noise.correlation_time > 10.0);
    assert_eq!(r.classification.window.start_index, 356);
}

#[test]
fn results_do_not_depend_on_threads_and_json_has_the_record_keys() {
    let mut rng = ChaCha8Rng::seed_from_u64(TEST_SEED + 99);
    let rec = generate(Family::Node, false, &Corruption::noise(0.03), &mut rng);
    let par = classify_record(&rec.record(), &settings()).unwrap();
    let mut s = settings();
    s.fit.parallel = false;
    let ser = classify_record(&rec.record(), &s).unwrap();
    assert_eq!(par, ser);
    let j = par.to_json();
    for key in [
        "best",
        "costs",
        "params",
        "paper_argmin",
        "method",
        "velocity",
        "noise",
        "weights",
        "confidence",
        "ambiguous",
        "window",
        "linear_model",
    ] {
        assert!(j.get(key).is_some(), "missing {key}");
    }
    assert_eq!(j["method"], "position_template");
    assert_eq!(j["velocity"]["source"], "savitzky_golay");
    assert_eq!(j["velocity"]["noise_aware"], true);
    for key in ["q", "q_relative", "q_difference", "correlation_time"] {
        assert!(j["noise"][key].as_f64().is_some(), "noise.{key}");
    }
    let text = par.to_text();
    for needle in ["method:", "noise:", "weight", "confidence", "linear model:"] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
}

#[test]
fn settings_are_checked() {
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
    let q: Vec<f64> = t.iter().map(|&t| (3.0 * t).cos()).collect();
    let rec = Record::position(&t, &q);
    for bad in [
        RecordSettings {
            credible: 0.3,
            ..RecordSettings::default()
        },
        RecordSettings {
            growth_max: f64::NAN,
            ..RecordSettings::default()
        },
    ] {
        assert!(classify_record(&rec, &bad).is_err());
    }
    let short = Record::position(&t[..5], &q[..5]);
    assert!(classify_record(&short, &RecordSettings::default()).is_err());
    let qd = vec![0.0; 99];
    assert!(
        classify_record(
            &Record::with_velocity(&t, &q, &qd),
            &RecordSettings::default()
        )
        .is_err()
    );
}
