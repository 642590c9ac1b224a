//! Savitzky-Golay differentiation on possibly uneven time grids, for records without a
//! velocity column.
//!
//! At every sample a polynomial of degree `degree` is fitted by least squares to the
//! `2 h + 1` samples around it (the window is shifted, not shrunk, at the ends of the record)
//! and its derivative is taken at the sample. On a uniform grid this is the classic
//! Savitzky-Golay filter (A. Savitzky, M. J. E. Golay, Anal. Chem. 36, 1964), applied there as
//! one convolution ([`center_weights`]) away from the ends.
//!
//! [`noise_aware_half_width`] chooses `h` for a known noise level: it minimises the mean
//! squared error of the estimate, the filter's noise gain `2 sigma^2 sum c_j^2 / dt^2` plus the
//! squared bias of the filter on the signal's dominant mode `e^{s t}`,
//! `|(2 / dt) sum c_j sinh(s j dt) - s|^2` times the mode's squared amplitude. The zero-crossing
//! rule [`auto_half_width`] ignores the noise; noise multiplies the crossings, so it picks
//! windows far too short for noisy records.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::error::FitError;

/// Settings of the derivative estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SavitzkyGolay {
    /// Half-width `h` of the window in samples (`None`: chosen from the data by
    /// [`auto_half_width`]).
    pub half_width: Option<usize>,
    /// Polynomial degree, 2 to 5 (default 3).
    pub degree: usize,
}

impl Default for SavitzkyGolay {
    fn default() -> Self {
        Self {
            half_width: None,
            degree: 3,
        }
    }
}

/// A half-width of about a fortieth of the oscillation period seen in the zero crossings of
/// `y` (about a fortieth of the record without crossings), clamped to `[3, 50]` samples.
pub fn auto_half_width(y: &[f64]) -> usize {
    let n = y.len();
    let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let thr = 0.05 * peak;
    let mut state = 0i8;
    let mut crossings = Vec::new();
    for (i, &v) in y.iter().enumerate() {
        let s = if v > thr {
            1
        } else if v < -thr {
            -1
        } else {
            0
        };
        if s != 0 && s != state {
            if state != 0 {
                crossings.push(i);
            }
            state = s;
        }
    }
    let period = if crossings.len() >= 3 {
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) as f64 / (crossings.len() - 1) as f64
    } else {
        n as f64
    };
    ((period / 40.0).round() as usize).clamp(3, 50)
}

/// The derivative `dy/dt` of samples `y(t)` (`t` strictly increasing).
pub fn derivative(t: &[f64], y: &[f64], sg: &SavitzkyGolay) -> Result<Vec<f64>, FitError> {
    let n = t.len();
    if y.len() != n {
        return Err(FitError::LengthMismatch {
            t: n,
            q: y.len(),
            qdot: n,
        });
    }
    if !(2..=5).contains(&sg.degree) {
        return Err(FitError::Setting {
            name: "degree",
            reason: format!("{} is not in 2..=5", sg.degree),
        });
    }
    let h = sg.half_width.unwrap_or_else(|| auto_half_width(y));
    let len = 2 * h + 1;
    if h == 0 || n < len.max(sg.degree + 2) {
        return Err(FitError::TooFewSamples {
            found: n,
            needed: len.max(sg.degree + 2),
        });
    }
    let d = sg.degree + 1;
    let mut out = vec![0.0; n];
    // On a uniform grid the interior is one convolution with the centre weights.
    let step = (t[n - 1] - t[0]) / (n - 1) as f64;
    let uniform = t
        .iter()
        .enumerate()
        .all(|(i, &v)| (v - t[0] - i as f64 * step).abs() <= 1e-9 * step);
    let interior = if !uniform && n > 2 * h && sg.degree <= 4 {
        sliding_uneven(t, y, h, sg.degree, &mut out);
        h..n - h
    } else if uniform && n > 2 * h {
        let c = center_weights(h, sg.degree);
        if sg.degree <= 4 {
            sliding_interior(&c, y, h, step, &mut out);
        } else {
            for i in h..n - h {
                let mut v = 0.0;
                for (j, cj) in c.iter().enumerate() {
                    v += cj * (y[i + j + 1] - y[i - j - 1]);
                }
                out[i] = v / step;
            }
        }
        h..n - h
    } else {
        0..0
    };
    let mut a = vec![0.0; d * d];
    let mut pw = vec![0.0; 2 * d];
    // Least-squares polynomial on samples lo..lo + len in x = (t - tc) / scale.
    let mut fit = |lo: usize, tc: f64, scale: f64| -> Vec<f64> {
        a.fill(0.0);
        let mut b = vec![0.0; d];
        for j in lo..lo + len {
            let x = (t[j] - tc) / scale;
            pw[0] = 1.0;
            for p in 1..2 * d {
                pw[p] = pw[p - 1] * x;
            }
            for r in 0..d {
                b[r] += pw[r] * y[j];
                for c in 0..d {
                    a[r * d + c] += pw[r + c];
                }
            }
        }
        solvers::lsq::solve_linear_spd(&mut a, d, &mut b);
        b
    };
    // The shifted windows at the two ends are fitted once each and differentiated at every
    // sample they serve.
    let mut edge: Option<(usize, Vec<f64>, f64, f64)> = None;
    for i in (0..n).filter(|i| !interior.contains(i)) {
        let lo = i.saturating_sub(h).min(n - len);
        let scale = 0.5 * (t[lo + len - 1] - t[lo]);
        if lo + h == i {
            out[i] = fit(lo, t[i], scale)[1] / scale;
            continue;
        }
        if edge.as_ref().is_none_or(|e| e.0 != lo) {
            let tc = t[lo + h];
            edge = Some((lo, fit(lo, tc, scale), tc, scale));
        }
        let (_, b, tc, scale) = edge.as_ref().expect("just set");
        let x = (t[i] - tc) / scale;
        let mut v = 0.0;
        let mut p = 1.0;
        for (r, br) in b.iter().enumerate().skip(1) {
            v += r as f64 * br * p;
            p *= x;
        }
        out[i] = v / scale;
    }
    Ok(out)
}

