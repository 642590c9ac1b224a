use super::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

/// scipy 1.x `PchipInterpolator` on the data below (tests/reference/pchip_reference.py).
const REF_1D: [(f64, f64, f64); 10] = [
    (-1.0, 2.0, -2.25),
    (-0.8, 1.6375, -1.3125000000000002),
    (-0.55, 1.5, 0.0),
    (-0.1, 0.6120238805970148, -3.240119402985074),
    (0.0, 0.3, -2.925373134328358),
    (0.13, -0.24936156716417904, -3.80481343283582),
    (0.5, -0.4, 0.0),
    (0.95, 0.19533073929960998, 17.906614785992225),
    (1.3, 0.8759503579085888, 0.14892627423398477),
    (1.7, 0.9000000000000001, 5.551115123125783e-17),
];

fn data_1d() -> Pchip {
    Pchip::new(
        vec![-1.0, -0.6, -0.5, 0.0, 0.2, 0.9, 1.0, 1.7],
        vec![2.0, 1.5, 1.5, 0.3, -0.4, -0.4, 0.8, 0.9],
    )
    .unwrap()
}

#[test]
fn one_dimensional_values_and_slopes_match_scipy() {
    let p = data_1d();
    for (t, v, d) in REF_1D {
        let (y, dy) = p.eval(t, Extrapolation::Error).unwrap();
        assert!(close(y, v, 1e-14), "{t}: {y} vs {v}");
        assert!(close(dy, d, 1e-13), "{t}: {dy} vs {d}");
    }
}

#[test]
fn no_overshoot_and_monotone_where_the_data_are() {
    let p = data_1d();
    let x = p.x().to_vec();
    let y = p.y().to_vec();
    for i in 0..x.len() - 1 {
        let (lo, hi) = (y[i].min(y[i + 1]), y[i].max(y[i + 1]));
        let mut prev = y[i];
        for k in 0..=200 {
            let t = x[i] + (x[i + 1] - x[i]) * k as f64 / 200.0;
            let (v, _) = p.eval(t, Extrapolation::Error).unwrap();
            assert!(v >= lo - 1e-15 && v <= hi + 1e-15, "overshoot at {t}: {v}");
            // monotone between the nodes, in the data's direction
            assert!(
                (v - prev) * (y[i + 1] - y[i]) >= -1e-15,
                "not monotone at {t}"
            );
            prev = v;
        }
    }
}

#[test]
fn derivative_is_that_of_the_interpolant() {
    let p = data_1d();
    for k in 1..170 {
        let t = -1.0 + k as f64 * 0.01 + 0.003;
        let (_, d) = p.eval(t, Extrapolation::Error).unwrap();
        // the piece is a cubic: a central difference with h = 1e-5 is exact to O(h^2 y''')
        let h = 1e-5;
        let fd = (p.eval(t + h, Extrapolation::Error).unwrap().0
            - p.eval(t - h, Extrapolation::Error).unwrap().0)
            / (2.0 * h);
        assert!(close(d, fd, 1e-6), "{t}: {d} vs {fd}");
    }
}

#[test]
fn linear_data_are_reproduced_exactly_and_extrapolation_is_a_choice() {
    let x: Vec<f64> = (0..=400).map(|i| -1.0 + i as f64 * 0.005).collect();
    let y: Vec<f64> = x.iter().map(|v| -3.0 * v + 0.5).collect();
    let p = Pchip::new(x, y).unwrap();
    for k in 0..1000 {
        let t = -1.0 + 2.0 * k as f64 / 999.0;
        let (v, d) = p.eval(t, Extrapolation::Error).unwrap();
        assert!((v - (-3.0 * t + 0.5)).abs() < 1e-14, "{t}");
        assert!((d + 3.0).abs() < 1e-12, "{t}: {d}");
    }
    assert!(p.eval(1.0 + 1e-12, Extrapolation::Error).is_none());
    assert!(p.eval(-1.5, Extrapolation::Error).is_none());
    assert!(p.eval(f64::NAN, Extrapolation::Linear).is_none());
    let (v, d) = p.eval(2.0, Extrapolation::Linear).unwrap();
    assert!((v - (-5.5)).abs() < 1e-12 && (d + 3.0).abs() < 1e-12);
    let (v, _) = p.eval(-3.0, Extrapolation::Linear).unwrap();
    assert!((v - 9.5).abs() < 1e-12);
}

