//! Where a state's error enters its settling band for the last time, located between the
//! output samples: on the exact solution `e^{M s} xi_k` of a linear loop ([`super::WindowModel`]),
//! otherwise on the cubic Hermite interpolant of the samples (slopes by central differences).
//! The root of `|e(t)| = band` in the sample interval is found by the Illinois variant of
//! regula falsi, so the settling time moves continuously with the parameters (it jumps only
//! where a peak of the response enters or leaves the band).

use super::{ExactWindow, Trajectory};

/// The time in `(t_k, t_{k+1}]` where state `s`'s error `x_s - r` enters `|e| <= lim`, given
/// that sample `k` is outside the band and every later sample inside.
pub(super) fn crossing(
    tr: &Trajectory<'_>,
    s: usize,
    r: f64,
    lim: f64,
    k: usize,
    exact: Option<ExactWindow<'_>>,
) -> f64 {
    let (n, dt) = (tr.n, tr.dt);
    let rows = tr.x.len() / n;
    let e = |i: usize| tr.x[i * n + s] - r;
    let sign = e(k).signum();
    let t0 = k as f64 * dt;
    let g1 = sign * e(k + 1) - lim;
    if g1 >= 0.0 {
        return t0 + dt;
    }
    let g0 = sign * e(k) - lim;
    let root = match exact {
        Some(w) => illinois(
            |sigma| {
                w.model
                    .state_at(tr.x, tr.u, k, w.disturbance, sigma)
                    .map_or(f64::NAN, |x| sign * (x[s] - r) - lim)
            },
            dt,
            g0,
            g1,
        ),
        None => {
            let slope = |i: usize| {
                if i == 0 {
                    (e(1) - e(0)) / dt
                } else if i + 1 >= rows {
                    (e(i) - e(i - 1)) / dt
                } else {
                    (e(i + 1) - e(i - 1)) / (2.0 * dt)
                }
            };
            let (y0, y1, m0, m1) = (e(k), e(k + 1), slope(k), slope(k + 1));
            illinois(
                |sigma| sign * hermite(y0, y1, m0 * dt, m1 * dt, sigma / dt) - lim,
                dt,
                g0,
                g1,
            )
        }
    };
    t0 + root
}

/// The cubic Hermite interpolant on `[0, 1]` with end values `y0, y1` and end slopes (per unit
/// of the normalised time) `d0, d1`.
fn hermite(y0: f64, y1: f64, d0: f64, d1: f64, u: f64) -> f64 {
    let u2 = u * u;
    let u3 = u2 * u;
    (2.0 * u3 - 3.0 * u2 + 1.0) * y0
        + (u3 - 2.0 * u2 + u) * d0
        + (-2.0 * u3 + 3.0 * u2) * y1
        + (u3 - u2) * d1
}

/// A root of `g` in `[0, h]` with `g(0) = g0 > 0 >= g(h) = g1` (Illinois regula falsi, to a
/// relative width of 1e-13 of `h`); a NaN value falls back to bisection's midpoint.
fn illinois(g: impl Fn(f64) -> f64, h: f64, g0: f64, g1: f64) -> f64 {
    let (mut a, mut b) = (0.0, h);
    let (mut ga, mut gb) = (g0, g1);
    let mut side = 0i8;
    for _ in 0..100 {
        if b - a <= 1e-13 * h {
            break;
        }
        let mut c = b - gb * (b - a) / (gb - ga);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let gc = g(c);
        if gc.is_nan() {
            return 0.5 * (a + b);
        }
        if gc == 0.0 {
            return c;
        }
        if gc > 0.0 {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        } else {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        }
    }
    // the band's edge: the first time inside it
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn illinois_finds_the_root_of_a_smooth_function() {
        let r = illinois(|t| 0.3 - t * t, 1.0, 0.3, -0.7);
        assert!((r - 0.3f64.sqrt()).abs() < 1e-12, "{r}");
    }

    #[test]
    fn hermite_reproduces_cubics() {
        // y = u^3 - u on [0, 1]: y0 = 0, y1 = 0, y'(0) = -1, y'(1) = 2
        for u in [0.0, 0.25, 0.5, 0.9, 1.0] {
            let h = hermite(0.0, 0.0, -1.0, 2.0, u);
            assert!((h - (u * u * u - u)).abs() < 1e-15);
        }
    }
}
