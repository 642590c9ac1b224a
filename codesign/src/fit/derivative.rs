//! Savitzky-Golay differentiation on possibly uneven time grids, for records without a
//! velocity column.
//!
//! At every sample a polynomial of degree `degree` is fitted by least squares to the
//! `2 h + 1` samples around it (the window is shifted, not shrunk, at the ends of the record)
//! and its derivative is taken at the sample. On a uniform grid this is the classic
//! Savitzky-Golay filter (A. Savitzky, M. J. E. Golay, Anal. Chem. 36, 1964).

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
    let mut a = vec![0.0; d * d];
    let mut b = vec![0.0; d];
    let mut pw = vec![0.0; 2 * d];
    for i in 0..n {
        let lo = i.saturating_sub(h).min(n - len);
        let hi = lo + len;
        let scale = 0.5 * (t[hi - 1] - t[lo]);
        a.fill(0.0);
        b.fill(0.0);
        for j in lo..hi {
            let x = (t[j] - t[i]) / scale;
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
        out[i] = b[1] / scale;
    }
    Ok(out)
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
}
