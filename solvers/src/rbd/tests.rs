//! Consistency of the algorithms with each other on random trees (the comparison with
//! Pinocchio lives in `codesign/tests/urdf_pinocchio.rs`).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

/// A random tree of `n` joints: mixed revolute/prismatic, random axes, placements, inertias
/// and friction (parents drawn among earlier bodies or the base).
pub(super) fn random_tree(n: usize, seed: u64, friction: bool) -> Model {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u = |a: f64, b: f64| a + (b - a) * rng.random::<f64>();
    let mut b = ModelBuilder::new().with_gravity(Vector3::new(0.3, -0.2, -9.81));
    let mut frames = vec![];
    for i in 0..n {
        let parent = if i == 0 || u(0.0, 1.0) < 0.25 {
            Frame::base()
        } else {
            frames[(u(0.0, i as f64) as usize).min(i - 1)]
        };
        let kind = if u(0.0, 1.0) < 0.25 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        };
        let placement = Se3::from_rpy_xyz(
            [u(-3.0, 3.0), u(-1.5, 1.5), u(-3.0, 3.0)],
            [u(-0.5, 0.5), u(-0.5, 0.5), u(-0.5, 0.5)],
        );
        let axis = Vector3::new(u(-1.0, 1.0), u(-1.0, 1.0), u(-1.0, 1.0));
        let fr = if friction {
            JointFriction {
                damping: u(0.0, 0.5),
                coulomb: u(0.0, 0.3),
            }
        } else {
            JointFriction::default()
        };
        let f = b
            .add_joint(&parent, format!("j{i}"), kind, placement, axis, fr)
            .unwrap();
        let a = Matrix3::from_fn(|_, _| u(-0.3, 0.3));
        let ic = a * a.transpose() + Matrix3::identity() * 0.01;
        let com = Vector3::new(u(-0.2, 0.2), u(-0.2, 0.2), u(-0.2, 0.2));
        b.add_inertia(&f, &RigidInertia::from_com(u(0.5, 3.0), com, ic))
            .unwrap();
        frames.push(f);
    }
    b.build().unwrap()
}

pub(super) fn random_state(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut r = |s: f64| {
        (0..n)
            .map(|_| s * (2.0 * rng.random::<f64>() - 1.0))
            .collect()
    };
    (r(2.0), r(1.5), r(3.0))
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

#[test]
fn crba_columns_are_rnea_of_unit_accelerations() {
    for (n, seed) in [(1, 1), (4, 2), (9, 3)] {
        let model = random_tree(n, seed, false);
        let (q, _, _) = random_state(n, seed + 10);
        let mut ws = Workspace::new(n);
        let mut m = DMatrix::zeros(n, n);
        crba(&model, &mut ws, &q, &mut m);
        let mut g = vec![0.0; n];
        gravity_torque(&model, &mut ws, &q, &mut g);
        let mut g2 = vec![0.0; n];
        rnea(&model, &mut ws, &q, &vec![0.0; n], &vec![0.0; n], &mut g2);
        assert!(g.iter().zip(&g2).all(|(a, b)| (a - b).abs() < 1e-12));
        let mut col = DMatrix::zeros(n, n);
        let mut tau = vec![0.0; n];
        for j in 0..n {
            let mut a = vec![0.0; n];
            a[j] = 1.0;
            rnea(&model, &mut ws, &q, &vec![0.0; n], &a, &mut tau);
            for i in 0..n {
                col[(i, j)] = tau[i] - g[i];
            }
        }
        assert!(rel(&m, &col) < 1e-13, "n = {n}: {}", rel(&m, &col));
        assert!(m.clone().cholesky().is_some());
    }
}

#[test]
fn aba_inverts_rnea() {
    for (n, seed) in [(1, 4), (6, 5), (12, 6)] {
        let model = random_tree(n, seed, false);
        let (q, v, tau) = random_state(n, seed + 20);
        let mut ws = Workspace::new(n);
        let mut qdd = vec![0.0; n];
        aba(&model, &mut ws, &q, &v, &tau, &mut qdd);
        let mut back = vec![0.0; n];
        rnea(&model, &mut ws, &q, &v, &qdd, &mut back);
        let err = back
            .iter()
            .zip(&tau)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-10, "n = {n}: {err}");
    }
}

