//! No allocation per step in a closed-loop trial: the simulator's scratch is sized from the plant
//! when a trial starts, so a trial allocates the same few buffers (its trajectory, the scratch)
//! whatever its number of steps, on every integration path and for plants past the old fixed
//! 16-channel scratch (a 24-DoF, 20-input mechanical chain and a 20-joint URDF chain).
//!
//! A counting global allocator counts allocations made by the current thread only, so the test
//! harness's own threads do not disturb the count. This binary holds a single test.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use codesign::component_law::{AppliedForce, ForceLaw};
use codesign::control::{Controller, ControllerOrigin};
use codesign::plant::{CartPole, CartPoleParams, Mechanical, Plant, UrdfPlant, UrdfPlantSettings};
use codesign::sim::{
    Disturbance, LimitKind, LoopSpec, Method, NoiseModel, Prepared, Pulse, SimSettings, StateLimit,
    StateNoise,
};
use codesign::urdf::UrdfDoc;
use nalgebra::DMatrix;

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only adds a thread-local counter (const-initialised,
// so touching it does not allocate).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(Cell::get);
    f();
    ALLOCS.with(Cell::get) - before
}

/// One loop to check: its plant, controller, components, limits and the disturbance it runs.
struct Case {
    name: &'static str,
    plant: Plant,
    controller: Controller,
    forces: Vec<AppliedForce>,
    limits: Vec<StateLimit>,
    disturbance: Disturbance,
    noise: NoiseModel,
    method: Method,
}

fn controller(nu: usize, nx: usize, gain: f64, u_ref: Vec<f64>, period: Option<f64>) -> Controller {
    // u_i = -gain * (position of DoF i and its velocity): a collocated PD on each input's DoF
    let n = nx / 2;
    let k = DMatrix::from_fn(nu, nx, |i, j| {
        if j == i % n {
            gain
        } else if j == n + i % n {
            0.5 * gain
        } else {
            0.0
        }
    });
    Controller::new(
        k,
        vec![0.0; nx],
        u_ref,
        None,
        period,
        ControllerOrigin::Given,
    )
    .unwrap()
}

/// A chain of `n` unit masses coupled by springs and dampers, the first `m` masses actuated.
fn mechanical_chain(n: usize, m: usize) -> Plant {
    let mut k = DMatrix::zeros(n, n);
    let mut d = DMatrix::zeros(n, n);
    for i in 0..n {
        k[(i, i)] += 20.0;
        d[(i, i)] += 0.2;
        if i + 1 < n {
            for (mat, v) in [(&mut k, 20.0), (&mut d, 0.2)] {
                mat[(i + 1, i + 1)] += v;
                mat[(i, i + 1)] -= v;
                mat[(i + 1, i)] -= v;
            }
        }
    }
    let b = DMatrix::from_fn(n, m, |i, j| if i == j { 1.0 } else { 0.0 });
    Plant::Mechanical(
        Mechanical::new(DMatrix::identity(n, n), d, k, b, None, vec![false; n]).unwrap(),
    )
}

/// A planar chain of `n` revolute joints about z: with gravity along -z it is a horizontal arm,
/// at rest anywhere without a gravity torque.
fn urdf_chain(n: usize) -> Plant {
    let mut s = String::from("<robot name=\"chain\">\n<link name=\"l0\"/>\n");
    for i in 1..=n {
        s += &format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0.05 0 0\"/><mass value=\"0.5\"/>\
             <inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\"/></inertial></link>\n\
             <joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"0.1 0 0\"/><axis xyz=\"0 0 1\"/><dynamics damping=\"0.05\"/></joint>\n",
            i - 1
        );
    }
    s += "</robot>\n";
    let doc = UrdfDoc::parse(&s, Path::new("chain.urdf")).unwrap();
    Plant::Urdf(UrdfPlant::from_doc(&doc, UrdfPlantSettings::default()).unwrap())
}

fn pulse(dof: usize, offset: Vec<f64>) -> Disturbance {
    Disturbance {
        name: "push".into(),
        offset,
        pulses: vec![Pulse {
            dof,
            magnitude: 0.5,
            start: 0.05,
            duration: 0.03,
        }],
    }
}

fn duffing(plant: &Plant, dof: usize) -> AppliedForce {
    let d = &plant.dofs()[dof];
    AppliedForce {
        dof,
        position: d.position,
        velocity: d.velocity,
        law: ForceLaw::Duffing {
            k: 2.0,
            k3: 5.0,
            c: 0.1,
        },
    }
}

fn linear_spring(plant: &Plant, dof: usize) -> AppliedForce {
    let d = &plant.dofs()[dof];
    AppliedForce {
        dof,
        position: d.position,
        velocity: d.velocity,
        law: ForceLaw::Linear {
            k: 3.0,
            c: 0.2,
            q0: 0.0,
        },
    }
}

