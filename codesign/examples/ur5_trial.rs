//! One 3 s UR5 task trial (the `task_ur5` bench's and `tests/stiff_trial.rs`'s problem: PD with
//! inverse-dynamics feed-forward, kd = 100 on every joint, the running cost integrated), for
//! instruction-count profiles and accuracy checks by hand:
//!
//! ```text
//! cargo build --release -p codesign --example ur5_trial
//! valgrind --tool=callgrind target/release/examples/ur5_trial rosenbrock 1
//! target/release/examples/ur5_trial rosenbrock 1 check   # errors against rtol 1e-11
//! ```
//!
//! The first argument is `dopri5` or `rosenbrock`, the second the number of runs; `check` adds
//! the largest errors (positions, velocities, inputs, relative input cost) against a
//! Dormand-Prince reference at rtol 1e-11. `SETTINGS` (environment) adds lines to
//! `[simulation]`, e.g. `SETTINGS='rtol = 1e-7'`.

use std::path::PathBuf;

use codesign::problem::{Problem, Source};
use codesign::sim::{LoopSpec, NoiseModel, Prepared, Trial};

/// The trial's problem, shared with `tests/stiff_trial.rs` (`SETTINGS`: extra `[simulation]` keys).
const UR5: &str = include_str!("../tests/data/ur5_task_trial.tmpl");

fn trial(settings: &str, runs: usize) -> Trial {
    let text = UR5.replace("SETTINGS", settings);
    let src = Source {
        name: "ur5_trial.toml",
        text: &text,
    };
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems");
    let p = Problem::from_source(&src, "ur5_trial", Some(&dir)).expect("the problem loads");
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
    let mut t = prepared.run(&p.disturbances[0].0, &NoiseModel::default(), 1);
    for _ in 1..runs {
        t = prepared.run(&p.disturbances[0].0, &NoiseModel::default(), 1);
    }
    assert!(t.status.is_ok(), "{settings}: {:?}", t.status);
    t
}

/// Largest errors of positions, velocities, inputs and the relative input cost.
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

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let method = args.get(1).cloned().unwrap_or_else(|| "rosenbrock".into());
    let runs: usize = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(1);
    let extra = std::env::var("SETTINGS").unwrap_or_else(|_| "rtol = 1e-6".into());
    let settings = format!("{extra}\nmethod = \"{method}\"");
    let t = trial(&settings, runs);
    let i = t.integral.unwrap();
    println!("{method}: J state {:.12e} input {:.12e}", i.state, i.input);
    if args.get(3).map(String::as_str) == Some("check") {
        let r = trial("rtol = 1e-11\natol = 1e-13", 1);
        let e = errors(&t, &r);
        println!(
            "errors: positions {:.2e} velocities {:.2e} inputs {:.2e} cost {:.2e}",
            e[0], e[1], e[2], e[3]
        );
    }
}
