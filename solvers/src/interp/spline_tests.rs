//! Tests of [`CubicSpline`]: exact on cubics (and lines), C2 at the nodes, periodic closure,
//! convergence on a smooth function, and the errors.

use super::*;

/// A seeded uneven grid on `[0, len]` with `n` points.
fn uneven(n: usize, len: f64) -> Vec<f64> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut steps: Vec<f64> = (0..n - 1)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            0.3 + (state >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect();
    let total: f64 = steps.iter().sum();
    for s in &mut steps {
        *s *= len / total;
    }
    let mut x = vec![0.0];
    for s in steps {
        x.push(x.last().unwrap() + s);
    }
    x[n - 1] = len;
    x
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn exact_on_cubics_with_their_end_curvature_and_natural_on_lines() {
    let f = |t: f64| {
        [
            0.5 * t * t * t - 2.0 * t * t + t - 3.0,
            1.5 * t * t - 4.0 * t + 1.0,
            3.0 * t - 4.0,
        ]
    };
    for n in [2, 3, 4, 7, 40] {
        let x = uneven(n, 2.5);
        let y: Vec<f64> = x.iter().map(|&t| f(t)[0]).collect();
        let ends = SplineEnds::Curvature {
            first: f(0.0)[2],
            last: f(2.5)[2],
        };
        let s = CubicSpline::new(x.clone(), y, ends).unwrap();
        for k in 0..=500 {
            // inside only: outside, the continuation is the end's quadratic, not the cubic
            let t = 2.5 * k as f64 / 500.0;
            let got = s.eval(t);
            let want = f(t);
            for d in 0..3 {
                assert!(
                    close(got[d], want[d], 1e-11),
                    "n {n} t {t} d{d}: {} vs {}",
                    got[d],
                    want[d]
                );
            }
        }
        // a line is exact for the natural spline, inside and outside
        let y: Vec<f64> = x.iter().map(|&t| 0.7 - 1.3 * t).collect();
        let s = CubicSpline::natural(x, y).unwrap();
        for t in [-1.0, 0.0, 0.3, 1.7, 2.5, 4.0] {
            let got = s.eval(t);
            assert!(close(got[0], 0.7 - 1.3 * t, 1e-13), "{t}");
            assert!(close(got[1], -1.3, 1e-12) && got[2].abs() < 1e-11, "{t}");
        }
    }
}

#[test]
fn c2_at_the_nodes_and_natural_ends() {
    let x = uneven(12, 3.0);
    let y: Vec<f64> = x.iter().map(|&t| (2.0 * t).sin() + 0.3 * t * t).collect();
    let s = CubicSpline::natural(x.clone(), y.clone()).unwrap();
    let eps = 1e-9;
    for (i, &xi) in x.iter().enumerate() {
        let (l, r) = (s.eval(xi - eps), s.eval(xi + eps));
        assert!(close(s.eval(xi)[0], y[i], 1e-14), "interpolates at {i}");
        assert!((l[0] - r[0]).abs() < 1e-7, "y at {i}");
        assert!((l[1] - r[1]).abs() < 1e-6, "y' at {i}");
        assert!((l[2] - r[2]).abs() < 1e-6, "y'' at {i}");
    }
    let m = s.second_derivatives();
    assert_eq!((m[0], m[11]), (0.0, 0.0));
    // the continuation outside is the end's line, C2 across the end
    let hi = s.eval(3.0);
    let out = s.eval(3.5);
    assert!(close(out[0], hi[0] + 0.5 * hi[1], 1e-13) && out[2] == 0.0);
}

#[test]
fn periodic_closure_and_repetition() {
    for n in [3, 4, 9, 50] {
        let x = uneven(n, 2.0);
        let w = std::f64::consts::PI;
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, &t)| if i == n - 1 { 0.2 } else { 0.2 + (w * t).sin() })
            .collect();
        let s = CubicSpline::periodic(x.clone(), y).unwrap();
        assert_eq!(s.period(), Some(2.0));
        // value, slope and curvature agree across the seam
        let (a, b) = (s.eval(0.0), s.eval(2.0 - 1e-12));
        for d in 0..3 {
            assert!((a[d] - b[d]).abs() < 1e-8, "n {n} d{d}: {a:?} {b:?}");
        }
        let (l, r) = (s.eval(-1e-9), s.eval(1e-9));
        assert!(
            (l[1] - r[1]).abs() < 1e-6 && (l[2] - r[2]).abs() < 1e-5,
            "n {n}"
        );
        // the spline repeats, forward and backward
        for t in [0.1, 0.77, 1.93] {
            let v = s.eval(t);
            for k in [-3.0, -1.0, 1.0, 5.0] {
                let u = s.eval(t + 2.0 * k);
                for d in 0..3 {
                    assert!(close(u[d], v[d], 1e-9), "n {n} t {t} k {k}");
                }
            }
        }
    }
}

