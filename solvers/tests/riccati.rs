//! Riccati solvers against references with known answers: the paper's cart-pole gains, closed
//! forms, the CAREX benchmark collection (Benner, Laub, Mehrmann, "A collection of benchmark
//! examples for the numerical solution of algebraic Riccati equations I: continuous-time case",
//! SPC 95_22, 1995; examples rebuilt from their definitions, numbered as in the collection's
//! `carex.m`, 1-20), scipy's solvers, and every error variant.

use nalgebra::{DMatrix, dmatrix};
use num_complex::Complex64;
use solvers::riccati::{
    RiccatiError, RiccatiSettings, RiccatiSolution, care, dare, is_stabilisable, lyapunov, stein,
};

fn settings() -> RiccatiSettings {
    RiccatiSettings::default()
}

fn cart_pole() -> (DMatrix<f64>, DMatrix<f64>) {
    let a = dmatrix![
        0.0, 1.0, 0.0, 0.0;
        0.0, -0.1739, 2.1326, -0.2899;
        0.0, 0.0, 0.0, 1.0;
        0.0, -0.3106, 21.3261, -0.5176
    ];
    (a, dmatrix![0.0; 0.5797; 0.0; 1.0352])
}

/// Relative CARE residual, computed independently of the solver (the quadratic term as
/// `(X B) R^{-1} (X B)^T`, which avoids the cancellation of an explicit `X G X`).
fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    let xb = x * b;
    let xgx = &xb * r.clone().try_inverse().unwrap() * xb.transpose();
    let res = a.transpose() * x + x * a - &xgx + q;
    res.norm() / (2.0 * (x * a).norm() + xgx.norm() + q.norm())
}

/// Max-entry relative difference.
fn rel_diff(x: &DMatrix<f64>, y: &DMatrix<f64>) -> f64 {
    (x - y).amax() / y.amax()
}

fn assert_symmetric_stabilising(s: &RiccatiSolution) {
    assert!((&s.x - s.x.transpose()).amax() <= 1e-15 * s.x.amax());
    assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
    let sorted = s
        .closed_loop_eigenvalues
        .windows(2)
        .all(|w| (w[0].re, w[0].im) <= (w[1].re, w[1].im));
    assert!(sorted, "{:?}", s.closed_loop_eigenvalues);
}

// ---------------------------------------------------------------- the paper's system

#[test]
fn paper_cart_pole_gain_r_0_1() {
    let (a, b) = cart_pole();
    let s = care(
        &a,
        &b,
        &DMatrix::identity(4, 4),
        &dmatrix![0.1],
        &settings(),
    )
    .unwrap();
    // The paper's printed K, and scipy.linalg.solve_continuous_are's.
    let printed = [-3.1623, -6.5988, 66.4903, 14.8010];
    let scipy = [-3.16227766, -6.59901528, 66.48990476, 14.80102622];
    for j in 0..4 {
        assert!((s.k[(0, j)] - printed[j]).abs() < 1e-3, "K = {}", s.k);
        assert!((s.k[(0, j)] - scipy[j]).abs() < 1e-7, "K = {}", s.k);
    }
    // K_1 = -sqrt(Q_11 / R) exactly (the cart position is a pure integrator).
    assert!((s.k[(0, 0)] + 10f64.sqrt()).abs() < 1e-12);
    assert!(s.residual_rel < 1e-14, "{}", s.residual_rel);
    assert!(care_residual(&a, &b, &DMatrix::identity(4, 4), &dmatrix![0.1], &s.x) < 1e-14);
    assert!(!s.info.ill_conditioned);
    assert_symmetric_stabilising(&s);
    // The closed-loop eigenvalues are those of A - B K.
    let acl = &a - &b * &s.k;
    let ev = acl.complex_eigenvalues();
    for l in &s.closed_loop_eigenvalues {
        assert!(ev.iter().any(|e| (e - l).norm() < 1e-9), "{l}");
    }
}

#[test]
fn condition_estimate_matches_an_independent_evaluation() {
    // The same first-order bound evaluated with scipy.linalg.solve_continuous_lyapunov and
    // exact 2-norms (numpy.linalg.norm(., 2)) on scipy's X: 987.9165476 for the cart-pole
    // (Q = I, R = 0.1), 1.1806116e5 for the n = 100 benchmark system.
    let (a, b) = cart_pole();
    let s = care(
        &a,
        &b,
        &DMatrix::identity(4, 4),
        &dmatrix![0.1],
        &settings(),
    )
    .unwrap();
    let rel = (s.info.condition_estimate - 987.9165476) / 987.9165476;
    assert!(rel.abs() < 1e-3, "{:?}", s.info);
    let (a, b) = lcg_system(100, 10, 1, 0.3);
    let s = care(
        &a,
        &b,
        &DMatrix::identity(100, 100),
        &DMatrix::identity(10, 10),
        &settings(),
    )
    .unwrap();
    let rel = (s.info.condition_estimate - 1.1806116e5) / 1.1806116e5;
    assert!(rel.abs() < 1e-3, "{:?}", s.info);
    assert!(!s.info.ill_conditioned && s.residual_rel < 1e-14);
}

#[test]
fn paper_cart_pole_gain_r_1() {
    let (a, b) = cart_pole();
    let s = care(
        &a,
        &b,
        &DMatrix::identity(4, 4),
        &dmatrix![1.0],
        &settings(),
    )
    .unwrap();
    // The paper's text (R = 1), to the printed digits; scipy gives
    // (-1, -3.04526037, 52.21667095, 11.11501104).
    let printed = [-1.0, -3.045, 52.22, 11.12];
    let digits = [1e-9, 5e-4, 5e-3, 5e-3];
    for j in 0..4 {
        assert!((s.k[(0, j)] - printed[j]).abs() <= digits[j], "K = {}", s.k);
    }
    assert!((s.k[(0, 2)] - 52.21667095).abs() < 1e-7);
    assert!(s.residual_rel < 1e-14);
}