#[test]
fn bad_data_are_typed_errors() {
    assert_eq!(
        Pchip::new(vec![0.0], vec![1.0]).unwrap_err(),
        InterpError::TooFewPoints { axis: "x", got: 1 }
    );
    assert!(matches!(
        Pchip::new(vec![0.0, 1.0, 1.0], vec![1.0, 2.0, 3.0]).unwrap_err(),
        InterpError::NotIncreasing { index: 2, .. }
    ));
    assert!(matches!(
        Pchip::new(vec![0.0, 1.0], vec![1.0, f64::NAN]).unwrap_err(),
        InterpError::NonFinite {
            what: "y",
            index: 1,
            ..
        }
    ));
    assert!(matches!(
        Pchip::new(vec![0.0, 1.0], vec![1.0]).unwrap_err(),
        InterpError::Shape { .. }
    ));
    assert!(matches!(
        Pchip2::new(vec![0.0, 1.0], vec![0.0, 1.0], vec![1.0, 2.0, 3.0]).unwrap_err(),
        InterpError::Shape {
            expected: 4,
            got: 3
        }
    ));
}

/// scipy `RegularGridInterpolator(method="pchip")`: (s, t, value, d/ds, d/dt), derivatives by
/// central differences with h = 1e-6.
const REF_2D: [(f64, f64, f64, f64, f64); 6] = [
    (
        -0.9,
        -1.5,
        -2.5645535406490283,
        -0.30796695415172093,
        0.8216666669956627,
    ),
    (
        -0.5,
        0.0,
        -2.377375060459887,
        2.04065337361188,
        -0.11111111120065686,
    ),
    (
        0.3,
        1.1,
        2.506112465904654,
        5.548546241500269,
        1.4781768241762048,
    ),
    (
        0.95,
        -1.99,
        -0.9741416711225663,
        -1.9080643790531977,
        2.8736939102912844,
    ),
    (
        0.0,
        0.5,
        0.2379238688166565,
        5.7504774105821,
        0.61152320363017,
    ),
    (
        1.0,
        2.0,
        6.892082740227452,
        1.7156331341756246,
        2.6666664532077866,
    ),
];

fn data_2d() -> Pchip2 {
    let gx: Vec<f64> = vec![-1.0, -0.5, 0.1, 0.6, 1.0];
    let gy: Vec<f64> = vec![-2.0, -1.0, 0.5, 2.0];
    let mut z = Vec::new();
    for a in &gx {
        for b in &gy {
            z.push((2.0 * a).tanh() * 3.0 + b * b.abs() * 0.5 + a * b);
        }
    }
    Pchip2::new(gx, gy, z).unwrap()
}

#[test]
fn two_dimensional_tensor_product_matches_scipy() {
    let p = data_2d();
    for (s, t, v, ds, dt) in REF_2D {
        let (a, b, c) = p.eval(s, t, Extrapolation::Error).unwrap();
        assert!(close(a, v, 1e-13), "({s}, {t}): {a} vs {v}");
        // the reference differences straddle nodes, where the interpolant is only C1
        assert!(close(b, ds, 1e-5), "({s}, {t}): d/ds {b} vs {ds}");
        assert!(close(c, dt, 1e-5), "({s}, {t}): d/dt {c} vs {dt}");
    }
    assert!(p.eval(1.1, 0.0, Extrapolation::Error).is_none());
    assert!(p.eval(0.0, -2.1, Extrapolation::Error).is_none());
    assert!(p.eval(1.1, -2.1, Extrapolation::Linear).is_some());
}

#[test]
fn two_dimensional_derivatives_are_those_of_the_interpolant() {
    let p = data_2d();
    let h = 1e-6;
    for (s, t) in [(-0.77, -1.3), (0.05, 0.2), (0.44, 1.9), (0.81, -0.6)] {
        let (_, ds, dt) = p.eval(s, t, Extrapolation::Error).unwrap();
        let f = |a: f64, b: f64| p.eval(a, b, Extrapolation::Error).unwrap().0;
        let fs = (f(s + h, t) - f(s - h, t)) / (2.0 * h);
        let ft = (f(s, t + h) - f(s, t - h)) / (2.0 * h);
        assert!(close(ds, fs, 1e-7), "({s}, {t}): {ds} vs {fs}");
        assert!(close(dt, ft, 1e-7), "({s}, {t}): {dt} vs {ft}");
    }
}
