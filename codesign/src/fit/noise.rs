//! Noise of a recorded signal before any fit: white-noise level from local prediction
//! residuals, the quantum of a quantised sensor, and the correlation time of fit residuals.
//!
//! - [`difference_sigma`]: at every interior sample the cubic through the two neighbours on
//!   each side predicts the sample; for a smooth signal plus white noise of standard deviation
//!   `sigma` the prediction residual has variance `sigma^2 (1 + sum c_j^2)` (`c_j` the Lagrange
//!   weights; `70 / 36` on a uniform grid, the fourth difference), while the signal contributes
//!   only its fourth derivative times `dt^4`. Works on uneven grids.
//! - [`quantum`]: the step of a quantised signal (an encoder count, or the last printed digit),
//!   when every sample-to-sample change is a whole multiple of the smallest change.
//! - [`correlation_time`]: the integrated autocorrelation time `tau = 1 + 2 sum_k rho_k` of a
//!   residual series (Geyer's initial positive sequence), so that `n / tau` is the number of
//!   effectively independent samples: 1 for white noise, larger for quantisation staircases or
//!   a model that does not quite fit.

/// White-noise standard deviation of `y(t)` from local cubic prediction residuals (0 with
/// fewer than 5 samples).
pub fn difference_sigma(t: &[f64], y: &[f64]) -> f64 {
    let n = y.len().min(t.len());
    if n < 5 {
        return 0.0;
    }
    let step = (t[n - 1] - t[0]) / (n - 1) as f64;
    let uniform = t
        .iter()
        .enumerate()
        .all(|(i, &v)| (v - t[0] - i as f64 * step).abs() <= 1e-9 * step);
    let mut sum = 0.0;
    if uniform {
        // The fourth difference / 6: weights (-1, 4, 4, -1) / 6, 1 + sum c^2 = 70 / 36.
        for w in y[..n].windows(5) {
            let r = w[2] - (4.0 * (w[1] + w[3]) - w[0] - w[4]) / 6.0;
            sum += r * r;
        }
        sum *= 36.0 / 70.0;
    } else {
        for i in 2..n - 2 {
            let nodes = [i - 2, i - 1, i + 1, i + 2];
            let mut pred = 0.0;
            let mut c2 = 0.0;
            for (a, &ja) in nodes.iter().enumerate() {
                let mut c = 1.0;
                for (b, &jb) in nodes.iter().enumerate() {
                    if a != b {
                        c *= (t[i] - t[jb]) / (t[ja] - t[jb]);
                    }
                }
                pred += c * y[ja];
                c2 += c * c;
            }
            let r = y[i] - pred;
            sum += r * r / (1.0 + c2);
        }
    }
    (sum / (n - 4) as f64).sqrt()
}

/// The quantum of a quantised signal: the largest `d_min / k` (`d_min` the smallest non-zero
/// change between samples, `k = 1 .. 10`) of which at least 99% of at least 10 changes are
/// whole multiples (to 1% of it). `None` for a signal that is not quantised.
pub fn quantum(y: &[f64]) -> Option<f64> {
    let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let tiny = 1e-12 * peak;
    let changes: Vec<f64> = y
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|&d| d > tiny)
        .collect();
    let d = changes.iter().copied().fold(f64::INFINITY, f64::min);
    if changes.len() < 10 || !d.is_finite() {
        return None;
    }
    (1..=10).map(|k| d / k as f64).find(|&q| {
        let whole = changes
            .iter()
            .filter(|&&x| {
                let m = x / q;
                (m - m.round()).abs() < 0.01
            })
            .count();
        whole * 100 >= 99 * changes.len()
    })
}

/// Largest lag [`correlation_time`] looks at.
pub const MAX_LAG: usize = 256;

/// Most samples [`correlation_time`] reads (in up to 16 evenly spread blocks).
const MAX_SAMPLES: usize = 1 << 16;