/// Samples between direct re-evaluations of the sliding sums.
const REANCHOR: usize = 256;

/// The interior of a uniform-grid derivative of degree 2 to 4, whose centre weights are
/// `c_j = alpha j + beta j^3`, in `O(n)`: the sums `S_m(i) = sum_{j=-h..h} j^m y_{i+j}`
/// (`m = 0..3`) slide by one sample with a binomial update and are recomputed directly every
/// [`REANCHOR`] samples against round-off.
fn sliding_interior(c: &[f64], y: &[f64], h: usize, step: f64, out: &mut [f64]) {
    let n = y.len();
    let hf = h as f64;
    // alpha and beta from c_1 and c_h (exact for the two-term form; beta = 0 for degree 2).
    let (alpha, beta) = if h == 1 {
        (c[0], 0.0)
    } else {
        let (c1, ch) = (c[0], c[h - 1]);
        let beta = (ch - c1 * hf) / (hf * hf * hf - hf);
        (c1 - beta, beta)
    };
    let direct = |i: usize| -> [f64; 4] {
        let mut s = [0.0; 4];
        for j in -(h as i64)..=(h as i64) {
            let v = y[(i as i64 + j) as usize];
            let jf = j as f64;
            s[0] += v;
            s[1] += jf * v;
            s[2] += jf * jf * v;
            s[3] += jf * jf * jf * v;
        }
        s
    };
    let mut s = direct(h);
    for i in h..n - h {
        if (i - h).is_multiple_of(REANCHOR) {
            s = direct(i);
        }
        out[i] = (alpha * s[1] + beta * s[3]) / step;
        if i + 1 < n - h {
            // T_m = sum_{k=-h+1..h+1} k^m y_{i+k}; S_m(i+1) = sum_k (k - 1)^m y_{i+k}.
            let (lo, hi) = (y[i - h], y[i + h + 1]);
            let h1 = hf + 1.0;
            let t0 = s[0] - lo + hi;
            let t1 = s[1] + hf * lo + h1 * hi;
            let t2 = s[2] - hf * hf * lo + h1 * h1 * hi;
            let t3 = s[3] + hf * hf * hf * lo + h1 * h1 * h1 * hi;
            s = [
                t0,
                t1 - t0,
                t2 - 2.0 * t1 + t0,
                t3 - 3.0 * t2 + 3.0 * t1 - t0,
            ];
        }
    }
}

