//! The control laws along a task, through problem files: the nominal inverse dynamics against
//! each plant's own forward dynamics (the torque it returns gives back the acceleration asked
//! for), the feed-forwards (exact where every joint is actuated; the least-squares input of a
//! state-space plant), computed torque's linear-equivalent gain against finite differences of
//! the law itself, PD gains as state feedback, and the PID's clamping anti-windup.

use std::path::PathBuf;

use codesign::control::{ControlLaw, Feedforward};
use codesign::problem::{Problem, Source};
use codesign::task::ReferencePoint;

fn load(text: &str) -> Problem {
    let src = Source {
        name: "laws.toml",
        text,
    };
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/urdf");
    Problem::from_source(&src, "laws", Some(&dir)).unwrap_or_else(|e| panic!("{e}"))
}

const PENDULUM: &str = "[plant]\nkind = \"urdf\"\nfile = \"pendulum.urdf\"\n";
const CART_POLE: &str = "[plant]\nkind = \"cart_pole\"\ncart_coulomb = 0.2\npivot_coulomb = 0.01\npivot_friction = 0.002\nforce_per_input = 2.5\nequilibrium = [0.0, 0.0, 3.141592653589793, 0.0]\n";
const MECHANICAL: &str = "[plant]\nkind = \"mechanical\"\ndofs = [\"a\", \"b\"]\nmass = [[2.0, 0.3], [0.3, 1.0]]\nstiffness = [[30.0, -10.0], [-10.0, 10.0]]\ndamping = [0.5, 0.2]\ninput = [[2.0, 0.0], [0.0, -1.5]]\n";

/// A PD controller (kp 30, kd 4 unless `extra` gives gains).
fn pd(plant: &str, extra: &str) -> Problem {
    let gains = if extra.contains("kp =") {
        ""
    } else {
        "kp = 30.0\nkd = 4.0\n"
    };
    load(&format!(
        "{plant}\n[controller]\nkind = \"pd\"\n{gains}{extra}\n"
    ))
}

/// A state off the reference with velocities, and a reference point with accelerations.
fn states(nx: usize, seed: f64) -> (Vec<f64>, ReferencePoint) {
    let x: Vec<f64> = (0..nx)
        .map(|i| 0.3 * (seed + 1.7 * i as f64).sin())
        .collect();
    let r = ReferencePoint {
        x: (0..nx)
            .map(|i| 0.2 * (seed + 0.9 * i as f64).cos())
            .collect(),
        xdot: (0..nx)
            .map(|i| 0.7 * (seed - 1.3 * i as f64).sin())
            .collect(),
    };
    (x, r)
}

#[test]
fn inverse_dynamics_inverts_each_plants_forward_dynamics() {
    for plant in [PENDULUM, CART_POLE, MECHANICAL] {
        let p = pd(plant, "");
        let d = p.controller.law().dynamics().unwrap();
        let nx = p.plant.nx();
        let n = d.nv();
        let mut ws = solvers::rbd::Workspace::new(n);
        for seed in [0.1, 1.3, 2.9] {
            let (x, _) = states(nx, seed);
            let (q, qd): (Vec<f64>, Vec<f64>) = (0..n)
                .map(|i| (x[d.dof_states(i).0], x[d.dof_states(i).1]))
                .unzip();
            let qdd: Vec<f64> = (0..n)
                .map(|i| 1.5 * (seed * i as f64 + 0.4).cos())
                .collect();
            let mut tau = vec![0.0; n];
            d.inverse_dynamics(&q, &qd, &qdd, &mut ws, &mut tau);
            let mut dx = vec![0.0; nx];
            p.plant.rhs(&x, &vec![0.0; p.plant.nu()], &tau, &mut dx);
            for (i, &want) in qdd.iter().enumerate() {
                let (pi, vi) = d.dof_states(i);
                assert!((dx[pi] - x[vi]).abs() < 1e-15);
                assert!(
                    (dx[vi] - want).abs() < 1e-12 * want.abs().max(1.0),
                    "{}: DoF {i}: {} vs {want}",
                    p.plant.kind(),
                    dx[vi]
                );
            }
        }
    }
}

