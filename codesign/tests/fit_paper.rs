//! The paper's simulated portrait (section IV, Table 4): theta and thetadot of the LQR closed
//! loop `x' = (A - B K) x`, `x0 = (0, 0, 0.2, 0)`, `[0, 4]` s every 2 ms, computed here with
//! nalgebra's matrix exponential (independent of `solvers::ode`).

use codesign::fit::{Family, FitSettings, Portrait, classify};
use nalgebra::Vector4;

/// `(t, theta, thetadot)` of the closed loop, with `k` subtracted from `A[3][2]` (the
/// theta-row spring of DESIGN.md).
fn paper_portrait(k: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    use solvers::test_models::paper;
    let mut a = paper::a4();
    a[(3, 2)] -= k;
    let b = paper::b4();
    let gain = paper::k4();
    let acl = a - b * gain.transpose();
    let step = (acl * 0.002).exp();
    let mut x = Vector4::new(0.0, 0.0, 0.2, 0.0);
    let (mut t, mut q, mut qd) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..=2000 {
        if i % 250 == 0 {
            // Re-anchor with the exact exponential to avoid drift of the repeated product.
            x = (acl * (i as f64 * 0.002)).exp() * Vector4::new(0.0, 0.0, 0.2, 0.0);
        }
        t.push(i as f64 * 0.002);
        q.push(x[2]);
        qd.push(x[3]);
        x = step * x;
    }
    (t, q, qd)
}

fn check_table4_ordering(k: f64) -> [f64; 6] {
    let (t, q, qd) = paper_portrait(k);
    let c = classify(&Portrait::new(&t, &q, &qd), &FitSettings::default()).unwrap();
    let cost = |f| c.cost(f);
    assert_eq!(c.best, Family::Spiral, "k = {k}: {:?}", c.to_json());
    assert_eq!(c.paper_argmin, Family::Spiral);
    assert!(c.stable);
    // Table 4's ordering: spiral < improper < node < star < centre.
    let order = [
        Family::Spiral,
        Family::Improper,
        Family::Node,
        Family::Star,
        Family::Centre,
    ];
    for w in order.windows(2) {
        assert!(
            cost(w[0]) < cost(w[1]),
            "k = {k}: C({}) = {} !< C({}) = {}",
            w[0],
            cost(w[0]),
            w[1],
            cost(w[1])
        );
    }
    for f in &c.fits {
        assert!(f.converged, "k = {k}: {} did not converge", f.family);
    }
    Family::ALL.map(cost)
}

/// Reference costs from an independent scipy `least_squares` fit of the full (non-projected)
/// templates with the same trapezoid weights (bounds w >= 0.05, gap >= 0.25 = 1/T).
const SCIPY_K0: [(Family, f64); 5] = [
    (Family::Spiral, 0.006172040229123659),
    (Family::Centre, 0.09616504471781909),
    (Family::Star, 0.0426354054292204),
    (Family::Improper, 0.012072033198661774),
    (Family::Node, 0.01207516477300601),
];
const SCIPY_K9: [(Family, f64); 5] = [
    (Family::Spiral, 0.0019930570196633407),
    (Family::Centre, 0.09672528662044742),
    (Family::Star, 0.028811241875667897),
    (Family::Improper, 0.003567433238769551),
    (Family::Node, 0.0035687551533662857),
];

#[test]
fn original_system_is_a_spiral_with_table4_ordering() {
    let c = check_table4_ordering(0.0);
    for (f, v) in SCIPY_K0 {
        let ours = c[Family::ALL.iter().position(|x| *x == f).unwrap()];
        assert!(ours <= v * (1.0 + 1e-6), "{f}: ours {ours} vs scipy {v}");
        assert!(ours >= v * (1.0 - 1e-3), "{f}: ours {ours} vs scipy {v}");
    }
}

#[test]
fn spring_k9_is_a_spiral_with_table4_ordering() {
    let c = check_table4_ordering(9.0);
    for (f, v) in SCIPY_K9 {
        let ours = c[Family::ALL.iter().position(|x| *x == f).unwrap()];
        assert!(ours <= v * (1.0 + 1e-6), "{f}: ours {ours} vs scipy {v}");
        assert!(ours >= v * (1.0 - 1e-3), "{f}: ours {ours} vs scipy {v}");
    }
}

#[test]
fn the_spring_lowers_the_spiral_cost_as_in_table4() {
    let c0 = check_table4_ordering(0.0);
    let c9 = check_table4_ordering(9.0);
    // Table 4: the spiral fits better after the adaptation (1.73 -> 0.07).
    assert!(c9[0] < c0[0]);
}