/// The interior of the derivative on an uneven grid in `O(n d^2)`: the moments
/// `P_m = sum x_j^m`, `Q_m = sum x_j^m y_j` of the window (`x = (t - t_i) / s`, `s` about the
/// window's half-length) slide by one sample (one sample out, one in, and a binomial shift of
/// the centre by `(t_{i+1} - t_i) / s`, about `1 / h`), and are recomputed directly every
/// [`REANCHOR`] samples against round-off. Each sample then solves the `d x d` normal equations.
fn sliding_uneven(t: &[f64], y: &[f64], h: usize, degree: usize, out: &mut [f64]) {
    let n = y.len();
    let d = degree + 1;
    let np = 2 * d - 1;
    let s = (t[n - 1] - t[0]) / (n - 1) as f64 * h as f64;
    let direct = |i: usize, p: &mut [f64], q: &mut [f64]| {
        p.fill(0.0);
        q.fill(0.0);
        for j in i - h..=i + h {
            let x = (t[j] - t[i]) / s;
            let mut xm = 1.0;
            for m in 0..np {
                p[m] += xm;
                if m < d {
                    q[m] += xm * y[j];
                }
                xm *= x;
            }
        }
    };
    let mut binom = vec![vec![0.0; np]; np];
    for m in 0..np {
        binom[m][0] = 1.0;
        for r in 1..=m {
            binom[m][r] = binom[m - 1][r - 1] + if r < m { binom[m - 1][r] } else { 0.0 };
        }
    }
    let shift = |v: &mut [f64], delta: f64, len: usize, tmp: &mut [f64]| {
        // sum (x - delta)^m = sum_r C(m, r) (-delta)^(m - r) v_r.
        for m in 0..len {
            let mut acc = 0.0;
            let mut pw = 1.0;
            for r in (0..=m).rev() {
                acc += binom[m][r] * pw * v[r];
                pw *= -delta;
            }
            tmp[m] = acc;
        }
        v[..len].copy_from_slice(&tmp[..len]);
    };
    let (mut p, mut q) = (vec![0.0; np], vec![0.0; d]);
    let mut tmp = vec![0.0; np];
    let mut a = vec![0.0; d * d];
    let mut b = vec![0.0; d];
    for i in h..n - h {
        if (i - h).is_multiple_of(REANCHOR) {
            direct(i, &mut p, &mut q);
        }
        for r in 0..d {
            for c in 0..d {
                a[r * d + c] = p[r + c];
            }
        }
        b.copy_from_slice(&q);
        solvers::lsq::solve_linear_spd(&mut a, d, &mut b);
        out[i] = b[1] / s;
        if i + 1 < n - h {
            let (jo, ji) = (i - h, i + h + 1);
            let (xo, xi) = ((t[jo] - t[i]) / s, (t[ji] - t[i]) / s);
            let (mut po, mut pi) = (1.0, 1.0);
            for m in 0..np {
                p[m] += pi - po;
                if m < d {
                    q[m] += pi * y[ji] - po * y[jo];
                }
                po *= xo;
                pi *= xi;
            }
            let delta = (t[i + 1] - t[i]) / s;
            shift(&mut p, delta, np, &mut tmp);
            shift(&mut q, delta, d, &mut tmp);
        }
    }
}

/// The centre weights `c_1 .. c_h` of the Savitzky-Golay derivative of `degree` (2 to 5) on a
/// uniform grid of step `dt`: `y'(t_i) ~ sum_j c_j (y_{i+j} - y_{i-j}) / dt`.
pub fn center_weights(h: usize, degree: usize) -> Vec<f64> {
    let d = degree + 1;
    // Power sums S_m = sum_j x_j^m over x_j = j / h, j = -h..h (odd m vanish).
    let mut sums = vec![0.0; 2 * d];
    for j in 1..=h {
        let x = j as f64 / h as f64;
        let mut p = 1.0;
        for (m, sm) in sums.iter_mut().enumerate() {
            if m % 2 == 0 {
                *sm += 2.0 * p;
            }
            p *= x;
        }
    }
    sums[0] += 1.0;
    let mut a = vec![0.0; d * d];
    for r in 0..d {
        for c in 0..d {
            a[r * d + c] = sums[r + c];
        }
    }
    // Row 1 of A^{-1}: the weight of y_j in the slope is sum_r e_r x_j^r / h.
    let mut e = vec![0.0; d];
    e[1] = 1.0;
    solvers::lsq::solve_linear_spd(&mut a, d, &mut e);
    (1..=h)
        .map(|j| {
            let x = j as f64 / h as f64;
            let mut v = 0.0;
            let mut p = 1.0;
            for er in &e {
                v += er * p;
                p *= x;
            }
            v / h as f64
        })
        .collect()
}

