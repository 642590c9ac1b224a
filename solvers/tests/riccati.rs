//! Riccati solvers against references with known answers: the paper's cart-pole gains, closed
//! forms, the CAREX benchmark collection (rebuilt in `data/riccati_carex.rs`), scipy's
//! solvers, and every error variant.

use nalgebra::{DMatrix, dmatrix};
use num_complex::Complex64;
use solvers::riccati::{
    RiccatiError, RiccatiSettings, RiccatiSolution, care, dare, is_stabilisable, lyapunov, stein,
};

fn settings() -> RiccatiSettings {
    RiccatiSettings::default()
}

fn cart_pole() -> (DMatrix<f64>, DMatrix<f64>) {
    (
        solvers::test_models::paper::a(),
        solvers::test_models::paper::b(),
    )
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
        (-2.0, 1.0, 0.0, 1.0),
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

#[path = "data/riccati_carex.rs"]
mod carex_collection;
use carex_collection::{Carex, carex};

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

#[path = "data/riccati_lcg.rs"]
mod riccati_lcg;
use riccati_lcg::lcg_system;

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

// ---------------------------------------------------------------- repeated eigenvalues

/// `0.2 I + a structured low-rank part`: many equal eigenvalues. nalgebra 0.34's
/// `Schur::try_new` gives up on this for n >= 40, and on the closed loop `A - B K` of the CARE
/// below already for n = 30 (so `care` used to fail with `DecompositionFailed`); the solvers
/// now use their own Francis QR (`riccati/schur.rs`).
fn structured(n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| {
        let v = ((i * 29 + j * 11) % 19) as f64 / 19.0 - 0.5;
        0.9 * v / (n as f64).sqrt() + if i == j { 0.2 } else { 0.0 }
    })
}

#[test]
fn care_with_repeated_closed_loop_eigenvalues() {
    let n = 30;
    let a = structured(n);
    let eye = DMatrix::identity(n, n);
    let s = care(&a, &eye, &eye, &eye, &settings()).unwrap();
    assert_symmetric_stabilising(&s);
    let res = care_residual(&a, &eye, &eye, &eye, &s.x);
    assert!(res <= 1e-10, "independent residual {res:e}");
    assert!(s.residual_rel <= 1e-10, "residual {:e}", s.residual_rel);
    assert!(!s.info.ill_conditioned);
}

#[test]
fn dare_with_repeated_closed_loop_eigenvalues() {
    let n = 30;
    let a = structured(n) * 0.5;
    let eye = DMatrix::identity(n, n);
    let s = dare(&a, &eye, &eye, &eye, &settings()).unwrap();
    assert!(s.closed_loop_eigenvalues.iter().all(|l| l.norm() < 1.0));
    assert!(s.residual_rel <= 1e-10, "residual {:e}", s.residual_rel);
}

#[test]
fn lyapunov_and_stein_with_repeated_eigenvalues() {
    let n = 40;
    let eye = DMatrix::identity(n, n);
    let a = structured(n) - &eye;
    let x = lyapunov(&a, &eye).unwrap();
    let res = (a.transpose() * &x + &x * &a + &eye).norm() / (2.0 * (&x * &a).norm() + eye.norm());
    assert!(res <= 1e-10, "Lyapunov residual {res:e}");
    assert!((&x - x.transpose()).amax() <= 1e-14 * x.amax());
    let a = structured(n);
    let x = stein(&a, &eye).unwrap();
    let res = (a.transpose() * &x * &a - &x + &eye).norm()
        / ((a.transpose() * &x * &a).norm() + x.norm() + eye.norm());
    assert!(res <= 1e-10, "Stein residual {res:e}");
}
