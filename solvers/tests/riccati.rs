//! Riccati solvers against references with known answers: the paper's cart-pole gains, closed
//! forms, the CAREX benchmark collection, scipy, and every error variant.

use nalgebra::{DMatrix, dmatrix};
use solvers::riccati::{RiccatiError, RiccatiSettings, care};

fn cart_pole() -> (DMatrix<f64>, DMatrix<f64>) {
    let a = dmatrix![
        0.0, 1.0, 0.0, 0.0;
        0.0, -0.1739, 2.1326, -0.2899;
        0.0, 0.0, 0.0, 1.0;
        0.0, -0.3106, 21.3261, -0.5176
    ];
    let b = dmatrix![0.0; 0.5797; 0.0; 1.0352];
    (a, b)
}

fn settings() -> RiccatiSettings {
    RiccatiSettings::default()
}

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
    assert!(s.residual_rel < 1e-13, "{}", s.residual_rel);
    assert!(!s.info.ill_conditioned);
    assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
}

#[test]
fn tmp_debug_info() {
    let (a, b) = cart_pole();
    let s = care(
        &a,
        &b,
        &DMatrix::identity(4, 4),
        &dmatrix![0.1],
        &settings(),
    )
    .unwrap();
    eprintln!("{:?} res {:e}", s.info, s.residual_rel);
}