/// The half-width (2 to `h_max`) that minimises the mean squared error of the derivative of a
/// signal whose dominant mode is `amplitude e^{s t}` (root mean square amplitude; `s` in 1/s),
/// sampled every `dt` with white noise of standard deviation `sigma`.
pub fn noise_aware_half_width(
    dt: f64,
    sigma: f64,
    amplitude: f64,
    s: Complex64,
    degree: usize,
    h_max: usize,
) -> usize {
    let h_max = h_max.max(2);
    let mut candidates: Vec<usize> = Vec::new();
    let mut x = 2.0f64;
    while (x.round() as usize) <= h_max {
        let h = x.round() as usize;
        if candidates.last() != Some(&h) {
            candidates.push(h);
        }
        x *= 1.12;
    }
    if candidates.last() != Some(&h_max) {
        candidates.push(h_max);
    }
    // sinh(s (j + 1) dt) for every offset of the widest window, shared by all candidates.
    let widest = candidates.last().copied().unwrap_or(2);
    let sinh: Vec<Complex64> = (0..widest)
        .map(|j| (s * ((j + 1) as f64 * dt)).sinh())
        .collect();
    let mse = |h: usize| {
        let c = center_weights(h, degree);
        let gain: f64 = c.iter().map(|v| v * v).sum::<f64>() * 2.0 / (dt * dt);
        let mut est = Complex64::new(0.0, 0.0);
        for (j, cj) in c.iter().enumerate() {
            est += 2.0 * cj * sinh[j];
        }
        let bias = (est / dt - s).norm() * amplitude;
        sigma * sigma * gain + bias * bias
    };
    let mut best = (f64::INFINITY, 2);
    for h in candidates {
        let m = mse(h);
        if m < best.0 {
            best = (m, h);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_cubics_on_uneven_grids() {
        let t: Vec<f64> = (0..60)
            .map(|i| i as f64 * 0.01 + 0.002 * ((i * 7) % 3) as f64)
            .collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 1.0 - 2.0 * t + 3.0 * t * t - 4.0 * t * t * t)
            .collect();
        let d = derivative(
            &t,
            &y,
            &SavitzkyGolay {
                half_width: Some(4),
                degree: 3,
            },
        )
        .unwrap();
        for (i, &tt) in t.iter().enumerate() {
            let exact = -2.0 + 6.0 * tt - 12.0 * tt * tt;
            assert!((d[i] - exact).abs() < 1e-8, "{i}: {} vs {exact}", d[i]);
        }
    }

    #[test]
    fn sine_derivative_is_accurate_and_settings_checked() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.001).collect();
        let y: Vec<f64> = t.iter().map(|&t| (10.0 * t).sin()).collect();
        let h = auto_half_width(&y);
        assert!((14..=18).contains(&h), "{h}");
        let d = derivative(&t, &y, &SavitzkyGolay::default()).unwrap();
        // Cubic fit bias ~ y^(5) (h dt)^4 / 28 ~ 1e5 * (0.016)^4 / 28 ~ 2.3e-4 inside the record;
        // the shifted end windows are less accurate.
        let err = |range: std::ops::Range<usize>| {
            range
                .map(|i| (d[i] - 10.0 * (10.0 * t[i]).cos()).abs())
                .fold(0.0, f64::max)
        };
        assert!(err(h..1000 - h) < 5e-4, "{}", err(h..1000 - h));
        assert!(err(0..1000) < 2e-2, "{}", err(0..1000));
        assert!(
            derivative(
                &t,
                &y,
                &SavitzkyGolay {
                    half_width: None,
                    degree: 7
                }
            )
            .is_err()
        );
        assert!(derivative(&t[..5], &y[..5], &SavitzkyGolay::default()).is_err());
    }

    #[test]
    fn centre_weights_match_the_local_fit_and_classic_tables() {
        // Degree 2, h = 2: (-2, -1, 0, 1, 2) / 10.
        let c = center_weights(2, 2);
        assert!(
            (c[0] - 0.1).abs() < 1e-14 && (c[1] - 0.2).abs() < 1e-14,
            "{c:?}"
        );
        // Degree 3, h = 2: (1, -8, 0, 8, -1) / 12.
        let c = center_weights(2, 3);
        assert!(
            (c[0] - 8.0 / 12.0).abs() < 1e-13 && (c[1] + 1.0 / 12.0).abs() < 1e-13,
            "{c:?}"
        );
        // The uniform fast path and the uneven local fit agree.
        let t: Vec<f64> = (0..300).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|&t| (3.0 * t).sin() + 0.1 * t * t).collect();
        let sg = SavitzkyGolay {
            half_width: Some(9),
            degree: 3,
        };
        let fast = derivative(&t, &y, &sg).unwrap();
        let mut t2 = t.clone();
        t2[299] += 1e-7; // not uniform: the local fit everywhere
        let slow = derivative(&t2, &y, &sg).unwrap();
        // (The right end's window holds the moved sample.)
        for i in 0..281 {
            assert!(
                (fast[i] - slow[i]).abs() < 1e-8,
                "{i}: {} {}",
                fast[i],
                slow[i]
            );
        }
        // The sliding sums stay accurate over a long record (re-anchored).
        let t: Vec<f64> = (0..5000).map(|i| i as f64 * 0.001).collect();
        let y: Vec<f64> = t.iter().map(|&t| 100.0 + (7.0 * t).sin()).collect();
        for degree in [2, 3, 4] {
            let d = derivative(
                &t,
                &y,
                &SavitzkyGolay {
                    half_width: Some(40),
                    degree,
                },
            )
            .unwrap();
            let c = center_weights(40, degree);
            for i in (40..4960).step_by(13) {
                let direct: f64 = c
                    .iter()
                    .enumerate()
                    .map(|(j, cj)| cj * (y[i + j + 1] - y[i - j - 1]))
                    .sum::<f64>()
                    / 0.001;
                assert!(
                    (d[i] - direct).abs() < 1e-7,
                    "{degree} {i}: {} {direct}",
                    d[i]
                );
            }
        }
    }

    /// The local fit at one sample, computed directly (the reference of the fast paths).
    fn direct_at(t: &[f64], y: &[f64], i: usize, h: usize, degree: usize) -> f64 {
        let d = degree + 1;
        let (mut a, mut b) = (vec![0.0; d * d], vec![0.0; d]);
        let s = 0.5 * (t[i + h] - t[i - h]);
        for j in i - h..=i + h {
            let x = (t[j] - t[i]) / s;
            for r in 0..d {
                b[r] += x.powi(r as i32) * y[j];
                for c in 0..d {
                    a[r * d + c] += x.powi((r + c) as i32);
                }
            }
        }
        solvers::lsq::solve_linear_spd(&mut a, d, &mut b);
        b[1] / s
    }

    #[test]
    fn sliding_uneven_matches_direct_local_fits() {
        let t: Vec<f64> = (0..3000)
            .map(|i| 2.0 + i as f64 * 1e-3 + 4e-4 * (((i * 7919) % 11) as f64 / 11.0 - 0.5))
            .collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 50.0 + (9.0 * t).sin() * (-0.3 * t).exp())
            .collect();
        for (h, degree) in [(3, 2), (25, 3), (120, 4), (40, 5), (60, 3)] {
            let d = derivative(
                &t,
                &y,
                &SavitzkyGolay {
                    half_width: Some(h),
                    degree,
                },
            )
            .unwrap();
            for i in (h..3000 - h).step_by(37) {
                let e = direct_at(&t, &y, i, h, degree);
                // Round-off against the offset of 50: 1e-7.
                assert!(
                    (d[i] - e).abs() < 1e-7 * (1.0 + e.abs()),
                    "{h} {degree} {i}: {} {e}",
                    d[i]
                );
            }
        }
    }

    #[test]
    fn noise_aware_width_grows_with_noise_and_shrinks_with_frequency() {
        let s = Complex64::new(-0.5, 10.0);
        let h0 = noise_aware_half_width(1e-3, 0.0, 1.0, s, 3, 400);
        let h1 = noise_aware_half_width(1e-3, 0.01, 1.0, s, 3, 400);
        let h2 = noise_aware_half_width(1e-3, 0.1, 1.0, s, 3, 400);
        let h3 = noise_aware_half_width(1e-3, 0.1, 1.0, 4.0 * s, 3, 400);
        assert!(
            h0 == 2 && h0 < h1 && h1 < h2 && h3 < h2,
            "{h0} {h1} {h2} {h3}"
        );
        // At 10% noise the window spans a good part of a half period (314 samples) but not all.
        assert!((40..250).contains(&h2), "{h2}");
    }
}