#[test]
fn derivatives_match_central_differences() {
    let n = 7;
    let model = random_tree(n, 9, true);
    // Exercise the articulated-inertia transfer through a revolute parent (prismatic parents
    // never read the angular block of what their children pass up).
    let joints = model.joints();
    assert!(joints.iter().any(|j| {
        j.kind == JointKind::Revolute
            && j.parent
                .is_some_and(|p| joints[p].kind == JointKind::Revolute)
    }));
    let (q, v, tau) = random_state(n, 30);
    let d = aba_derivatives(&model, &q, &v, &tau).unwrap();
    let mut ws = Workspace::new(n);
    // qdd solves M qdd + b = tau + passive.
    let mut passive = vec![0.0; n];
    model.passive_torque(&v, &mut passive);
    let mut back = vec![0.0; n];
    rnea(&model, &mut ws, &q, &v, d.qdd.as_slice(), &mut back);
    for i in 0..n {
        assert!(
            (back[i] - tau[i] - passive[i]).abs() < 1e-10,
            "rnea(aba) at {i}"
        );
    }
    let fd = |q: &[f64], v: &[f64], t: &[f64], ws: &mut Workspace| {
        let mut out = vec![0.0; n];
        forward_dynamics(&model, ws, q, v, t, &mut out);
        DVector::from_vec(out)
    };
    assert!((&d.qdd - fd(&q, &v, &tau, &mut ws)).norm() < 1e-12);
    let h = 1e-6;
    let mut num_q = DMatrix::zeros(n, n);
    let mut num_v = DMatrix::zeros(n, n);
    let mut num_t = DMatrix::zeros(n, n);
    for j in 0..n {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[j] += h;
        qm[j] -= h;
        num_q.set_column(
            j,
            &((fd(&qp, &v, &tau, &mut ws) - fd(&qm, &v, &tau, &mut ws)) / (2.0 * h)),
        );
        let (mut vp, mut vm) = (v.clone(), v.clone());
        vp[j] += h;
        vm[j] -= h;
        num_v.set_column(
            j,
            &((fd(&q, &vp, &tau, &mut ws) - fd(&q, &vm, &tau, &mut ws)) / (2.0 * h)),
        );
        let (mut tp, mut tm) = (tau.clone(), tau.clone());
        tp[j] += h;
        tm[j] -= h;
        num_t.set_column(
            j,
            &((fd(&q, &v, &tp, &mut ws) - fd(&q, &v, &tm, &mut ws)) / (2.0 * h)),
        );
    }
    assert!(
        rel(&d.ddq_dq, &num_q) < 1e-7,
        "dq {}",
        rel(&d.ddq_dq, &num_q)
    );
    assert!(
        rel(&d.ddq_dv, &num_v) < 1e-7,
        "dv {}",
        rel(&d.ddq_dv, &num_v)
    );
    assert!(rel(&d.minv, &num_t) < 1e-7, "dtau {}", rel(&d.minv, &num_t));
    assert!(rel(&(&d.minv * &d.mass_matrix), &DMatrix::identity(n, n)) < 1e-12);
}

#[test]
fn damping_enters_the_velocity_jacobian_as_minus_minv_d() {
    let n = 5;
    let model = random_tree(n, 8, true).without_coulomb();
    // The same tree with the damping removed.
    let bare = {
        let mut b = ModelBuilder::new().with_gravity(model.gravity());
        let mut frames: Vec<Frame> = vec![];
        for (i, j) in model.joints().iter().enumerate() {
            let parent = j.parent.map_or(Frame::base(), |p| frames[p]);
            let f = b
                .add_joint(
                    &parent,
                    j.name.clone(),
                    j.kind,
                    j.placement,
                    j.axis,
                    JointFriction::default(),
                )
                .unwrap();
            b.add_inertia(&f, &model.inertias()[i]).unwrap();
            frames.push(f);
        }
        b.build().unwrap()
    };
    let (q, _, tau) = random_state(n, 31);
    let v = vec![0.0; n];
    let d = aba_derivatives(&model, &q, &v, &tau).unwrap();
    let d0 = aba_derivatives(&bare, &q, &v, &tau).unwrap();
    let dmat = DMatrix::from_diagonal(&DVector::from_iterator(
        n,
        model.joints().iter().map(|j| j.friction.damping),
    ));
    let expect = &d0.ddq_dv - &d0.minv * dmat;
    assert!(rel(&d.ddq_dv, &expect) < 1e-12);
    assert!(rel(&d.ddq_dq, &d0.ddq_dq) < 1e-12);
}

#[test]
fn power_balance_along_the_flow() {
    // d/dt (T + V) = v . tau for frictionless dynamics: central difference along (v, qdd).
    let n = 8;
    let model = random_tree(n, 9, false);
    let (q, v, tau) = random_state(n, 40);
    let mut ws = Workspace::new(n);
    let mut qdd = vec![0.0; n];
    aba(&model, &mut ws, &q, &v, &tau, &mut qdd);
    let h = 1e-5;
    let energy = |s: f64, ws: &mut Workspace| {
        let qs: Vec<f64> = q.iter().zip(&v).map(|(q, v)| q + s * v).collect();
        let vs: Vec<f64> = v.iter().zip(&qdd).map(|(v, a)| v + s * a).collect();
        kinetic_energy(&model, ws, &qs, &vs) + potential_energy(&model, ws, &qs)
    };
    let de = (energy(h, &mut ws) - energy(-h, &mut ws)) / (2.0 * h);
    let power: f64 = v.iter().zip(&tau).map(|(a, b)| a * b).sum();
    assert!(
        (de - power).abs() < 1e-6 * power.abs().max(1.0),
        "{de} vs {power}"
    );
    let mut m = DMatrix::zeros(n, n);
    crba(&model, &mut ws, &q, &mut m);
    let vv = DVector::from_vec(v.clone());
    let t = 0.5 * (vv.transpose() * &m * &vv)[0];
    assert!((t - kinetic_energy(&model, &mut ws, &q, &v)).abs() < 1e-12 * t.max(1.0));
}

