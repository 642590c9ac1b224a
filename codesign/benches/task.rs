//! One evaluation of what a task trial adds to every right-hand side, on the UR5 pick-and-place
//! reference (minimum-jerk waypoints on the shoulder and elbow): the reference point
//! `(x_ref, xdot_ref)`, a PD with inverse-dynamics feed-forward (one RNEA) and computed torque
//! (one RNEA at the measured state), through `Task::point_at` and `Controller::track`, and an
//! expression reference on Taylor2 numbers: the per-step costs. And the whole thing: one 3 s UR5
//! task trial (PD + inverse-dynamics feed-forward, the study's simulator `sim::Prepared`,
//! Dormand-Prince, and Rodas5P (`method = "rosenbrock"`), at rtol 1e-6, 10 ms output grid, the
//! running cost integrated about `x_ref(t)`), whose target (issue 26) is <= 10 ms on one core.

use std::path::PathBuf;

use codesign::problem::{Problem, Source};
use codesign::sim::{LoopSpec, NoiseModel, Prepared};
use codesign::task::ReferencePoint;
use criterion::{Criterion, criterion_group, criterion_main};

const UR5: &str = r#"
[plant]
kind = "urdf"
file = "robots/ur5/ur5_robot.urdf"
operating_point = { shoulder_lift_joint = -1.0, elbow_joint = 1.0, wrist_1_joint = -1.5708, wrist_2_joint = -1.5708 }

[controller]
CONTROLLER

[simulation]
horizon = 3.0
dt = 0.01
rtol = 1e-6
METHOD

[task]
reference = { shoulder_lift_joint = { waypoints = [[0.0, -1.0], [0.8, -0.4], [1.4, -0.4], [2.4, -1.2], [3.0, -1.0]] }, elbow_joint = { waypoints = [[0.0, 1.0], [0.8, 0.3], [1.4, 0.3], [2.4, 1.3], [3.0, 1.0]] }, wrist_3_joint = "0.2*sin(2*pi*0.5*t)" }
"#;

fn load(controller: &str, method: &str) -> Problem {
    let text = UR5
        .replace("CONTROLLER", controller)
        .replace("METHOD", method);
    let src = Source {
        name: "bench.toml",
        text: &text,
    };
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../problems");
    Problem::from_source(&src, "bench", Some(&dir)).expect("the bench problem loads")
}

fn bench(c: &mut Criterion) {
    let pd_law = "kind = \"pd\"\nkp = 2000.0\nkd = 100.0\nfeedforward = \"inverse_dynamics\"";
    let pd = load(pd_law, "");
    let ct = load("kind = \"computed_torque\"\nkp = 400.0\nkd = 40.0", "");
    let task = pd.task.clone().expect("a task");
    let mut r = ReferencePoint::at_rest(&pd.x_eq);
    let mut x = pd.x_eq.clone();
    x[1] += 0.01;
    x[8] -= 0.2;
    let (mut u, mut dz) = (vec![0.0; 6], vec![]);
    let mut t = 0.0;
    c.bench_function("task_reference_point_ur5", |b| {
        b.iter(|| {
            t = (t + 0.001) % 3.0;
            task.point_at(std::hint::black_box(t), &mut r);
            r.xdot[7]
        })
    });
    let mut s = pd.controller.scratch();
    task.point_at(1.1, &mut r);
    c.bench_function("task_pd_inverse_dynamics_ur5", |b| {
        b.iter(|| {
            pd.controller
                .track(std::hint::black_box(&x), &r, &[], &mut s, &mut u, &mut dz);
            u[1]
        })
    });
    let mut s = ct.controller.scratch();
    c.bench_function("task_computed_torque_ur5", |b| {
        b.iter(|| {
            ct.controller
                .track(std::hint::black_box(&x), &r, &[], &mut s, &mut u, &mut dz);
            u[1]
        })
    });
    let mut g = c.benchmark_group("task_ur5");
    g.sample_size(20);
    trial(&mut g, "trial_3s_pd_inverse_dynamics", &pd);
    let rodas = load(pd_law, "method = \"rosenbrock\"");
    trial(&mut g, "trial_3s_pd_inverse_dynamics_rodas5p", &rodas);
    g.finish();
}

/// One 3 s task trial of the UR5 under PD + inverse-dynamics feed-forward, on the problem's
/// integrator: Dormand-Prince (held to its stability bound by the wrists' pole near -5,900 1/s:
/// ~9,500 steps) or `method = "rosenbrock"` (Rodas5P, steps sized by accuracy, the loop's
/// structured Jacobian). `examples/ur5_trial.rs` runs the same trial for callgrind.
fn trial(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    pd: &Problem,
) {
    let spec = LoopSpec {
        plant: &pd.plant,
        controller: &pd.controller,
        delta_a: None,
        forces: &[],
        limits: &pd.limits,
        x_eq: &pd.x_eq,
        task: pd.task.as_ref(),
        pushed: &pd.pushed,
    };
    let prepared = Prepared::new(&spec, &pd.sim)
        .expect("the loop prepares")
        .integrating_cost(&pd.cost.running());
    let noise = NoiseModel::default();
    let d = &pd.disturbances[0].0;
    g.bench_function(name, |b| b.iter(|| prepared.run(d, &noise, 1)));
}

criterion_group!(benches, bench);
criterion_main!(benches);
