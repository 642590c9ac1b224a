//! Bisection to bracket a boundary: where a predicate flips, or where a function changes sign.

/// Bisects between `good` (predicate true) and `bad` (predicate false) until the bracket is
/// narrower than `tol` or `max_evals` evaluations are spent; returns `(last good, first bad)`.
pub fn bisect_predicate<P: FnMut(f64) -> bool>(
    mut pred: P,
    good: f64,
    bad: f64,
    tol: f64,
    max_evals: usize,
) -> (f64, f64) {
    let (mut g, mut b) = (good, bad);
    let mut n = 0;
    while (b - g).abs() > tol && n < max_evals {
        let m = 0.5 * (g + b);
        if pred(m) {
            g = m;
        } else {
            b = m;
        }
        n += 1;
    }
    (g, b)
}

/// Finds a sign change of `f` in `[a, b]` (`f(a)` and `f(b)` of opposite signs) by bisection
/// to `tol`; returns the midpoint of the final bracket, or `None` without a sign change.
pub fn bisect_sign<F: FnMut(f64) -> f64>(mut f: F, a: f64, b: f64, tol: f64) -> Option<f64> {
    let (mut lo, mut hi) = (a, b);
    let mut flo = f(lo);
    let fhi = f(hi);
    if !(flo.is_finite() && fhi.is_finite()) || flo.signum() == fhi.signum() {
        return None;
    }
    for _ in 0..200 {
        if (hi - lo).abs() <= tol {
            break;
        }
        let m = 0.5 * (lo + hi);
        let fm = f(m);
        if fm.signum() == flo.signum() {
            lo = m;
            flo = fm;
        } else {
            hi = m;
        }
    }
    Some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brackets_a_threshold() {
        let (g, b) = bisect_predicate(|x| x < 0.7, 0.0, 1.0, 1e-6, 100);
        assert!(g < 0.7 && b >= 0.7 && b - g <= 1e-6);
        let r = bisect_sign(|x| x * x - 2.0, 0.0, 2.0, 1e-12).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-10);
        assert!(bisect_sign(|x| x * x + 1.0, -1.0, 1.0, 1e-9).is_none());
    }
}