#[test]
fn fixed_joints_merge_into_the_parent() {
    // Two bodies joined by a fixed joint behave as one body with the summed inertia.
    let ic = Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.01));
    let i1 = RigidInertia::from_com(1.0, Vector3::new(0.1, 0.0, 0.2), ic);
    let i2 = RigidInertia::from_com(0.5, Vector3::new(0.0, 0.05, 0.0), ic * 2.0);
    let off = Se3::from_rpy_xyz([0.3, 0.1, -0.2], [0.0, 0.0, 0.4]);
    let joint = Se3::from_rpy_xyz([0.0, 0.5, 0.0], [0.1, 0.0, 0.0]);
    let build = |merged: bool| {
        let mut b = ModelBuilder::new();
        let f = b
            .add_joint(
                &Frame::base(),
                "a",
                JointKind::Revolute,
                joint,
                Vector3::y(),
                JointFriction::default(),
            )
            .unwrap();
        b.add_inertia(&f, &i1).unwrap();
        if merged {
            b.add_inertia(&f, &off.act_inertia(&i2)).unwrap();
        } else {
            b.add_inertia(&f.fixed(&off), &i2).unwrap();
        }
        let tip = f.fixed(&off);
        let g = b
            .add_joint(
                &tip,
                "b",
                JointKind::Prismatic,
                Se3::identity(),
                Vector3::x(),
                JointFriction::default(),
            )
            .unwrap();
        b.add_inertia(&g, &i1).unwrap();
        b.build().unwrap()
    };
    let (a, b) = (build(false), build(true));
    let mut ws = Workspace::new(2);
    let (mut ma, mut mb) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
    crba(&a, &mut ws, &[0.4, 0.1], &mut ma);
    crba(&b, &mut ws, &[0.4, 0.1], &mut mb);
    assert!(rel(&ma, &mb) < 1e-14);
    assert_eq!(a.nv(), 2);
}

#[test]
fn builder_rejects_bad_input() {
    let mut b = ModelBuilder::new();
    let e = b
        .add_joint(
            &Frame::base(),
            "z",
            JointKind::Revolute,
            Se3::identity(),
            Vector3::zeros(),
            JointFriction::default(),
        )
        .unwrap_err();
    assert_eq!(e, RbdError::ZeroAxis { joint: "z".into() });
    let e = b
        .add_joint(
            &Frame::base(),
            "d",
            JointKind::Revolute,
            Se3::identity(),
            Vector3::z(),
            JointFriction {
                damping: -1.0,
                coulomb: 0.0,
            },
        )
        .unwrap_err();
    assert!(matches!(e, RbdError::InvalidParameter { .. }));
    let bad = RigidInertia::from_com(-1.0, Vector3::zeros(), Matrix3::identity());
    assert!(b.add_inertia(&Frame::base(), &bad).is_err());
    // A massless body makes M singular: an error, not a NaN.
    let f = b
        .add_joint(
            &Frame::base(),
            "m",
            JointKind::Revolute,
            Se3::identity(),
            Vector3::z(),
            JointFriction::default(),
        )
        .unwrap();
    let _ = f;
    let model = b.build().unwrap();
    assert_eq!(
        aba_derivatives(&model, &[0.0], &[0.0], &[0.0]).unwrap_err(),
        RbdError::MassMatrixNotPositiveDefinite
    );
    assert!(matches!(
        aba_derivatives(&model, &[0.0, 1.0], &[0.0], &[0.0]),
        Err(RbdError::DimensionMismatch { what: "q", .. })
    ));
}

#[test]
fn one_workspace_serves_models_of_any_size() {
    let small = random_tree(2, 11, false);
    let big = random_tree(10, 12, false);
    let mut ws = Workspace::default();
    let mut qdd = vec![0.0; 10];
    aba(&big, &mut ws, &[0.1; 10], &[0.0; 10], &[0.0; 10], &mut qdd);
    let cap = ws.capacity();
    aba(
        &small,
        &mut ws,
        &[0.1; 2],
        &[0.0; 2],
        &[0.0; 2],
        &mut qdd[..2],
    );
    assert_eq!(ws.capacity(), cap);
    let mut fresh = Workspace::new(2);
    let mut qdd2 = vec![0.0; 2];
    aba(
        &small, &mut fresh, &[0.1; 2], &[0.0; 2], &[0.0; 2], &mut qdd2,
    );
    assert!((qdd[0] - qdd2[0]).abs() < 1e-15 && (qdd[1] - qdd2[1]).abs() < 1e-15);
}