// ---------------------------------------------------------------- closed forms

#[test]
fn scalar_care_closed_form() {
    for &(a, b, q, r) in &[
        (1.0, 1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0, 0.1),
        (5.0, 2.0, 0.0, 1.0),
        (0.0, 1.0, 4.0, 2.0),
    ] {
        let s = care(
            &dmatrix![a],
            &dmatrix![b],
            &dmatrix![q],
            &dmatrix![r],
            &settings(),
        )
        .unwrap();
        let x = (a + (a * a + b * b * q / r).sqrt()) * r / (b * b);
        assert!(
            (s.x[(0, 0)] - x).abs() <= 1e-14 * x.abs().max(1.0),
            "a={a}: {} vs {x}",
            s.x
        );
        assert!((s.k[(0, 0)] - b * x / r).abs() <= 1e-13 * (b * x / r).abs().max(1.0));
        let pole = -(a * a + b * b * q / r).sqrt();
        assert!((s.closed_loop_eigenvalues[0].re - pole).abs() < 1e-13 * pole.abs());
    }
}

#[test]
fn double_integrator_closed_form() {
    let s = care(
        &dmatrix![0.0, 1.0; 0.0, 0.0],
        &dmatrix![0.0; 1.0],
        &DMatrix::identity(2, 2),
        &dmatrix![1.0],
        &settings(),
    )
    .unwrap();
    let r3 = 3f64.sqrt();
    assert!(rel_diff(&s.x, &dmatrix![r3, 1.0; 1.0, r3]) < 1e-15);
    // Closed loop s^2 + sqrt 3 s + 1: eigenvalues (-sqrt 3 -+ i) / 2.
    let expect = [
        Complex64::new(-r3 / 2.0, -0.5),
        Complex64::new(-r3 / 2.0, 0.5),
    ];
    for (l, e) in s.closed_loop_eigenvalues.iter().zip(expect) {
        assert!((l - e).norm() < 1e-14, "{l}");
    }
}