#[test]
fn inverse_dynamics_feedforward_makes_the_reference_a_trajectory_where_every_joint_is_actuated() {
    for plant in [PENDULUM, MECHANICAL] {
        let p = pd(plant, "feedforward = \"inverse_dynamics\"");
        let d = p.controller.law().dynamics().unwrap();
        let nx = p.plant.nx();
        let mut s = p.controller.scratch();
        let (_, r) = states(nx, 0.8);
        let mut u = vec![0.0; p.plant.nu()];
        d.feedforward(Feedforward::InverseDynamics, &r, &mut s, &mut u);
        let mut dx = vec![0.0; nx];
        p.plant.rhs(&r.x, &u, &vec![0.0; d.nv()], &mut dx);
        for i in 0..d.nv() {
            let v = d.dof_states(i).1;
            assert!((dx[v] - r.xdot[v]).abs() < 1e-12, "{}", p.plant.kind());
        }
        // gravity holds the reference pose: at rest it is the inverse-dynamics feed-forward
        let rest = ReferencePoint {
            x: r.x
                .iter()
                .enumerate()
                .map(|(i, &v)| if i >= d.nv() { 0.0 } else { v })
                .collect(),
            xdot: vec![0.0; nx],
        };
        let (mut g, mut id) = (vec![0.0; u.len()], vec![0.0; u.len()]);
        d.feedforward(Feedforward::Gravity, &r, &mut s, &mut g);
        d.feedforward(Feedforward::InverseDynamics, &rest, &mut s, &mut id);
        for (a, b) in g.iter().zip(&id) {
            assert!((a - b).abs() < 1e-12);
        }
        d.feedforward(Feedforward::None, &r, &mut s, &mut g);
        assert!(g.iter().all(|&v| v == 0.0));
    }
    // the pendulum's closed form: tau = I qdd + m g l sin q + b qd, I = 0.26, m g l = 4.905
    let p = pd(PENDULUM, "feedforward = \"inverse_dynamics\"");
    let d = p.controller.law().dynamics().unwrap();
    let r = ReferencePoint {
        x: vec![0.4, -1.1],
        xdot: vec![-1.1, 2.3],
    };
    let mut u = vec![0.0];
    d.feedforward(
        Feedforward::InverseDynamics,
        &r,
        &mut p.controller.scratch(),
        &mut u,
    );
    let want = 0.26 * 2.3 + 1.0 * 9.81 * 0.5 * 0.4f64.sin() + 0.1 * -1.1;
    assert!((u[0] - want).abs() < 1e-12, "{} vs {want}", u[0]);
}

