//! Trials along a task, and loops whose controller applies a law the regulation feedback
//! `u = u* - K (x - x*)` cannot express (computed torque, a PID's integral): the integrated
//! path then calls [`Controller::track`] with the reference at each evaluation's time — the
//! task's `x_ref(t)`, `xdot_ref(t)`, or the operating point at rest without a task — and
//! integrates a PID's integrators after the plant's states. A trial along a task starts on
//! the reference, `x(0) = x_ref(0) + offset`, and its running cost is taken about `x_ref(t)`;
//! pulses act on the task's clock.
//!
//! [`input_stats`] sums each input's effort over a trial: RMS, peak and positive work
//! `int max(0, u_j qdot_j) dt` (the trapezoid rule on the output grid), where `qdot_j` is the
//! velocity of the joint input `j` drives, scaled by the force one unit of input makes (a
//! cart-pole's `force_per_input`, a mechanical plant's input coefficient).

use serde::{Deserialize, Serialize};

use super::{LoopSpec, Trial};
use crate::control::{ControlLaw, Controller};
use crate::plant::Plant;
use crate::task::{ReferencePoint, Task};

/// What a tracking loop follows: the task, or the operating point at rest.
#[derive(Debug, Clone)]
pub(crate) struct Tracking {
    task: Option<Task>,
    rest: ReferencePoint,
}

/// Whether a loop applies its controller's tracking law ([`Controller::track`]) instead of
/// the regulation feedback: along a task, or with computed torque or a PID's integral.
pub fn tracks(spec: &LoopSpec<'_>) -> bool {
    spec.task.is_some() || tracks_law(spec.controller)
}

/// Whether the controller's law is one the regulation feedback `u* - K (x - x*)` cannot
/// express (computed torque, a PID's integral): its loops track even without a task.
pub fn tracks_law(c: &Controller) -> bool {
    matches!(c.law(), ControlLaw::ComputedTorque(_)) || c.law().integrators() > 0
}

impl Tracking {
    /// The tracking of a loop, `None` for a regulation loop ([`tracks`]).
    pub(crate) fn of(spec: &LoopSpec<'_>) -> Option<Tracking> {
        tracks(spec).then(|| Tracking {
            task: spec.task.cloned(),
            rest: ReferencePoint::at_rest(spec.x_eq),
        })
    }

    /// Whether it follows a task.
    pub(crate) fn has_task(&self) -> bool {
        self.task.is_some()
    }

    /// The task, if any.
    pub(crate) fn task(&self) -> Option<&Task> {
        self.task.as_ref()
    }

    /// The reference at time `t` into `p` (no allocation).
    #[inline]
    pub(crate) fn reference(&self, t: f64, p: &mut ReferencePoint) {
        match &self.task {
            Some(task) => task.point_at(t, p),
            None => {
                p.x.copy_from_slice(&self.rest.x);
                p.xdot.fill(0.0);
            }
        }
    }
}

/// One input's effort over a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputStats {
    /// The input's name (a URDF robot's actuated joint, `u1`, ... otherwise).
    pub name: String,
    /// `sqrt(1/T int u^2 dt)`.
    pub rms: f64,
    /// `max |u|` on the output grid.
    pub peak: f64,
    /// `int max(0, u qdot) dt` (J); `None` where the input drives no joint (a state-space
    /// plant).
    pub positive_work: Option<f64>,
}

/// The velocity states each input's power is taken at, each with the generalised force one
/// unit of the input makes there: input `j` delivers the power `u_j * sum_i g_i qdot_i`
/// (`B_u^T qdot` for a mechanical plant, whose column may drive several DoFs, as an actuator
/// pushing two masses apart does). `None` where the input drives no joint (a state-space plant).
fn input_velocities(plant: &Plant) -> Vec<Option<Vec<(usize, f64)>>> {
    let dofs = plant.dofs();
    match plant {
        Plant::Urdf(p) => p
            .actuated()
            .iter()
            .map(|&d| Some(vec![(dofs[d].velocity, 1.0)]))
            .collect(),
        Plant::CartPole(p) => vec![Some(vec![(dofs[0].velocity, p.params.force_per_input)])],
        Plant::Mechanical(p) => (0..p.input.ncols())
            .map(|j| {
                let drives: Vec<(usize, f64)> = (0..p.input.nrows())
                    .filter(|&i| p.input[(i, j)] != 0.0)
                    .map(|i| (dofs[i].velocity, p.input[(i, j)]))
                    .collect();
                (!drives.is_empty()).then_some(drives)
            })
            .collect(),
        Plant::StateSpace(_) => vec![None; plant.nu()],
    }
}