#[test]
fn scalar_dare_closed_form() {
    for &(a, b, q, r) in &[
        (2.0, 1.0, 1.0, 1.0),
        (0.5, 1.0, 1.0, 1.0),
        (1.0, 0.1, 2.0, 0.5),
        (-3.0, 2.0, 0.0, 1.0),
    ] {
        let s = dare(
            &dmatrix![a],
            &dmatrix![b],
            &dmatrix![q],
            &dmatrix![r],
            &settings(),
        )
        .unwrap();
        // b^2 x^2 + (r - a^2 r - q b^2) x - q r = 0, positive root.
        let p = r - a * a * r - q * b * b;
        let x = (-p + (p * p + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        assert!(
            (s.x[(0, 0)] - x).abs() <= 1e-13 * x.abs().max(1.0),
            "a={a}: {} vs {x}",
            s.x
        );
        let k = b * x * a / (r + b * b * x);
        assert!((s.k[(0, 0)] - k).abs() <= 1e-13 * k.abs().max(1.0));
        assert!(s.closed_loop_eigenvalues[0].norm() < 1.0);
        assert!(s.residual_rel < 1e-14);
    }
}

// ---------------------------------------------------------------- CAREX

/// A CAREX example in factored form: `(A, B, Q, R)` and the exact `X` where known.
struct Carex {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    x: Option<DMatrix<f64>>,
}

fn carex(index: usize, d: f64) -> Carex {
    let (a, b, q, r, x) = match index {
        1 => (
            dmatrix![0.0, 1.0; 0.0, 0.0],
            dmatrix![0.0; 1.0],
            dmatrix![1.0, 0.0; 0.0, 2.0],
            dmatrix![1.0],
            Some(dmatrix![2.0, 1.0; 1.0, 2.0]),
        ),
        2 => (
            dmatrix![4.0, 3.0; -4.5, -3.5],
            dmatrix![1.0; -1.0],
            dmatrix![9.0, 6.0; 6.0, 4.0],
            dmatrix![1.0],
            Some(dmatrix![9.0, 6.0; 6.0, 4.0] * (1.0 + 2f64.sqrt())),
        ),
        3 => (
            dmatrix![
                0.0, 1.0, 0.0, 0.0;
                0.0, -1.89, 0.39, -5.53;
                0.0, -0.034, -2.98, 2.43;
                0.034, -0.0011, -0.99, -0.21
            ],
            dmatrix![0.0, 0.0; 0.36, -1.6; -0.95, -0.032; 0.03, 0.0],
            dmatrix![
                2.313, 2.727, 0.688, 0.023;
                2.727, 4.271, 1.148, 0.323;
                0.688, 1.148, 0.313, 0.102;
                0.023, 0.323, 0.102, 0.083
            ],
            DMatrix::identity(2, 2),
            None,
        ),
        4 => {
            let a = DMatrix::from_row_slice(
                8,
                8,
                &[
                    -0.991, 0.529, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.522, -1.051, 0.596, 0.0, 0.0,
                    0.0, 0.0, 0.0, 0.0, 0.522, -1.118, 0.596, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.522,
                    -1.548, 0.718, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.640, 0.799, 0.0, 0.0,
                    0.0, 0.0, 0.0, 0.0, 0.922, -1.721, 0.901, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922,
                    -1.823, 1.021, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.922, -1.943,
                ],
            );
            let b = DMatrix::from_row_slice(
                2,
                8,
                &[
                    3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00, -2.88, -3.04, -2.80, -2.32,
                    -3.32, -3.82, -4.12, -3.96,
                ],
            )
            .transpose()
                * 0.001;
            let q4 = dmatrix![0.5, 0.0, 0.0, 0.1; 0.1, 0.0, 0.0, 0.0; 0.0, 0.5, 0.0, 0.0; 0.0, 0.0, 0.0, 0.0];
            let mut q = DMatrix::zeros(8, 8);
            q.view_mut((0, 0), (4, 4)).fill_with_identity();
            q.view_mut((0, 4), (4, 4)).copy_from(&q4);
            q.view_mut((4, 0), (4, 4)).copy_from(&q4.transpose());
            q.view_mut((4, 4), (4, 4))
                .copy_from(&(DMatrix::identity(4, 4) * 0.1));
            (a, b, q, DMatrix::identity(2, 2), None)
        }
        5 => {
            let a = DMatrix::from_row_slice(
                9,
                9,
                &[
                    -4.019, 5.12, 0.0, 0.0, -2.082, 0.0, 0.0, 0.0, 0.87, -0.346, 0.986, 0.0, 0.0,
                    -2.34, 0.0, 0.0, 0.0, 0.97, -7.909, 15.407, -4.069, 0.0, -6.45, 0.0, 0.0, 0.0,
                    2.68, -21.816, 35.606, -0.339, -3.87, -17.8, 0.0, 0.0, 0.0, 7.39, -60.196,
                    98.188, -7.907, 0.34, -53.008, 0.0, 0.0, 0.0, 20.4, 0.0, 0.0, 0.0, 0.0, 94.0,
                    -147.2, 0.0, 53.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 94.0, -147.2, 0.0, 0.0, 0.0,
                    0.0, 0.0, 0.0, 0.0, 12.8, 0.0, -31.6, 0.0, 0.0, 0.0, 0.0, 0.0, 12.8, 0.0, 0.0,
                    18.8, -31.6,
                ],
            );
            let b = DMatrix::from_row_slice(
                3,
                9,
                &[
                    0.010, 0.003, 0.009, 0.024, 0.068, 0.0, 0.0, 0.0, 0.0, -0.011, -0.021, -0.059,
                    -0.162, -0.445, 0.0, 0.0, 0.0, 0.0, -0.151, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                    0.0,
                ],
            )
            .transpose();
            (a, b, DMatrix::identity(9, 9), DMatrix::identity(3, 3), None)
        }
        7 => {
            // Ill-conditioned as d -> 0.
            let dd = d * d;
            let s = (1.0 + dd).sqrt();
            let s2 = 2.0 + s;
            (
                dmatrix![1.0, 0.0; 0.0, -2.0],
                dmatrix![d; 0.0],
                DMatrix::from_element(2, 2, 1.0),
                dmatrix![1.0],
                Some(dmatrix![(1.0 + s) / dd, 1.0 / s2; 1.0 / s2, (1.0 - dd / (s2 * s2)) / 4.0]),
            )
        }
        8 => (
            // R nearly singular as d -> 0.
            dmatrix![-0.1, 0.0; 0.0, -0.02],
            dmatrix![0.1, 0.0; 0.001, 0.01],
            dmatrix![100.0, 1000.0; 1000.0, 10000.0],
            dmatrix![1.0 + d, 1.0; 1.0, 1.0],
            None,
        ),
        9 => {
            let s = (1.0 + 2.0 * d).sqrt();
            (
                dmatrix![0.0, d; 0.0, 0.0],
                dmatrix![0.0; 1.0],
                DMatrix::identity(2, 2),
                dmatrix![1.0],
                Some(dmatrix![s / d, 1.0; 1.0, s]),
            )
        }
        10 => {
            let d1 = d + 1.0;
            let x1 = (2.0 * d1 + (2.0 * d1 * d1 + 2.0).sqrt() + 2f64.sqrt() * d) / 2.0;
            let x2 = x1 / (x1 - d1);
            (
                dmatrix![d1, 1.0; 1.0, d1],
                DMatrix::identity(2, 2),
                DMatrix::identity(2, 2) * (d * d),
                DMatrix::identity(2, 2),
                Some(dmatrix![x1, x2; x2, x1]),
            )
        }
        11 => (
            dmatrix![3.0 - d, 1.0; 4.0, 2.0 - d],
            dmatrix![1.0; 1.0],
            dmatrix![4.0 * d - 11.0, 2.0 * d - 5.0; 2.0 * d - 5.0, 2.0 * d - 2.0],
            dmatrix![1.0],
            Some(dmatrix![2.0, 1.0; 1.0, 1.0]),
        ),
        12 => {
            // Badly scaled: ill-conditioned as d grows.
            let c = DMatrix::identity(3, 3) - DMatrix::from_element(3, 3, 2.0 / 3.0);
            let a = (&c * DMatrix::from_diagonal(&nalgebra::dvector![1.0, 2.0, 3.0]) * &c) * d;
            let q = &c * DMatrix::from_diagonal(&nalgebra::dvector![1.0 / d, 1.0, d]) * &c;
            let q = (&q + q.transpose()) * 0.5;
            let dd = d * d;
            let xd = nalgebra::dvector![
                dd + (1.0 + dd * dd).sqrt(),
                2.0 * dd + (d + 4.0 * dd * dd).sqrt(),
                3.0 * dd + d * (1.0 + 9.0 * dd).sqrt()
            ];
            let x = &c * DMatrix::from_diagonal(&xd) * &c;
            (
                a,
                DMatrix::identity(3, 3),
                q,
                DMatrix::identity(3, 3) * d,
                Some(x),
            )
        }
        13 => (
            dmatrix![
                0.0, 0.4, 0.0, 0.0;
                0.0, 0.0, 0.345, 0.0;
                0.0, -0.524 / d, -0.465 / d, 0.262 / d;
                0.0, 0.0, 0.0, -1.0 / d
            ],
            dmatrix![0.0; 0.0; 0.0; 1.0 / d],
            DMatrix::from_diagonal(&nalgebra::dvector![1.0, 0.0, 1.0, 0.0]),
            dmatrix![1.0],
            None,
        ),
        14 => (
            // Hamiltonian eigenvalues approach the imaginary axis as d -> 0.
            dmatrix![-d, 1.0, 0.0, 0.0; -1.0, -d, 0.0, 0.0; 0.0, 0.0, d, 1.0; 0.0, 0.0, -1.0, d],
            DMatrix::from_element(4, 1, 1.0),
            DMatrix::from_element(4, 4, 1.0),
            dmatrix![1.0],
            None,
        ),
        15 => {
            let l = d as usize;
            let n = 2 * l - 1;
            let mut a = DMatrix::zeros(n, n);
            let mut b = DMatrix::zeros(n, l);
            let mut c = DMatrix::zeros(l - 1, n);
            for i in 1..l {
                let (j, k) = (2 * i - 1, 2 * i - 2); // 0-based j = 2i, k = j - 1
                a[(k, k)] = -1.0;
                a[(j, k)] = 1.0;
                a[(j, j + 1)] = -1.0;
                b[(k, i - 1)] = 1.0;
                c[(i - 1, j)] = 1.0;
            }
            a[(n - 1, n - 1)] = -1.0;
            b[(n - 1, l - 1)] = 1.0;
            (
                a,
                b,
                c.transpose() * c * 10.0,
                DMatrix::identity(l, l),
                None,
            )
        }
        16 => {
            let n = d as usize;
            let mut a = DMatrix::zeros(n, n);
            for i in 0..n {
                a[(i, i)] = -2.0;
                a[(i, (i + 1) % n)] = 1.0;
                a[((i + 1) % n, i)] = 1.0;
            }
            // Circulant: X = F^* diag(lambda + sqrt(lambda^2 + 1)) F with lambda_k the
            // eigenvalues -2 + 2 cos(2 pi k / n); its first column is the inverse DFT.
            let tau = 2.0 * std::f64::consts::PI / n as f64;
            let su: Vec<f64> = (0..n)
                .map(|k| {
                    let c = (tau * k as f64).cos();
                    -2.0 + 2.0 * c + (5.0 - 8.0 * c + 4.0 * c * c).sqrt()
                })
                .collect();
            let col: Vec<f64> = (0..n)
                .map(|j| {
                    su.iter()
                        .enumerate()
                        .map(|(k, s)| s * (tau * (j * k) as f64).cos())
                        .sum::<f64>()
                        / n as f64
                })
                .collect();
            let x = DMatrix::from_fn(n, n, |i, j| col[i.abs_diff(j)]);
            (
                a,
                DMatrix::identity(n, n),
                DMatrix::identity(n, n),
                DMatrix::identity(n, n),
                Some(x),
            )
        }
        17 => {
            let n = d as usize;
            let a = DMatrix::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 });
            let mut b = DMatrix::zeros(n, 1);
            b[(n - 1, 0)] = 1.0;
            let mut q = DMatrix::zeros(n, n);
            q[(0, 0)] = 1.0;
            (a, b, q, dmatrix![1.0], None)
        }
        18 => {
            let n = d as usize;
            let (alpha, beta, gamma) = (0.01, 1.0, 1.0);
            let (b_int, c_int) = ([0.2, 0.3], [0.2, 0.3]);
            let np1 = (n + 1) as f64;
            let tri = |diag: f64, off: f64| {
                DMatrix::from_fn(n, n, |i, j| {
                    if i == j {
                        diag
                    } else if i.abs_diff(j) == 1 {
                        off
                    } else {
                        0.0
                    }
                })
            };
            let gram = tri(4.0, 1.0) / (6.0 * np1);
            let lu = gram.clone().lu();
            let a = lu.solve(&(tri(-2.0, 1.0) * (alpha * np1))).unwrap();
            // Integrals of the hat functions over the control / observation intervals.
            let hat = |i: usize, int: [f64; 2], scale: f64| {
                let i_f = i as f64;
                let lo = ((i_f - 1.0) / np1).max(int[0]);
                let hi = ((i_f + 1.0) / np1).min(int[1]);
                if lo >= hi {
                    return 0.0;
                }
                let mut v = hi - lo;
                let t = hi.min(i_f / np1);
                if lo < t {
                    v += np1 * (t * t - lo * lo) / 2.0 + i_f * (lo - t);
                }
                let t = lo.max(i_f / np1);
                if t < hi {
                    v -= np1 * (hi * hi - t * t) / 2.0 + i_f * (t - hi);
                }
                scale * v
            };
            let bvec = DMatrix::from_fn(n, 1, |i, _| hat(i + 1, b_int, beta));
            let c = DMatrix::from_fn(1, n, |_, i| hat(i + 1, c_int, gamma));
            let b = lu.solve(&bvec).unwrap();
            (a, b, c.transpose() * c, dmatrix![1.0], None)
        }
        19 => {
            let l = d as usize;
            let (mu, kappa, delta) = (4.0, 1.0, 4.0);
            let n = 2 * l;
            let mut a = DMatrix::zeros(n, n);
            for i in 0..l {
                a[(i, l + i)] = 1.0;
                let diag = if i == 0 || i == l - 1 { 1.0 } else { 2.0 };
                a[(l + i, i)] = -kappa * diag / mu;
                if i + 1 < l {
                    a[(l + i, i + 1)] = kappa / mu;
                    a[(l + i + 1, i)] = kappa / mu;
                }
                a[(l + i, l + i)] = -delta / mu;
            }
            let mut b = DMatrix::zeros(n, 2);
            b[(l, 0)] = 1.0 / mu;
            b[(n - 1, 1)] = -1.0 / mu;
            (a, b, DMatrix::identity(n, n), DMatrix::identity(2, 2), None)
        }
        _ => unreachable!("example {index} is not rebuilt here"),
    };
    Carex { a, b, q, r, x }
}