#[test]
fn a_state_space_feedforward_is_the_least_squares_input() {
    let text = "[plant]\nkind = \"state_space\"\na = [[0.0, 1.0], [-2.0, -0.3]]\nb = [[0.0], [1.0]]\nstates = [\"p\", \"v\"]\ndofs = { d = [\"p\", \"v\"] }\n\n[controller]\nkind = \"gains\"\nk = [1.0, 1.0]\nfeedforward = \"inverse_dynamics\"\n\n[task]\nreference = { d = \"sin(t)\" }\n";
    let p = load(text);
    let task = p.task.as_ref().unwrap();
    let mut r = ReferencePoint::at_rest(&p.x_eq);
    let mut s = p.controller.scratch();
    let (mut u, mut dz) = (vec![0.0], vec![]);
    for t in [0.0, 0.7, 2.2] {
        task.point_at(t, &mut r);
        // a consistent reference (v = p'): u = p'' + 0.3 v + 2 p exactly
        let x = r.x.clone();
        p.controller.track(&x, &r, &[], &mut s, &mut u, &mut dz);
        let want = -t.sin() + 0.3 * t.cos() + 2.0 * t.sin();
        assert!((u[0] - want).abs() < 1e-13, "{t}: {} vs {want}", u[0]);
    }
    // gravity: the input that holds p still, 2 p
    let d = p.controller.law().dynamics().unwrap();
    task.point_at(0.7, &mut r);
    d.feedforward(Feedforward::Gravity, &r, &mut s, &mut u);
    assert!((u[0] - 2.0 * 0.7f64.sin()).abs() < 1e-13);
    // an inconsistent reference (v held at 0 while p moves): the residual of
    // xdot - A x - B u is orthogonal to B
    let text = text.replace(
        "reference = { d = \"sin(t)\" }",
        "reference = { p = \"sin(t)\" }",
    );
    let p = load(&text);
    p.task.as_ref().unwrap().point_at(0.7, &mut r);
    let d = p.controller.law().dynamics().unwrap();
    d.feedforward(Feedforward::InverseDynamics, &r, &mut s, &mut u);
    let res = [
        r.xdot[0] - r.x[1],
        r.xdot[1] - (-2.0 * r.x[0] - 0.3 * r.x[1]) - u[0],
    ];
    assert!(res[1].abs() < 1e-14 && res[0].abs() > 0.1, "{res:?}");
}

