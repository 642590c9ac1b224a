//! # codesign
//!
//! Control co-design by phase portraits (the method of "phase portraits as a design tool for
//! physical adaptation", IEEE Access 7, 2019, extended). Given a robot model or recorded joint
//! data and the controller it already has, find which physical change at one joint (a spring, a
//! damper, a magnet) takes work off the controller, and how big it should be:
//!
//! 1. phase portrait of one DoF ([`sim`] simulates closed-loop trials, [`data`] loads records);
//! 2. fit the template families of the paper's Table 1 and classify ([`fit`]);
//! 3. map the class to physical components;
//! 4. tune the component's magnitude against the cost J of eq (6);
//! 5. verify that the adapted portrait stays in the same class.
#![warn(missing_docs)]

mod as_text;
pub mod atomic;
pub mod batch;
pub mod cache;
pub mod cli;
pub mod component_law;
pub mod components;
pub mod control;
pub mod cost;
pub mod data;
pub mod engine;
pub mod explore;
pub mod fit;
pub mod input;
pub mod plant;
pub mod portrait;
pub mod problem;
pub mod recorded;
pub mod report;
pub mod sim;
pub mod slug;
pub mod study;
pub mod urdf;