fn solve_carex(e: &Carex) -> RiccatiSolution {
    care(&e.a, &e.b, &e.q, &e.r, &settings()).unwrap()
}

/// Relative error of `x` against the exact solution, and the solver's estimate of it.
fn check_exact(index: usize, d: f64) -> (RiccatiSolution, f64) {
    let e = carex(index, d);
    let s = solve_carex(&e);
    let err = rel_diff(&s.x, e.x.as_ref().unwrap());
    assert_symmetric_stabilising(&s);
    assert!(
        s.residual_rel <= 1e-10 && care_residual(&e.a, &e.b, &e.q, &e.r, &s.x) <= 1e-10,
        "example {index} (d = {d}): residual {}",
        s.residual_rel
    );
    (s, err)
}

#[test]
fn carex_examples_with_exact_solutions() {
    // (example, parameter): well-conditioned cases, so X must be exact to rounding.
    for &(i, d) in &[
        (1, 0.0),
        (2, 0.0),
        (7, 1.0),
        (11, 3.0),
        (11, 10.0),
        (12, 1.0),
        (12, 1e6),
        (16, 64.0),
    ] {
        let (s, err) = check_exact(i, d);
        assert!(err <= 1e-13, "example {i} (d = {d}): error {err:e}");
        assert!(
            !s.info.ill_conditioned,
            "example {i} (d = {d}) flagged: {:?}",
            s.info
        );
    }
}

