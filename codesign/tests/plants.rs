//! Plants against references: the cart-pole's analytic linearisation against finite differences
//! and against its `mechanical` form, the paper's A and B, energy conservation of the
//! frictionless uncontrolled cart-pole, and a force at a DoF entering through M^-1.

#![allow(clippy::needless_range_loop)] // matrix indexing reads clearer in tests

use codesign::plant::{CartPole, CartPoleParams, Mechanical, Plant, linearise_fd};
use nalgebra::DMatrix;
use solvers::ode::{Dopri5, Dopri5Settings, FnSystem, NoEvents};

fn paper_params() -> CartPoleParams {
    // the parameters the printed A, B imply (DESIGN.md): M + m = 2.1, I = 0.0294
    CartPoleParams {
        cart_mass: 1.6,
        pole_mass: 0.5,
        length: 0.42,
        inertia: 0.0294,
        cart_friction: 0.3,
        ..Default::default()
    }
}

#[test]
fn cart_pole_linearisation_matches_finite_differences_and_the_paper() {
    let p = Plant::CartPole(CartPole::new(paper_params()).unwrap());
    let x0 = [0.0; 4];
    let an = p.linearise(&x0, &[0.0]);
    let fd = linearise_fd(&p, &x0, &[0.0]);
    assert!((&an.a - &fd.a).amax() < 1e-6, "{}\n{}", an.a, fd.a);
    assert!((&an.b - &fd.b).amax() < 1e-6);
    assert!((&an.e - &fd.e).amax() < 1e-6);
    // the paper's A and B, except its -0.5 thetadot cart-row force (columns 4)
    let a_paper = solvers::test_models::paper::a();
    for (i, j) in [(1, 1), (1, 2), (3, 1), (3, 2)] {
        let rel = (an.a[(i, j)] - a_paper[(i, j)]).abs() / a_paper[(i, j)].abs();
        assert!(
            rel < 2e-3,
            "A[{i}][{j}] = {} vs {}",
            an.a[(i, j)],
            a_paper[(i, j)]
        );
    }
    assert!(
        (an.b[(1, 0)] - 0.5797).abs() < 1e-3 && (an.b[(3, 0)] - 1.0352).abs() < 1e-3,
        "{}",
        an.b
    );
    // a pivot torque enters through M^-1: (0, 1.0352, 0, 10.352) per DESIGN.md
    assert!(
        (an.e[(1, 1)] - 1.0352).abs() < 2e-3 && (an.e[(3, 1)] - 10.352).abs() < 2e-2,
        "{}",
        an.e
    );
    // hanging equilibrium: analytic there too, matching finite differences
    let xh = [0.0, 0.0, std::f64::consts::PI, 0.0];
    let ah = p.linearise(&xh, &[0.0]);
    let fh = linearise_fd(&p, &xh, &[0.0]);
    assert!((&ah.a - &fh.a).amax() < 1e-6);
}

#[test]
fn cart_pole_linearisation_matches_its_mechanical_form() {
    let c = paper_params();
    let ml = c.pole_mass * c.length;
    let j = c.inertia + c.pole_mass * c.length * c.length;
    let mt = c.cart_mass + c.pole_mass;
    // M = [[M + m, -m l], [-m l, J]], D = diag(Bx, Btheta), K = [[0, 0], [0, -m g l]]
    let mech = Mechanical::new(
        DMatrix::from_row_slice(2, 2, &[mt, -ml, -ml, j]),
        DMatrix::from_row_slice(2, 2, &[c.cart_friction, 0.0, 0.0, c.pivot_friction]),
        DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -ml * c.gravity]),
        DMatrix::from_column_slice(2, 1, &[1.0, 0.0]),
        Some(vec!["cart".into(), "pendulum".into()]),
        vec![false, true],
    )
    .unwrap();
    let lm = Plant::Mechanical(mech).linearise(&[0.0; 4], &[0.0]);
    let lc = Plant::CartPole(CartPole::new(c).unwrap()).linearise(&[0.0; 4], &[0.0]);
    // mechanical states (x, theta, xd, thetad) -> cart-pole states (x, xd, theta, thetad)
    let perm = [0usize, 2, 1, 3];
    for i in 0..4 {
        for k in 0..4 {
            assert!(
                (lm.a[(perm[i], perm[k])] - lc.a[(i, k)]).abs() < 1e-12,
                "A[{i}][{k}]"
            );
        }
        assert!((lm.b[(perm[i], 0)] - lc.b[(i, 0)]).abs() < 1e-12);
        for d in 0..2 {
            assert!((lm.e[(perm[i], d)] - lc.e[(i, d)]).abs() < 1e-12);
        }
    }
}

#[test]
fn frictionless_uncontrolled_cart_pole_conserves_energy() {
    let c = CartPoleParams {
        cart_friction: 0.0,
        pivot_friction: 0.0,
        ..paper_params()
    };
    let cp = CartPole::new(c).unwrap();
    let sys = FnSystem::new(4, |_t: f64, x: &[f64], dx: &mut [f64]| {
        cp.rhs(x, &[0.0], &[], dx)
    });
    let x0 = [0.0, 0.3, 2.5, -1.0];
    let t: Vec<f64> = (0..=2000).map(|i| i as f64 * 0.005).collect();
    let mut out = vec![0.0; t.len() * 4];
    let mut ode = Dopri5::new(
        4,
        Dopri5Settings {
            rtol: 1e-10,
            atol: 1e-12,
            ..Default::default()
        },
    )
    .unwrap();
    let r = ode
        .integrate(&sys, 0.0, &x0, &t, &mut out, &NoEvents, &[])
        .unwrap();
    assert_eq!(r.n_out, t.len());
    let e0 = cp.energy(&x0);
    let drift = out
        .chunks_exact(4)
        .map(|x| (cp.energy(x) - e0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-7 * e0.abs().max(1.0), "energy drift {drift}");
}

#[test]
fn rhs_and_linearisation_agree_in_sign_for_a_small_state() {
    // the nonlinear rhs near the equilibrium must be the linearisation to first order
    let p = Plant::CartPole(CartPole::new(paper_params()).unwrap());
    let lin = p.linearise(&[0.0; 4], &[0.0]);
    let x = [0.01, -0.02, 0.003, 0.004];
    let u = [0.5];
    let tau = [0.1, -0.05];
    let mut dx = [0.0; 4];
    p.rhs(&x, &u, &tau, &mut dx);
    for i in 0..4 {
        let mut l = lin.b[(i, 0)] * u[0];
        for k in 0..4 {
            l += lin.a[(i, k)] * x[k];
        }
        for d in 0..2 {
            l += lin.e[(i, d)] * tau[d];
        }
        assert!(
            (dx[i] - l).abs() < 1e-3 * (1.0 + l.abs()),
            "row {i}: {} vs {l}",
            dx[i]
        );
    }
}
