//! Choosing the fit window (see [`Window`]).

use super::error::FitError;
use super::settings::Window;

/// Index of the first sample of the window in a validated record (`t` increasing, finite).
pub fn window_start(t: &[f64], qdot: &[f64], window: Window) -> Result<usize, FitError> {
    let n = t.len();
    if n == 0 {
        return Err(FitError::TooFewSamples {
            found: 0,
            needed: 1,
        });
    }
    match window {
        Window::Whole => Ok(0),
        Window::From(t0) => {
            let (first, last) = (t[0], t[n - 1]);
            let tol = 1e-9 * (last - first).abs().max(f64::MIN_POSITIVE);
            if !(t0 >= first - tol && t0 <= last + tol) {
                return Err(FitError::WindowOutside {
                    start: t0,
                    first,
                    last,
                });
            }
            Ok(t.iter().position(|&v| v >= t0 - tol).unwrap_or(n - 1))
        }
        Window::FromPeakVelocity => {
            let mut best = 0;
            for (i, v) in qdot.iter().enumerate() {
                if v.abs() > qdot[best].abs() {
                    best = i;
                }
            }
            Ok(best)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4];
        let qd = [0.0, 1.0, -3.0, 2.0, 0.5];
        assert_eq!(window_start(&t, &qd, Window::Whole).unwrap(), 0);
        assert_eq!(window_start(&t, &qd, Window::From(0.2)).unwrap(), 2);
        assert_eq!(window_start(&t, &qd, Window::From(0.15)).unwrap(), 2);
        assert_eq!(window_start(&t, &qd, Window::FromPeakVelocity).unwrap(), 2);
        assert!(matches!(
            window_start(&t, &qd, Window::From(0.5)),
            Err(FitError::WindowOutside { .. })
        ));
    }
}