#[test]
fn carex_error_estimate_bounds_the_actual_error() {
    // Parametrised examples driven towards ill-conditioning; the error estimate (condition
    // times residual) must not under-report the error against the analytic solution.
    for &(i, d) in &[
        (7, 1e-3),
        (7, 1e-6),
        (9, 1e3),
        (9, 1e6),
        (10, 1e-3),
        (10, 1e-7),
        (12, 1e3),
    ] {
        let (s, err) = check_exact(i, d);
        assert!(
            err <= s.info.error_estimate.max(4.0 * f64::EPSILON),
            "example {i} (d = {d}): error {err:e} above the estimate {:e}",
            s.info.error_estimate
        );
        // The estimate is informative: not more than 10^9 above the truth for these cases.
        assert!(
            s.info.error_estimate < 1e-6,
            "example {i} (d = {d}): {:?}",
            s.info
        );
    }
    // Example 10 at d = 1e-7: a condition number near 1e7 shows in the error.
    let (s, err) = check_exact(10, 1e-7);
    assert!(
        s.info.condition_estimate > 1e6 && err > 1e-12,
        "{:?} {err:e}",
        s.info
    );
}

#[test]
fn carex_examples_without_analytic_solution() {
    // Residual-checked examples: fixed-size plants (5) and scalable ones (13-19).
    for &(i, d) in &[
        (5, 0.0),
        (13, 1.0),
        (14, 1.0),
        (15, 20.0),
        (17, 5.0),
        (18, 60.0),
        (19, 30.0),
    ] {
        let e = carex(i, d);
        let s = solve_carex(&e);
        assert_symmetric_stabilising(&s);
        let res = care_residual(&e.a, &e.b, &e.q, &e.r, &s.x);
        assert!(
            s.residual_rel <= 1e-10 && res <= 1e-10,
            "example {i} (d = {d}): {res:e}"
        );
        assert!(
            !s.info.ill_conditioned,
            "example {i} (d = {d}): {:?}",
            s.info
        );
        // The stabilising solution of these examples (Q >= 0) is positive semidefinite.
        let min_ev = s.x.clone().symmetric_eigenvalues().min();
        assert!(min_ev >= -1e-10 * s.x.amax(), "example {i}: {min_ev:e}");
    }
    // Example 17: X(1, n) = sqrt(Q0 R) = 1 is the only closed-form entry.
    let s = solve_carex(&carex(17, 5.0));
    assert!((s.x[(0, 4)] - 1.0).abs() < 1e-10, "{}", s.x[(0, 4)]);
}

#[test]
fn carex_ill_conditioned_examples_are_flagged() {
    // 8: R nearly singular; 13: stiff, badly scaled; 14: Hamiltonian eigenvalues within 1e-6
    // of the imaginary axis; 17: condition growing like 10^n (n = 21).
    for &(i, d) in &[(8, 1e-8), (13, 1e-6), (14, 1e-6), (17, 21.0)] {
        let e = carex(i, d);
        let s = solve_carex(&e);
        assert!(
            s.info.ill_conditioned,
            "example {i} (d = {d}) not flagged: {:?}",
            s.info
        );
        assert!(s.info.condition_estimate > 1e9, "example {i}: {:?}", s.info);
        assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
    }
}

#[test]
fn carex_indefinite_q_examples() {
    // Examples 3 and 4 have an indefinite Q: rejected by default, solved on request.
    for i in [3, 4] {
        let e = carex(i, 0.0);
        assert!(matches!(
            care(&e.a, &e.b, &e.q, &e.r, &settings()),
            Err(RiccatiError::QNotPositiveSemidefinite { min_eigenvalue }) if min_eigenvalue < 0.0
        ));
        let permissive = RiccatiSettings {
            allow_indefinite_q: true,
            ..settings()
        };
        let s = care(&e.a, &e.b, &e.q, &e.r, &permissive).unwrap();
        assert_symmetric_stabilising(&s);
        assert!(s.residual_rel <= 1e-13, "example {i}: {}", s.residual_rel);
        if i == 3 {
            // scipy.linalg.solve_continuous_are (scipy 1.17.1).
            let scipy = DMatrix::from_row_slice(
                4,
                4,
                &[
                    1.323859571818398,
                    0.9015328495216403,
                    0.5466340391671535,
                    -1.7672385587639616,
                    0.9015328495216403,
                    0.9606812226299112,
                    0.4334281687341033,
                    -1.1989126854651024,
                    0.5466340391671535,
                    0.4334281687341033,
                    0.46054882548934845,
                    -1.3632873589876642,
                    -1.7672385587639616,
                    -1.1989126854651024,
                    -1.3632873589876642,
                    4.461181625458079,
                ],
            );
            assert!(
                rel_diff(&s.x, &scipy) < 1e-13,
                "{:e}",
                rel_diff(&s.x, &scipy)
            );
        }
    }
}

