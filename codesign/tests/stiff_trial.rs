//! The Rosenbrock path (`simulation.method = "rosenbrock"`, Rodas5P) on a stiff UR5 task trial:
//! the PD's kd = 100 N m s/rad on the light wrist links gives a closed-loop pole near
//! -5,900 1/s. Its trajectory at rtol 1e-6 is compared with Dormand-Prince's at the same rtol,
//! both against a Dormand-Prince reference at rtol 1e-11: the Rodas5P trial is within the
//! tolerance's scale too. (Measured: Rodas5P about 2,000 steps, with the loop's structured
//! Jacobian (`sim/loop_jacobian.rs`) 18,268 right-hand sides and 2,003 Jacobians, against
//! 41,988 right-hand sides with finite-difference Jacobians and Dormand-Prince's
//! stability-limited 9,505 steps, 57,080; its steps are sized by the error of wrist_1's
//! velocity, which is ~0 and weighted by atol 1e-10 alone.)

use std::path::PathBuf;

use codesign::problem::{Problem, Source};
use codesign::sim::{LoopSpec, NoiseModel, Prepared, Trial};

/// The trial's problem, shared with `examples/ur5_trial.rs` (`SETTINGS`: extra `[simulation]` keys).
const UR5: &str = include_str!("data/ur5_task_trial.tmpl");

fn trial(settings: &str) -> Trial {
    let text = UR5.replace("SETTINGS", settings);
    let src = Source {
        name: "stiff.toml",
        text: &text,
    };
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems");
    let p = Problem::from_source(&src, "stiff", Some(&dir)).expect("the problem loads");
    let spec = LoopSpec {
        plant: &p.plant,
        controller: &p.controller,
        delta_a: None,
        forces: &[],
        limits: &p.limits,
        x_eq: &p.x_eq,
        task: p.task.as_ref(),
        pushed: &p.pushed,
    };
    let prepared = Prepared::new(&spec, &p.sim)
        .expect("the loop prepares")
        .integrating_cost(&p.cost.running());
    let t = prepared.run(&p.disturbances[0].0, &NoiseModel::default(), 1);
    assert!(t.status.is_ok(), "{settings}: {:?}", t.status);
    t
}

/// The largest deviation from the reference of the joint positions, the joint velocities, the
/// inputs, and the relative error of the integrated input cost (the state cost is ~0: the arm
/// follows its reference to the integrator's precision).
fn errors(t: &Trial, r: &Trial) -> [f64; 4] {
    let n = t.nx / 2;
    let mut e = [0.0f64; 4];
    for (row, rr) in t.x.chunks_exact(t.nx).zip(r.x.chunks_exact(r.nx)) {
        for i in 0..t.nx {
            let k = usize::from(i >= n);
            e[k] = e[k].max((row[i] - rr[i]).abs());
        }
    }
    for (u, ur) in t.u.iter().zip(&r.u) {
        e[2] = e[2].max((u - ur).abs());
    }
    let (a, b) = (t.integral.unwrap(), r.integral.unwrap());
    e[3] = ((a.input - b.input) / b.input).abs();
    e
}

#[test]
fn rosenbrock_trial_is_as_accurate_as_dormand_prince() {
    let reference = trial("rtol = 1e-11\natol = 1e-13");
    let dopri = trial("rtol = 1e-6");
    let ros = trial("rtol = 1e-6\nmethod = \"rosenbrock\"");
    assert_eq!(ros.rows, 301);
    let (ed, er) = (errors(&dopri, &reference), errors(&ros, &reference));
    println!("dopri5 errors {ed:?}\nrosenbrock errors {er:?}");
    // measured: dopri5 [7.3e-11, 3.5e-8, 3.5e-6, 6.1e-13], Rodas5P [2.7e-10, 3.6e-8, 3.8e-6,
    // 6.3e-13] (with finite-difference Jacobians [3.1e-10, 3.7e-8, 3.9e-6, 9.4e-13]): both at
    // the tolerance's scale (rtol 1e-6, atol 1e-10)
    for (k, bound) in [(0, 1e-8), (1, 1e-6), (2, 1e-4), (3, 1e-10)] {
        assert!(
            er[k] < bound,
            "rosenbrock error {k}: {} (dopri5 {})",
            er[k],
            ed[k]
        );
    }
}
