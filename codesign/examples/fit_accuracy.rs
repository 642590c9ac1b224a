//! Accuracy sweep of the classification of seeded synthetic records (run by hand; the heavy
//! counterpart of `tests/fit_record.rs`):
//!
//! ```text
//! cargo run --release -p codesign --example fit_accuracy -- [new|old] [per kind] [seed] [unstable 0|1]
//! ```
//!
//! Prints, per corruption (position-only noise, measured velocity, encoder, jitter), the share
//! of records classified right per kind of truth, the records flagged ambiguous (and how many
//! of those list the truth), the median relative error of a spiral's chi and w, a reliability
//! table (`bin: right/records` by confidence tenth), and how often the true family's fit was
//! worse than the truth itself (a fitter failure). `old` is the pipeline before
//! `classify_record`: a Savitzky-Golay derivative with the zero-crossing half-width, then
//! `classify` on (q, estimated qdot). Environment: `ONLY=<mode substring>` runs one mode,
//! `VERBOSE=1` lists the misses on stderr.
//!
//! Seeds `1000 + 7919 m` and `2000 + 7919 m` (`m` the mode index) were used to tune the method;
//! the tests use other seeds.

use codesign::fit::synthetic::{Corruption, Jitter, KINDS, Synthetic, generate};
use codesign::fit::{
    Family, FitSettings, Portrait, RecordSettings, SavitzkyGolay, classify, classify_record,
    derivative,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn old(r: &Synthetic, s: &FitSettings) -> Option<Family> {
    let qd = match &r.qdot {
        Some(v) => v.clone(),
        None => derivative(&r.t, &r.q, &SavitzkyGolay::default()).ok()?,
    };
    classify(&Portrait::new(&r.t, &r.q, &qd), s)
        .ok()
        .map(|c| c.best)
}

/// What one mode's run collected beyond the per-kind tally.
#[derive(Default)]
struct Extra {
    calibration: [(usize, usize); 10],
    ambiguous: usize,
    ambiguous_with_truth: usize,
    chi_err: Vec<f64>,
    w_err: Vec<f64>,
    fit_failures: usize,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let method = args.get(1).cloned().unwrap_or_else(|| "new".into());
    let per: usize = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(20);
    let seed: u64 = args.get(3).and_then(|v| v.parse().ok()).unwrap_or(1000);
    let unstable = args.get(4).is_none_or(|v| v == "1");
    let verbose = std::env::var("VERBOSE").is_ok();
    let only = std::env::var("ONLY").ok();
    let kinds: Vec<(Family, bool)> = KINDS
        .iter()
        .copied()
        .filter(|k| unstable || !k.1 || k.0 == Family::Saddle)
        .collect();
    let settings = FitSettings {
        include_unstable: unstable,
        ..FitSettings::default()
    };
    let record_settings = RecordSettings {
        fit: settings.clone(),
        ..RecordSettings::default()
    };
    let encoder = Corruption {
        counts_per_turn: Some(500.0),
        ..Corruption::default()
    };
    let modes: Vec<(&str, Corruption)> = vec![
        ("pos 0.5%", Corruption::noise(0.005)),
        ("pos 1%", Corruption::noise(0.01)),
        ("pos 2%", Corruption::noise(0.02)),
        ("pos 5%", Corruption::noise(0.05)),
        ("pos 10%", Corruption::noise(0.10)),
        ("vel 1%", Corruption::with_velocity(0.01)),
        ("vel 5%", Corruption::with_velocity(0.05)),
        ("vel 10%", Corruption::with_velocity(0.10)),
        ("enc500", encoder),
        (
            "enc500+jit",
            Corruption {
                jitter: Jitter::Unrecorded(0.5),
                ..encoder
            },
        ),
        (
            "pos 2% jit rec",
            Corruption {
                noise: 0.02,
                jitter: Jitter::Recorded(0.6),
                ..Corruption::default()
            },
        ),
    ];
    print!("{:<15}", "mode");
    for (f, u) in &kinds {
        let name = format!("{}{}", &f.name()[..4], if *u { "+" } else { "" });
        print!(" {name:>6}");
    }
    println!(" {:>7} {:>6}", "all", "s");
    for (mi, (name, c)) in modes.iter().enumerate() {
        if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        let start = std::time::Instant::now();
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 7919 * mi as u64);
        let mut right = vec![0usize; kinds.len()];
        let mut x = Extra::default();
        for _ in 0..per {
            for (k, &(f, u)) in kinds.iter().enumerate() {
                let r = generate(f, u, c, &mut rng);
                let got = if method == "old" {
                    old(&r, &settings)
                } else {
                    let res = classify_record(&r.record(), &record_settings).ok();
                    if let Some(res) = &res {
                        let ok = res.best() == f;
                        let b = ((res.confidence * 10.0) as usize).min(9);
                        x.calibration[b].0 += 1;
                        x.calibration[b].1 += ok as usize;
                        if !res.ambiguous.is_empty() {
                            x.ambiguous += 1;
                            x.ambiguous_with_truth += res.ambiguous.contains(&f) as usize;
                        }
                        let fit = res.classification.fit(f).expect("every family is fitted");
                        if f == Family::Spiral {
                            let e =
                                |n: &str| (fit.param(n).unwrap() / r.truth(n).unwrap() - 1.0).abs();
                            x.chi_err.push(e("chi"));
                            x.w_err.push(e("w"));
                        }
                        // With time stamps that tell the truth, the true family's fit must
                        // not be worse than the true curve.
                        if !matches!(c.jitter, Jitter::Unrecorded(_)) && r.qdot.is_none() {
                            let (qh, _) = fit.evaluate(&r.t);
                            let sq = |a: &[f64]| -> f64 {
                                a.iter().zip(&r.q).map(|(a, b)| (a - b).powi(2)).sum()
                            };
                            if sq(&qh) > sq(&r.q_clean) * (1.0 + 1e-9) {
                                x.fit_failures += 1;
                            }
                        }
                        if verbose && !ok {
                            eprintln!(
                                "{name} {f}{}: {} ({:.3}) ambiguous {:?} truth {:?} n {}",
                                if u { "+" } else { "" },
                                res.best(),
                                res.confidence,
                                res.ambiguous,
                                r.params,
                                r.t.len()
                            );
                        }
                    }
                    res.map(|res| res.best())
                };
                right[k] += (got == Some(f)) as usize;
            }
        }
        print!("{name:<15}");
        for r in &right {
            print!(" {:>5.0}%", 100.0 * *r as f64 / per as f64);
        }
        let total: usize = right.iter().sum();
        print!(
            " {:>6.1}% {:>6.1}",
            100.0 * total as f64 / (per * kinds.len()) as f64,
            start.elapsed().as_secs_f64()
        );
        if method != "old" {
            print!(
                "  ambiguous {} (truth in {}), spiral chi {:.4} w {:.5}, fit failures {}, calibration",
                x.ambiguous,
                x.ambiguous_with_truth,
                median(&mut x.chi_err),
                median(&mut x.w_err),
                x.fit_failures
            );
            for (b, (n, ok)) in x.calibration.iter().enumerate() {
                if *n > 0 {
                    print!(" {b}:{ok}/{n}");
                }
            }
        }
        println!();
    }
}