// ---------------------------------------------------------------- scipy

/// Numbers of a reference data file (lines starting with `#` are comments).
fn data(text: &str) -> Vec<f64> {
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .flat_map(|l| l.split_whitespace().map(|v| v.parse::<f64>().unwrap()))
        .collect()
}

/// Numerical Recipes LCG mod 2^32 mapped to [-1, 1), filled row-major (A scaled by
/// 1/sqrt(n), then B), and `A - shift I`. In Python:
/// `s = (1664525*s + 1013904223) % 2**32; 2*s/2**32 - 1`.
fn lcg_system(n: usize, m: usize, seed: u64, shift: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut state = seed;
    let mut next = move || {
        state = (1_664_525 * state + 1_013_904_223) % (1 << 32);
        2.0 * state as f64 / 4_294_967_296.0 - 1.0
    };
    let scale = 1.0 / (n as f64).sqrt();
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] = scale * next();
        }
    }
    let mut b = DMatrix::zeros(n, m);
    for i in 0..n {
        for j in 0..m {
            b[(i, j)] = next();
        }
    }
    (a - DMatrix::identity(n, n) * shift, b)
}

#[test]
fn random_n50_matches_scipy() {
    let (a, b) = lcg_system(50, 5, 7, 0.4);
    // 5 of the 50 open-loop eigenvalues are unstable.
    let unstable = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.re > 0.0)
        .count();
    assert_eq!(unstable, 5);
    let (q, r) = (DMatrix::identity(50, 50), DMatrix::identity(5, 5));
    let s = care(&a, &b, &q, &r, &settings()).unwrap();
    let scipy = DMatrix::from_row_slice(50, 50, &data(include_str!("data/riccati_care_lcg50.txt")));
    assert!(s.residual_rel < 1e-13 && care_residual(&a, &b, &q, &r, &s.x) < 1e-13);
    assert!(!s.info.ill_conditioned);
    assert_symmetric_stabilising(&s);
    // scipy's own relative residual is 2e-14; the condition estimate is ~1e6.
    let diff = rel_diff(&s.x, &scipy);
    assert!(diff < 1e-10, "{diff:e}");
    assert!(diff <= s.info.error_estimate, "{diff:e} vs {:?}", s.info);
}

#[test]
fn random_half_unstable_n50_refines_to_rounding_level() {
    // Without the shift, 25 unstable modes are steered by 5 inputs: ||X|| ~ 1e6, the condition
    // estimate is ~ 3e7 (the cart-pole's is ~ 1e3), and the explicit X G X cancels by a factor
    // 1e7. scipy's relative residual here is 7e-11; Newton refinement with the factored
    // quadratic term reaches rounding level.
    let (a, b) = lcg_system(50, 5, 7, 0.0);
    let (q, r) = (DMatrix::identity(50, 50), DMatrix::identity(5, 5));
    let s = care(&a, &b, &q, &r, &settings()).unwrap();
    let res = care_residual(&a, &b, &q, &r, &s.x);
    // Rounding floor here is ~1e-13 (numpy reaches 9e-14 with the same Newton step).
    assert!(s.residual_rel < 5e-13 && res < 5e-13, "{res:e}");
    assert!(s.info.refinement_steps >= 1, "{:?}", s.info);
    assert!(s.info.condition_estimate > 1e6, "{:?}", s.info);
    assert_symmetric_stabilising(&s);
}

#[test]
fn dare_cart_pole_at_2ms_matches_scipy() {
    let v = data(include_str!("data/riccati_dare_cart_pole.txt"));
    assert_eq!(v.len(), 16 + 4 + 16 + 4);
    let ad = DMatrix::from_row_slice(4, 4, &v[0..16]);
    let bd = DMatrix::from_row_slice(4, 1, &v[16..20]);
    let x_scipy = DMatrix::from_row_slice(4, 4, &v[20..36]);
    let k_scipy = DMatrix::from_row_slice(1, 4, &v[36..40]);
    let (q, r) = (DMatrix::identity(4, 4), dmatrix![0.1]);
    let s = dare(&ad, &bd, &q, &r, &settings()).unwrap();
    assert!(
        rel_diff(&s.x, &x_scipy) < 1e-9,
        "{:e}",
        rel_diff(&s.x, &x_scipy)
    );
    assert!(rel_diff(&s.k, &k_scipy) < 1e-9, "{} vs {}", s.k, k_scipy);
    // Independent DARE residual.
    let xb = &s.x * &bd;
    let kk = (&r + bd.transpose() * &xb).try_inverse().unwrap() * bd.transpose() * &s.x * &ad;
    let res = ad.transpose() * &s.x * &ad - &s.x - ad.transpose() * &xb * &kk + &q;
    let denom = (ad.transpose() * &s.x * &ad).norm() + s.x.norm() + q.norm();
    assert!(res.norm() / denom < 1e-13, "{:e}", res.norm() / denom);
    assert!(s.residual_rel < 1e-13);
    assert!(s.closed_loop_eigenvalues.iter().all(|l| l.norm() < 1.0));
    // Sampling at 2 ms barely changes the continuous gain (-3.162, -6.599, 66.49, 14.80).
    let kc = care(&cart_pole().0, &cart_pole().1, &q, &r, &settings())
        .unwrap()
        .k;
    assert!(rel_diff(&s.k, &kc) < 0.01);
}

#[test]
fn dare_without_detectability_still_finds_the_stabilising_solution() {
    // Q = 0 with unstable modes: the minimal solution is 0, the stabilising one is not.
    let a = dmatrix![1.2, 0.3; 0.0, -1.5];
    let b = dmatrix![1.0; 1.0];
    let s = dare(&a, &b, &DMatrix::zeros(2, 2), &dmatrix![1.0], &settings()).unwrap();
    assert!(s.closed_loop_eigenvalues.iter().all(|l| l.norm() < 1.0));
    assert!(s.residual_rel < 1e-13, "{}", s.residual_rel);
    // Minimum-energy stabilisation mirrors the unstable poles into the unit disc: 1/1.2, -1/1.5.
    let mut ev: Vec<f64> = s.closed_loop_eigenvalues.iter().map(|l| l.re).collect();
    ev.sort_by(f64::total_cmp);
    assert!(
        (ev[0] + 1.0 / 1.5).abs() < 1e-10 && (ev[1] - 1.0 / 1.2).abs() < 1e-10,
        "{ev:?}"
    );
}

