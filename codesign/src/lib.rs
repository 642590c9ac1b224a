//! # codesign
//!
//! Control co-design by phase portraits (the method of "phase portraits as a design tool for
//! physical adaptation", IEEE Access 7, 2019, extended). Given a robot model or recorded joint
//! data and the controller it already has, find which physical change at one joint (a spring, a
//! damper, a magnet) takes work off the controller, and how big it should be. The method's five
//! steps, numbered as in the paper, the README, `docs/` and the stages of `codesign run --until`:
//!
//! 1. **Phase portrait** of one DoF: closed-loop trials simulated under the existing controller
//!    ([`sim`]) or recordings loaded ([`data`]), each disturbance's trials averaged (stages
//!    `simulate`, `portrait`);
//! 2. **Closest template**: the template families of the paper's Table 1 fitted (eq 5) and the
//!    class decided ([`fit`]; stages `fit`, `classify`);
//! 3. **Physical equivalent**: the component library ranks the components that render the class
//!    ([`components`]; stage `suggest`);
//! 4. **Magnitude**: the component's parameters tuned against the cost J of eq (6) under the
//!    constraints, with the acceptable range ([`study`]; stages `simulate` for the grid,
//!    `optimise`);
//! 5. **Same class**: every candidate's portrait must keep the baseline's class, and the optimum
//!    is re-checked on fresh trials (stages `classify` for the grid, `verify`).
//!
//! The `report` stage ([`report`]) then writes the report folder.
//!
//! A problem may also give the robot a job: a [`task`] (reference trajectories for its joints
//! or states) tracked by its controller's [`control::ControlLaw`] (LQR or gains with a
//! feed-forward, PD/PID, computed torque, on the nominal plant's inverse dynamics). Part 1 of
//! issue 24: both are validated and evaluated here; trials along tasks come next.
//!
//! Each command of the `codesign` tool is one call of [`api`] with a typed options struct and
//! a typed result ([`api::run()`], [`api::fit()`], [`api::lqr()`], ...); the tool (the crate
//! `codesign-cli`) and the Python package are thin skins over these calls. Numbers are written
//! as text by [`mod@format`]; long calls report to a [`progress::Observer`].
#![warn(missing_docs)]

pub mod api;
mod as_text;
pub mod atomic;
pub mod batch;
pub mod cache;
pub mod component_law;
pub mod components;
pub mod control;
pub mod cost;
pub mod data;
pub mod engine;
pub mod explore;
pub mod fit;
pub mod format;
pub mod input;
pub mod options;
pub mod plant;
pub mod portrait;
pub mod problem;
pub mod progress;
pub mod recorded;
pub mod report;
pub mod sim;
pub mod slug;
pub mod stage_times;
pub mod study;
pub mod task;
pub mod urdf;