/// Integrated autocorrelation time of `r` in samples, at least 1 and at most `n / 10`.
pub fn correlation_time(r: &[f64]) -> f64 {
    let n = r.len();
    if n < 20 {
        return 1.0;
    }
    let lags = MAX_LAG.min(n / 4);
    // Blocks of the series (all of it when short enough).
    let blocks: Vec<&[f64]> = if n <= MAX_SAMPLES {
        vec![r]
    } else {
        let len = MAX_SAMPLES / 16;
        (0..16)
            .map(|b| {
                let s = b * (n - len) / 15;
                &r[s..s + len]
            })
            .collect()
    };
    let means: Vec<f64> = blocks
        .iter()
        .map(|b| b.iter().sum::<f64>() / b.len() as f64)
        .collect();
    let acf = |k: usize| -> f64 {
        blocks
            .iter()
            .zip(&means)
            .map(|(b, m)| {
                b[..b.len() - k]
                    .iter()
                    .zip(&b[k..])
                    .map(|(x, y)| (x - m) * (y - m))
                    .sum::<f64>()
            })
            .sum()
    };
    let c0 = acf(0);
    if c0 <= 0.0 {
        return 1.0;
    }
    // Geyer: sum pairs rho_{2m} + rho_{2m+1} while they stay positive (lags computed as
    // needed: a handful for white noise).
    let mut tau = -1.0;
    let mut m = 0;
    while 2 * m < lags {
        let pair = (if m == 0 { c0 } else { acf(2 * m) } + acf(2 * m + 1)) / c0;
        if pair <= 0.0 {
            break;
        }
        tau += 2.0 * pair;
        m += 1;
    }
    tau.clamp(1.0, (n as f64 / 10.0).max(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn gauss(rng: &mut ChaCha8Rng) -> f64 {
        super::super::synthetic::gauss(rng)
    }

    #[test]
    fn white_noise_level_on_even_and_uneven_grids() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for uneven in [false, true] {
            let t: Vec<f64> = (0..4000)
                .map(|i| {
                    i as f64 * 1e-3
                        + if uneven {
                            3e-4 * ((i * 37) % 7) as f64 / 7.0
                        } else {
                            0.0
                        }
                })
                .collect();
            let y: Vec<f64> = t
                .iter()
                .map(|&t| 2.0 * (7.0 * t).sin() + 0.01 * gauss(&mut rng))
                .collect();
            let s = difference_sigma(&t, &y);
            assert!((s / 0.01 - 1.0).abs() < 0.05, "uneven {uneven}: {s}");
            let clean: Vec<f64> = t.iter().map(|&t| 2.0 * (7.0 * t).sin()).collect();
            assert!(difference_sigma(&t, &clean) < 1e-8);
        }
    }

    #[test]
    fn quantum_of_an_encoder_and_none_for_noise() {
        let step = std::f64::consts::TAU / 500.0;
        let y: Vec<f64> = (0..2000)
            .map(|i| ((0.8 * (i as f64 * 0.004).cos()) / step).round() * step)
            .collect();
        let q = quantum(&y).unwrap();
        assert!((q / step - 1.0).abs() < 1e-9, "{q}");
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let z: Vec<f64> = (0..2000).map(|_| gauss(&mut rng)).collect();
        assert_eq!(quantum(&z), None);
        // Printed to three decimals.
        let p: Vec<f64> = z.iter().map(|v| (v * 1e3).round() / 1e3).collect();
        assert!((quantum(&p).unwrap() - 1e-3).abs() < 1e-9);
    }

    #[test]
    fn correlation_time_of_white_and_smoothed_noise() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let z: Vec<f64> = (0..20000).map(|_| gauss(&mut rng)).collect();
        let tau = correlation_time(&z);
        assert!(tau < 1.2, "{tau}");
        // A moving sum of 10 white samples has tau = 10 (its autocorrelation is a triangle).
        let m: Vec<f64> = z.windows(10).map(|w| w.iter().sum()).collect();
        let tau = correlation_time(&m);
        assert!((tau / 10.0 - 1.0).abs() < 0.15, "{tau}");
    }
}