#[test]
fn periodic_spline_converges_to_a_periodic_function() {
    // sin on a uniform grid of one period: error O(h^4) in the value, O(h^2) in y''
    let mut last = [f64::INFINITY; 3];
    for n in [17, 33, 65, 129] {
        let x: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let tau = std::f64::consts::TAU;
        let mut y: Vec<f64> = x.iter().map(|&t| (tau * t).sin()).collect();
        y[n - 1] = y[0];
        let s = CubicSpline::periodic(x, y).unwrap();
        let mut err = [0.0f64; 3];
        for k in 0..1000 {
            let t = k as f64 / 1000.0 + 0.0003;
            let got = s.eval(t);
            let want = [
                (tau * t).sin(),
                tau * (tau * t).cos(),
                -tau * tau * (tau * t).sin(),
            ];
            for d in 0..3 {
                err[d] = err[d].max((got[d] - want[d]).abs());
            }
        }
        if last[0].is_finite() {
            assert!(
                err[0] < last[0] / 12.0,
                "value error {err:?} after {last:?}"
            );
            assert!(
                err[2] < last[2] / 3.0,
                "curvature error {err:?} after {last:?}"
            );
        }
        last = err;
    }
    assert!(
        last[0] < 1e-7 && last[1] < 1e-4 && last[2] < 2e-2,
        "{last:?}"
    );
}

#[test]
fn the_solution_satisfies_the_spline_equations() {
    // residual of the tridiagonal equations at the interior nodes, scaled by n eps
    let x = uneven(200, 10.0);
    let y: Vec<f64> = x.iter().map(|&t| (t * 1.7).cos() * t).collect();
    let s = CubicSpline::natural(x.clone(), y.clone()).unwrap();
    let m = s.second_derivatives();
    for i in 1..199 {
        let (h0, h1) = (x[i] - x[i - 1], x[i + 1] - x[i]);
        let lhs = h0 * m[i - 1] + 2.0 * (h0 + h1) * m[i] + h1 * m[i + 1];
        let rhs = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
        assert!(
            (lhs - rhs).abs() < 200.0 * f64::EPSILON * rhs.abs().max(10.0),
            "{i}"
        );
    }
}

#[test]
fn errors() {
    assert!(matches!(
        CubicSpline::natural(vec![0.0], vec![1.0]),
        Err(InterpError::TooFewPoints { got: 1, .. })
    ));
    assert!(matches!(
        CubicSpline::natural(vec![0.0, 1.0, 1.0], vec![1.0, 2.0, 3.0]),
        Err(InterpError::NotIncreasing { index: 2, .. })
    ));
    assert!(matches!(
        CubicSpline::natural(vec![0.0, 1.0], vec![1.0, f64::NAN]),
        Err(InterpError::NonFinite { index: 1, .. })
    ));
    assert!(matches!(
        CubicSpline::natural(vec![0.0, 1.0], vec![1.0]),
        Err(InterpError::Shape {
            expected: 2,
            got: 1
        })
    ));
    let e = CubicSpline::periodic(vec![0.0, 1.0, 2.0], vec![1.0, 2.0, 1.5]).unwrap_err();
    assert!(
        e.to_string().contains("last value to equal its first"),
        "{e}"
    );
    assert!(
        CubicSpline::natural(vec![0.0, 1.0], vec![0.0, 1.0])
            .unwrap()
            .eval(f64::NAN)[0]
            .is_nan()
    );
}