fn noise(nx: usize) -> NoiseModel {
    NoiseModel {
        states: vec![
            StateNoise {
                std: 1e-4,
                resolution: 1e-5,
            };
            nx
        ],
    }
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    // The paper's cart-pole, nonlinear: Dormand-Prince (a Duffing spring at the pivot, a rail
    // limit that is not reached) and sampled RK4 with noise.
    let cp = Plant::CartPole(CartPole::new(CartPoleParams::default()).unwrap());
    let k = [-3.16228, -6.59902, 66.48990, 14.80103];
    let gain = |period| {
        Controller::new(
            DMatrix::from_row_slice(1, 4, &k),
            vec![0.0; 4],
            vec![0.0],
            None,
            period,
            ControllerOrigin::Given,
        )
        .unwrap()
    };
    let rail = vec![StateLimit {
        state: 0,
        name: "x".into(),
        lo: -5.0,
        hi: 5.0,
        kind: LimitKind::Rail,
    }];
    for (name, period, method) in [
        ("cart-pole dopri5", None, Method::Dopri5),
        ("cart-pole rosenbrock", None, Method::Rosenbrock),
        ("cart-pole rk4", Some(0.002), Method::Rk4),
    ] {
        out.push(Case {
            name,
            forces: vec![duffing(&cp, 1)],
            plant: cp.clone(),
            controller: gain(period),
            limits: rail.clone(),
            disturbance: pulse(0, vec![0.0, 0.0, 0.1, 0.0]),
            noise: if period.is_some() {
                noise(4)
            } else {
                NoiseModel::default()
            },
            method,
        });
    }
    // A 24-DoF chain with 20 inputs (48 states): every path, linear and nonlinear components.
    let chain = mechanical_chain(24, 20);
    let offset: Vec<f64> = (0..48).map(|i| if i == 23 { 0.05 } else { 0.0 }).collect();
    for (name, period, method, law) in [
        (
            "chain exact",
            None,
            Method::Exact,
            linear_spring(&chain, 22),
        ),
        (
            "chain exact sampled",
            Some(0.002),
            Method::Exact,
            linear_spring(&chain, 22),
        ),
        ("chain dopri5", None, Method::Dopri5, duffing(&chain, 22)),
        ("chain rk4", Some(0.002), Method::Rk4, duffing(&chain, 22)),
    ] {
        out.push(Case {
            name,
            controller: controller(20, 48, 4.0, vec![0.0; 20], period),
            forces: vec![law],
            plant: chain.clone(),
            limits: vec![],
            disturbance: pulse(23, offset.clone()),
            noise: if period.is_some() {
                noise(48)
            } else {
                NoiseModel::default()
            },
            method,
        });
    }
    // A 20-joint URDF chain: the robot's right-hand side with its per-thread scratch.
    let robot = urdf_chain(20);
    let u0 = robot.default_feedforward();
    for (name, period, method) in [
        ("urdf dopri5", None, Method::Dopri5),
        ("urdf rosenbrock", None, Method::Rosenbrock),
        ("urdf rk4", Some(0.002), Method::Rk4),
    ] {
        out.push(Case {
            name,
            controller: controller(20, 40, 0.2, u0.clone(), period),
            forces: vec![duffing(&robot, 19)],
            plant: robot.clone(),
            limits: vec![],
            disturbance: pulse(19, vec![0.0; 40]),
            noise: NoiseModel::default(),
            method,
        });
    }
    out
}

fn prepare(c: &Case, horizon: f64) -> Prepared {
    let x_eq = c.plant.default_equilibrium();
    let pushed: Vec<usize> = (0..c.plant.dofs().len()).collect();
    let spec = LoopSpec {
        plant: &c.plant,
        controller: &c.controller,
        delta_a: None,
        forces: &c.forces,
        limits: &c.limits,
        x_eq: &x_eq,
        task: None,
        pushed: &pushed,
    };
    let settings = SimSettings {
        horizon,
        dt: 0.002,
        method: c.method,
        rtol: 1e-6,
        atol: 1e-9,
        ..SimSettings::default()
    };
    Prepared::new(&spec, &settings).unwrap()
}

#[test]
fn a_trial_allocates_the_same_whatever_its_number_of_steps() {
    for c in cases() {
        let (short, long) = (prepare(&c, 0.2), prepare(&c, 0.6));
        // warm up: the URDF plant's per-thread scratch grows on its first call
        let warm = long.run(&c.disturbance, &c.noise, 1);
        assert!(warm.status.is_ok(), "{}: {:?}", c.name, warm.status);
        let mut rows = (0, 0);
        let n_short = allocations_in(|| rows.0 = short.run(&c.disturbance, &c.noise, 1).rows);
        let n_long = allocations_in(|| rows.1 = long.run(&c.disturbance, &c.noise, 1).rows);
        assert_eq!(rows, (101, 301), "{}", c.name);
        assert_eq!(
            n_short, n_long,
            "{}: {n_short} allocations over 100 steps, {n_long} over 300",
            c.name
        );
        assert!(
            n_long <= 64,
            "{}: {n_long} allocations in one trial",
            c.name
        );
        println!("{}: {n_long} allocations per trial", c.name);
    }
}
