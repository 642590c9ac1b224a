//! Task references through problem files, against known answers: a one-link leg swinging
//! `q = A sin(w t)` needs the torque of DESIGN.md's example (RMS 2.113 N m; the least-squares
//! spring k* = I w^2 - m g l <q sin q>/<q^2> = 9.931 N m/rad leaves 0.160 N m); a recorded
//! swing (a logger's CSV in degrees, its clock from 5 s) is followed to spline accuracy and
//! repeats when periodic; the same recording as a ROS 2 bag and as a MATLAB file gives the same
//! reference.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use codesign::control::Feedforward;
use codesign::problem::{Problem, Source};
use codesign::task::ReferencePoint;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn load(text: &str, dir: &Path) -> Problem {
    let src = Source {
        name: "task.toml",
        text,
    };
    Problem::from_source(&src, "task", Some(dir)).unwrap_or_else(|e| panic!("{e}"))
}

fn pendulum(horizon: f64, task: &str) -> String {
    format!(
        "[plant]\nkind = \"urdf\"\nfile = \"{}\"\n\n[controller]\nkind = \"pd\"\nkp = 3000.0\nkd = 110.0\nfeedforward = \"inverse_dynamics\"\n\n[simulation]\nhorizon = {horizon}\ndt = 0.001\n\n{task}\n",
        root().join("tests/fixtures/urdf/pendulum.urdf").display()
    )
}

#[test]
fn a_swinging_leg_needs_the_closed_form_torque() {
    // DESIGN.md "Tasks": m = 1 kg, l = 0.5 m, I = 0.26 kg m^2, b = 0.1, A = 0.3, w = 2 pi 1.2
    let p = load(
        &pendulum(
            2.5,
            "[task]\nduration = 2.5\nreference = { pivot = \"0.3*sin(2*pi*1.2*t)\" }",
        ),
        &root(),
    );
    let task = p.task.as_ref().unwrap();
    let d = p.controller.law().dynamics().unwrap();
    let mut s = p.controller.scratch();
    let mut r = ReferencePoint::at_rest(&p.x_eq);
    let mut u = [0.0];
    // five periods on a fine grid (trapezoid = exact for periodic integrands)
    let n = 5000;
    let period = 1.0 / 1.2;
    let (mut tt, mut tq, mut qq, mut qs) = (0.0, 0.0, 0.0, 0.0);
    let mut taus = Vec::with_capacity(n);
    for k in 0..n {
        let t = 2.0 * period * k as f64 / n as f64 + 0.01;
        task.point_at(t, &mut r);
        d.feedforward(Feedforward::InverseDynamics, &r, &mut s, &mut u);
        let q = r.x[0];
        let w = 2.0 * PI * 1.2;
        let want = 0.26 * (-w * w * q) + 9.81 * 0.5 * q.sin() + 0.1 * r.x[1];
        assert!((u[0] - want).abs() < 1e-12, "{t}: {} vs {want}", u[0]);
        tt += u[0] * u[0];
        tq += u[0] * q;
        qq += q * q;
        qs += q * q.sin();
        taus.push((u[0], q));
    }
    let rms = (tt / n as f64).sqrt();
    assert!((rms - 2.113).abs() < 5e-4, "RMS {rms}");
    let k = -tq / qq;
    let w = 2.0 * PI * 1.2;
    let closed = 0.26 * w * w - 9.81 * 0.5 * qs / qq;
    assert!((k - closed).abs() < 1e-9 * closed, "{k} vs {closed}");
    assert!((k - 9.931).abs() < 5e-4, "k* {k}");
    let left: f64 = taus.iter().map(|(t, q)| (t + k * q).powi(2)).sum::<f64>() / n as f64;
    assert!((left.sqrt() - 0.160).abs() < 5e-4, "{}", left.sqrt());
    // the closed form's b A w / sqrt 2
    assert!((left.sqrt() - 0.1 * 0.3 * w / 2f64.sqrt()).abs() < 5e-3);
}