#[test]
fn computed_torque_gain_is_the_laws_linearisation() {
    let acrobot = "[plant]\nkind = \"urdf\"\nfile = \"../../../problems/robots/double_pendulum/double_pendulum.urdf\"\nactuated = [\"joint2\"]\n";
    // without Coulomb friction: the gain, as the plant's linearisation, leaves its slope at rest
    // (1 / smoothing) out
    let hanging = "[plant]\nkind = \"cart_pole\"\npivot_friction = 0.002\nforce_per_input = 2.5\nequilibrium = [0.0, 0.0, 3.141592653589793, 0.0]\n";
    let upright = hanging.replace(", 3.141592653589793,", ", 0.0,");
    for plant in [PENDULUM, hanging, &upright, MECHANICAL, acrobot] {
        let p = load(&format!(
            "{plant}\n[controller]\nkind = \"computed_torque\"\nkp = 25.0\nkd = 7.0\n"
        ));
        assert!(matches!(p.controller.law(), ControlLaw::ComputedTorque(_)));
        let nx = p.plant.nx();
        let r = ReferencePoint::at_rest(&p.x_eq);
        let mut s = p.controller.scratch();
        let m = p.plant.nu();
        let h = 1e-6;
        let (mut up, mut um, mut dz) = (vec![0.0; m], vec![0.0; m], vec![]);
        let k = &p.controller.k;
        for j in 0..nx {
            let mut x = p.x_eq.clone();
            x[j] += h;
            p.controller.track(&x, &r, &[], &mut s, &mut up, &mut dz);
            x[j] -= 2.0 * h;
            p.controller.track(&x, &r, &[], &mut s, &mut um, &mut dz);
            for i in 0..m {
                let fd = -(up[i] - um[i]) / (2.0 * h);
                assert!(
                    (fd - k[(i, j)]).abs() < 1e-6 * k[(i, j)].abs().max(1.0),
                    "{}: K[{i}, {j}] = {} vs {fd}",
                    p.plant.kind(),
                    k[(i, j)]
                );
            }
        }
        // at the operating point it holds the plant there
        p.controller
            .track(&p.x_eq.clone(), &r, &[], &mut s, &mut up, &mut dz);
        for (a, b) in up.iter().zip(&p.controller.u_ref) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}

#[test]
fn pd_is_state_feedback_on_the_joints_it_drives() {
    let p = pd(CART_POLE, "kp = 12.0\nkd = 3.0");
    let k = &p.controller.k;
    assert_eq!(k.shape(), (1, 4));
    assert_eq!(
        (k[(0, 0)], k[(0, 1)], k[(0, 2)], k[(0, 3)]),
        (12.0, 3.0, 0.0, 0.0)
    );
    let p = pd(MECHANICAL, "kp = [5.0, 6.0]\nkd = [0.5, 0.6]");
    let k = &p.controller.k;
    assert_eq!(
        (k[(0, 0)], k[(0, 2)], k[(1, 1)], k[(1, 3)]),
        (5.0, 0.5, 6.0, 0.6)
    );
    assert_eq!(k[(0, 1)] + k[(1, 0)], 0.0);
    // u = u_ff + kp e + kd edot at zero feed-forward
    let p = pd(PENDULUM, "feedforward = \"none\"");
    let r = ReferencePoint {
        x: vec![0.5, 0.2],
        xdot: vec![0.2, 0.0],
    };
    let (mut u, mut dz) = (vec![0.0], vec![]);
    p.controller.track(
        &[0.1, -0.3],
        &r,
        &[],
        &mut p.controller.scratch(),
        &mut u,
        &mut dz,
    );
    assert!((u[0] - (30.0 * 0.4 + 4.0 * 0.5)).abs() < 1e-13);
    assert_eq!(p.controller.u_ref, vec![0.0]);
}

#[test]
fn pid_integral_is_clamped_while_saturated_and_winding() {
    let p = pd(
        PENDULUM,
        "feedforward = \"none\"\nki = 50.0\nsaturation = 5.0",
    );
    assert_eq!(p.controller.law().integrators(), 1);
    let mut s = p.controller.scratch();
    let (mut u, mut dz) = (vec![0.0], vec![0.0]);
    let r = ReferencePoint::at_rest(&[0.0, 0.0]);
    // small error: not saturated, dz = e, u = kp e + ki z
    p.controller
        .track(&[-0.01, 0.0], &r, &[0.02], &mut s, &mut u, &mut dz);
    assert!((u[0] - (30.0 * 0.01 + 50.0 * 0.02)).abs() < 1e-13 && (dz[0] - 0.01).abs() < 1e-15);
    // large error in the integral's direction: saturated, the integral stops
    p.controller
        .track(&[-0.5, 0.0], &r, &[0.1], &mut s, &mut u, &mut dz);
    assert_eq!((u[0], dz[0]), (5.0, 0.0));
    // saturated by the integral while the error has turned: it unwinds
    p.controller
        .track(&[0.05, 0.0], &r, &[0.2], &mut s, &mut u, &mut dz);
    assert_eq!(u[0], 5.0);
    assert!((dz[0] + 0.05).abs() < 1e-15);
}

#[test]
fn a_run_refuses_what_it_cannot_simulate_yet_with_a_typed_error() {
    use codesign::api::{self, Error, ProblemInput, RunOptions, Silent};
    use codesign::problem::Unsimulated;
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/urdf");
    let cases = [(
        "[controller]\nkind = \"pd\"\nkp = 30.0\nkd = 4.0\n[task]\nreference = { pivot = \"0.1*sin(t)\" }\n[cost]\nhorizon = \"infinite\"\n",
        Unsimulated::Task,
        "cost.horizon",
    )];
    for (extra, what, key) in cases {
        let text = format!("{PENDULUM}{extra}");
        // `check` accepts the file...
        load(&text);
        // ...`run` refuses it before any trial, as input the user can change (exit 2)
        let options = RunOptions {
            problem: ProblemInput::Text {
                name: "laws.toml".into(),
                text,
                stem: "laws".into(),
                dir: Some(dir.clone()),
            },
            report: api::ReportDir::None,
            ..RunOptions::default()
        };
        let Err(e) = api::run(&options, &Silent) else {
            panic!("{what:?}: the run went ahead");
        };
        assert!(e.is_user_input(), "{e}");
        let Error::NotSimulated(n) = e else {
            panic!("{what:?}: expected a NotSimulated refusal, got {e}");
        };
        assert_eq!(n.what, what);
        assert_eq!(n.error.key.as_deref(), Some(key));
        assert!(n.error.message.contains("not simulated"), "{}", n.error);
    }
}