#[test]
fn lyapunov_and_stein_on_the_closed_loop() {
    // The cost-to-go of u = -K x: A_cl^T P + P A_cl + Q + K^T R K = 0 gives P = X.
    let (a, b) = cart_pole();
    let (q, r) = (DMatrix::identity(4, 4), dmatrix![0.1]);
    let s = care(&a, &b, &q, &r, &settings()).unwrap();
    let acl = &a - &b * &s.k;
    let p = lyapunov(&acl, &(&q + s.k.transpose() * &r * &s.k)).unwrap();
    assert!(rel_diff(&p, &s.x) < 1e-12);
    // Discrete analogue on the sampled loop.
    let v = data(include_str!("data/riccati_dare_cart_pole.txt"));
    let (ad, bd) = (
        DMatrix::from_row_slice(4, 4, &v[0..16]),
        DMatrix::from_row_slice(4, 1, &v[16..20]),
    );
    let sd = dare(&ad, &bd, &q, &r, &settings()).unwrap();
    let adcl = &ad - &bd * &sd.k;
    let pd = stein(&adcl, &(&q + sd.k.transpose() * &r * &sd.k)).unwrap();
    assert!(rel_diff(&pd, &sd.x) < 1e-10, "{:e}", rel_diff(&pd, &sd.x));
}

// ---------------------------------------------------------------- errors

#[test]
fn non_stabilisable_pair_names_the_mode() {
    // The third state is unstable (eigenvalue 1) and no input reaches it.
    let a = dmatrix![0.0, 1.0, 0.0; -2.0, -3.0, 0.0; 0.0, 0.0, 1.0];
    let b = dmatrix![0.0; 1.0; 0.0];
    let q = DMatrix::identity(3, 3);
    let err = care(&a, &b, &q, &dmatrix![1.0], &settings()).unwrap_err();
    let RiccatiError::NotStabilisable { eigenvalue } = err else {
        panic!("{err:?}")
    };
    assert!((eigenvalue - Complex64::new(1.0, 0.0)).norm() < 1e-12);
    assert_eq!(
        RiccatiError::NotStabilisable {
            eigenvalue: Complex64::new(1.0, 0.0)
        }
        .to_string(),
        "(A, B) is not stabilisable: the mode at 1+0i is unstable and uncontrollable"
    );
    assert!(matches!(
        is_stabilisable(&a, &b, 1e-8),
        Err(RiccatiError::NotStabilisable { .. })
    ));
    // Discrete time: the mode at 1 is on the unit circle, hence not asymptotically stable.
    let ad = dmatrix![0.5, 0.1, 0.0; 0.0, 0.4, 0.0; 0.0, 0.0, 1.0];
    let err = dare(&ad, &b, &q, &dmatrix![1.0], &settings()).unwrap_err();
    assert!(
        matches!(err, RiccatiError::NotStabilisable { .. }),
        "{err:?}"
    );
    // Stable but uncontrollable modes are fine.
    let a2 = dmatrix![0.0, 1.0, 0.0; -2.0, -3.0, 0.0; 0.0, 0.0, -1.0];
    assert!(care(&a2, &b, &q, &dmatrix![1.0], &settings()).is_ok());
}

#[test]
fn unobservable_imaginary_axis_mode_has_no_stabilising_solution() {
    // An undamped oscillator with Q = 0: the Hamiltonian has eigenvalues +-i.
    let a = dmatrix![0.0, 1.0; -1.0, 0.0];
    let b = dmatrix![0.0; 1.0];
    let err = care(&a, &b, &DMatrix::zeros(2, 2), &dmatrix![1.0], &settings()).unwrap_err();
    assert!(
        matches!(
            err,
            RiccatiError::NoStabilisingSolution { .. } | RiccatiError::NoConvergence { .. }
        ),
        "{err:?}"
    );
    // Discrete analogue: a rotation (eigenvalues on the unit circle) with Q = 0; the limit
    // solution X = 0 leaves the closed loop on the unit circle.
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    let ad = dmatrix![c, s; -s, c];
    // Rounding decides whether the computed closed loop lands just inside the circle: either
    // the solver refuses, or it returns the limit flagged as ill-conditioned (error ~ 1).
    match dare(&ad, &b, &DMatrix::zeros(2, 2), &dmatrix![1.0], &settings()) {
        Err(RiccatiError::NoStabilisingSolution { .. } | RiccatiError::NoConvergence { .. }) => {}
        Ok(s) => {
            assert!(
                s.info.ill_conditioned && s.info.error_estimate > 0.1,
                "{:?}",
                s.info
            );
            assert!(
                s.closed_loop_eigenvalues
                    .iter()
                    .all(|l| l.norm() > 1.0 - 1e-6)
            );
        }
        Err(e) => panic!("{e:?}"),
    }
}