/// A logger's swing: 10 degrees at 1 Hz for 3 s, sampled at 100 Hz from t = 5 s.
fn write_swing(dir: &Path) {
    let mut csv = String::from("# swing log, v2\ntime,current,angle [deg]\n");
    for k in 0..=300 {
        let t = 5.0 + 0.01 * k as f64;
        let deg = 10.0 * (2.0 * PI * (t - 5.0)).sin();
        csv.push_str(&format!("{t:.3},0.5,{deg:.9}\n"));
    }
    std::fs::write(dir.join("swing.csv"), csv).unwrap();
}

#[test]
fn a_recorded_swing_is_followed_to_spline_accuracy_and_repeats_when_periodic() {
    let dir = root().join("target/task-references-recorded");
    std::fs::create_dir_all(&dir).unwrap();
    write_swing(&dir);
    let task = "[task]\nreference = { file = \"swing.csv\", time = \"time\", columns = { pivot = \"angle\" } }";
    let p = load(&pendulum(3.0, task), &dir);
    // the recording is one of the files the problem read (batch hashes and cache keys cover it)
    assert!(
        p.inputs.iter().any(|f| f.path.ends_with("swing.csv")),
        "{:?}",
        p.inputs
    );
    let t_ref = p.task.as_ref().unwrap();
    let mut r = ReferencePoint::at_rest(&p.x_eq);
    let a = 10f64.to_radians();
    let w = 2.0 * PI;
    let mut worst = [0.0f64; 3];
    for k in 0..=600 {
        let t = 0.005 * k as f64;
        t_ref.point_at(t, &mut r);
        let want = [
            a * (w * t).sin(),
            a * w * (w * t).cos(),
            -a * w * w * (w * t).sin(),
        ];
        let got = [r.x[0], r.x[1], r.xdot[1]];
        for d in 0..3 {
            worst[d] = worst[d].max((got[d] - want[d]).abs() / (a * w.powi(d as i32)));
        }
    }
    assert!(
        worst[0] < 1e-7 && worst[1] < 1e-5 && worst[2] < 3e-3,
        "{worst:?}"
    );
    // periodic: a 3 s record repeats through a 4 s task
    let task = task.replace("[task]\n", "[task]\nperiodic = true\n");
    let p = load(&pendulum(4.0, &task), &dir);
    let t_ref = p.task.as_ref().unwrap();
    let mut r2 = ReferencePoint::at_rest(&p.x_eq);
    for t in [0.13, 0.5, 0.91] {
        t_ref.point_at(t, &mut r);
        t_ref.point_at(t + 3.0, &mut r2);
        assert!((r.x[0] - r2.x[0]).abs() < 1e-12 && (r.xdot[1] - r2.xdot[1]).abs() < 1e-7);
    }
}

#[test]
fn a_bag_and_a_mat_file_of_one_recording_give_one_reference() {
    let rec = root().join("tests/fixtures/recordings");
    let bag =
        "[task]\nreference = { file = \"free_swing_01_bag\", columns = { pivot = \"pendulum\" } }";
    let mat = "[task]\nreference = { file = \"free_swing_01.mat\", time = \"t\", columns = { pivot = \"angle_deg\" } }";
    let a = load(&pendulum(2.0, bag), &rec);
    let b = load(&pendulum(2.0, mat), &rec);
    let (ta, tb) = (a.task.as_ref().unwrap(), b.task.as_ref().unwrap());
    let mut ra = ReferencePoint::at_rest(&a.x_eq);
    let mut rb = ReferencePoint::at_rest(&b.x_eq);
    let mut moved = 0.0f64;
    for k in 0..=200 {
        let t = 0.01 * k as f64;
        ta.point_at(t, &mut ra);
        tb.point_at(t, &mut rb);
        assert!(
            (ra.x[0] - rb.x[0]).abs() < 1e-6,
            "{t}: {} vs {}",
            ra.x[0],
            rb.x[0]
        );
        moved = moved.max(ra.x[0].abs());
    }
    assert!(moved > 0.1, "the swing moves: {moved}");
}