/// Each input's RMS, peak and positive work over the trial's rows (trapezoid rule, step `dt`).
pub fn input_stats(plant: &Plant, tr: &Trial, dt: f64) -> Vec<InputStats> {
    let (n, m, rows) = (tr.nx, tr.nu, tr.rows);
    let names = plant.input_names();
    let span = (rows.saturating_sub(1)) as f64 * dt;
    input_velocities(plant)
        .into_iter()
        .enumerate()
        .take(m)
        .map(|(j, vel)| {
            let (mut sq, mut work, mut peak) = (0.0, 0.0, 0.0f64);
            for k in 0..rows {
                let w = if k == 0 || k + 1 == rows { 0.5 } else { 1.0 };
                let u = tr.u[k * m + j];
                sq += w * u * u;
                peak = peak.max(u.abs());
                if let Some(drives) = &vel {
                    let x = &tr.x[k * n..(k + 1) * n];
                    let speed: f64 = drives.iter().map(|&(v, g)| g * x[v]).sum();
                    work += w * (u * speed).max(0.0);
                }
            }
            InputStats {
                name: names
                    .get(j)
                    .cloned()
                    .unwrap_or_else(|| format!("u{}", j + 1)),
                rms: if span > 0.0 {
                    (sq * dt / span).sqrt()
                } else {
                    peak
                },
                peak,
                positive_work: vel.map(|_| work * dt),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::TrialStatus;

    /// u = sin t, qdot = cos t on [0, 2 pi]: RMS 1/sqrt 2, peak 1, positive work
    /// int max(0, sin t cos t) = int_0^{pi/2} + int_pi^{3pi/2} = 1/2 + 1/2 = 1.
    #[test]
    fn positive_work_of_a_known_profile() {
        let one = || nalgebra::DMatrix::from_element(1, 1, 1.0);
        let plant = Plant::Mechanical(
            crate::plant::Mechanical::new(one(), one(), one(), one(), None, vec![false]).unwrap(),
        );
        let rows = 20_001;
        let dt = 2.0 * std::f64::consts::PI / (rows - 1) as f64;
        let mut x = Vec::new();
        let mut u = Vec::new();
        for k in 0..rows {
            let t = k as f64 * dt;
            x.extend([t.sin(), t.cos()]);
            u.push(t.sin());
        }
        let tr = Trial {
            status: TrialStatus::Completed,
            rows,
            nx: 2,
            nu: 1,
            x,
            u,
            integral: None,
        };
        let s = &input_stats(&plant, &tr, dt)[0];
        assert!((s.rms - 0.5f64.sqrt()).abs() < 1e-9, "{}", s.rms);
        assert!((s.peak - 1.0).abs() < 1e-7);
        assert!(
            (s.positive_work.unwrap() - 1.0).abs() < 1e-7,
            "{:?}",
            s.positive_work
        );
    }

    /// An actuator pushing two masses apart (input column `[1, -1]`) delivers
    /// `u (qdot1 - qdot2)`: with `u = sin t`, `qdot1 = cos t` it does twice the work of one mass
    /// when `qdot2 = -cos t`, and none when the masses move together.
    #[test]
    fn positive_work_of_an_input_between_two_masses() {
        let eye = nalgebra::DMatrix::<f64>::identity(2, 2);
        let b = nalgebra::DMatrix::from_column_slice(2, 1, &[1.0, -1.0]);
        let plant = Plant::Mechanical(
            crate::plant::Mechanical::new(eye.clone(), eye.clone(), eye, b, None, vec![false; 2])
                .unwrap(),
        );
        let dofs = plant.dofs();
        let (v1, v2) = (dofs[0].velocity, dofs[1].velocity);
        let rows = 20_001;
        let dt = 2.0 * std::f64::consts::PI / (rows - 1) as f64;
        let work = |sign: f64| {
            let (mut x, mut u) = (Vec::new(), Vec::new());
            for k in 0..rows {
                let t = k as f64 * dt;
                let mut row = [0.0; 4];
                row[v1] = t.cos();
                row[v2] = sign * t.cos();
                x.extend(row);
                u.push(t.sin());
            }
            let tr = Trial {
                status: TrialStatus::Completed,
                rows,
                nx: 4,
                nu: 1,
                x,
                u,
                integral: None,
            };
            input_stats(&plant, &tr, dt)[0].positive_work.unwrap()
        };
        assert!((work(-1.0) - 2.0).abs() < 1e-7, "{}", work(-1.0));
        assert!(work(1.0).abs() < 1e-12, "{}", work(1.0));
    }
}