#[test]
fn weight_errors() {
    let (a, b) = cart_pole();
    let q = DMatrix::identity(4, 4);
    let err = care(&a, &b, &q, &dmatrix![-1.0], &settings()).unwrap_err();
    assert_eq!(
        err,
        RiccatiError::RNotPositiveDefinite {
            min_eigenvalue: -1.0
        }
    );
    assert_eq!(
        err.to_string(),
        "R is not positive definite (smallest eigenvalue -1e0)"
    );
    assert!(matches!(
        dare(&a, &b, &q, &dmatrix![0.0], &settings()),
        Err(RiccatiError::RNotPositiveDefinite { .. })
    ));
    // Indefinite 2x2 R on a two-input system.
    let b2 = DMatrix::from_fn(4, 2, |i, j| (i + j) as f64);
    let err = care(&a, &b2, &q, &dmatrix![1.0, 2.0; 2.0, 1.0], &settings()).unwrap_err();
    assert!(
        matches!(err, RiccatiError::RNotPositiveDefinite { min_eigenvalue } if (min_eigenvalue + 1.0).abs() < 1e-12)
    );
    let err = care(&a, &b2, &q, &dmatrix![1.0, 0.5; 0.0, 1.0], &settings()).unwrap_err();
    assert!(matches!(err, RiccatiError::RNotSymmetric { .. }), "{err:?}");

    let mut qa = q.clone();
    qa[(0, 1)] = 0.5;
    let err = care(&a, &b, &qa, &dmatrix![1.0], &settings()).unwrap_err();
    assert!(
        matches!(err, RiccatiError::QNotSymmetric { asymmetry } if (asymmetry - 0.5).abs() < 1e-15)
    );
    // Tiny asymmetry (rounding) is accepted and symmetrised away.
    qa[(0, 1)] = 1e-14;
    assert!(care(&a, &b, &qa, &dmatrix![1.0], &settings()).is_ok());

    let mut qn = q.clone();
    qn[(2, 2)] = -0.5;
    let err = care(&a, &b, &qn, &dmatrix![1.0], &settings()).unwrap_err();
    assert_eq!(
        err,
        RiccatiError::QNotPositiveSemidefinite {
            min_eigenvalue: -0.5
        }
    );
    assert_eq!(
        err.to_string(),
        "Q is not positive semidefinite (smallest eigenvalue -5e-1)"
    );
}

#[test]
fn shape_and_finiteness_errors() {
    let (a, b) = cart_pole();
    let q = DMatrix::identity(4, 4);
    let r = dmatrix![0.1];
    let s = settings();
    let shape = |res: Result<RiccatiSolution, RiccatiError>, needle: &str| match res {
        Err(RiccatiError::DimensionMismatch { what }) => {
            assert!(what.contains(needle), "{what:?} lacks {needle:?}")
        }
        other => panic!("{other:?}"),
    };
    shape(
        care(&a.columns(0, 3).into_owned(), &b, &q, &r, &s),
        "A must be square",
    );
    shape(
        care(&a, &b.rows(0, 3).into_owned(), &q, &r, &s),
        "B must have 4 rows",
    );
    shape(
        care(&a, &b, &DMatrix::identity(3, 3), &r, &s),
        "Q must be 4x4 (like A), got 3x3",
    );
    shape(
        care(&a, &b, &q, &DMatrix::identity(2, 2), &s),
        "R must be 1x1",
    );
    shape(
        dare(&a, &DMatrix::zeros(4, 0), &q, &DMatrix::zeros(0, 0), &s),
        "at least one column",
    );
    shape(
        care(
            &DMatrix::zeros(0, 0),
            &DMatrix::zeros(0, 1),
            &DMatrix::zeros(0, 0),
            &r,
            &s,
        ),
        "non-empty",
    );

    let mut an = a.clone();
    an[(1, 2)] = f64::NAN;
    assert_eq!(
        care(&an, &b, &q, &r, &s).unwrap_err(),
        RiccatiError::NonFinite { matrix: "A" }
    );
    let mut bn = b.clone();
    bn[(3, 0)] = f64::INFINITY;
    assert_eq!(
        dare(&a, &bn, &q, &r, &s).unwrap_err(),
        RiccatiError::NonFinite { matrix: "B" }
    );
    let mut qn = q.clone();
    qn[(0, 0)] = f64::NAN;
    let err = care(&a, &b, &qn, &r, &s).unwrap_err();
    assert_eq!(err.to_string(), "Q has a NaN or infinite entry");
    assert_eq!(
        care(&a, &b, &q, &dmatrix![f64::NAN], &s).unwrap_err(),
        RiccatiError::NonFinite { matrix: "R" }
    );

    // The Lyapunov solvers check their inputs too.
    assert!(matches!(
        lyapunov(&a, &DMatrix::identity(3, 3)),
        Err(RiccatiError::DimensionMismatch { .. })
    ));
    assert_eq!(
        lyapunov(&an, &q).unwrap_err(),
        RiccatiError::NonFinite { matrix: "A" }
    );
    assert!(matches!(
        stein(&a.columns(0, 2).into_owned(), &q),
        Err(RiccatiError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        is_stabilisable(&a, &bn, 1e-8),
        Err(RiccatiError::NonFinite { matrix: "B" })
    ));
}

#[test]
fn invalid_settings_are_rejected() {
    let (a, b) = cart_pole();
    let q = DMatrix::identity(4, 4);
    for bad in [
        RiccatiSettings {
            max_iterations: 0,
            ..settings()
        },
        RiccatiSettings {
            tolerance: f64::NAN,
            ..settings()
        },
        RiccatiSettings {
            tolerance: 1.5,
            ..settings()
        },
        RiccatiSettings {
            symmetry_tolerance: -1.0,
            ..settings()
        },
    ] {
        assert!(bad.validate().is_err());
        assert!(matches!(
            care(&a, &b, &q, &dmatrix![1.0], &bad),
            Err(RiccatiError::InvalidSettings { .. })
        ));
    }
    assert!(settings().validate().is_ok());
}

#[test]
fn iteration_limit_is_an_error_not_a_panic() {
    // Two sign iterations cannot converge on the cart-pole.
    let (a, b) = cart_pole();
    let tight = RiccatiSettings {
        max_iterations: 2,
        ..settings()
    };
    let err = care(&a, &b, &DMatrix::identity(4, 4), &dmatrix![0.1], &tight).unwrap_err();
    assert!(
        matches!(err, RiccatiError::NoConvergence { iterations: 2, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("did not converge in 2 iterations"));
}
