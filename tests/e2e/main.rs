//! End-to-end tests: each runs the real `codesign` binary on files and checks its output and
//! exit code. Fixtures live in `tests/fixtures/`.

mod batch;
mod common;
mod components;
mod docs;
mod environments;
mod explore;
mod fit;
mod global;
mod hardening;
mod inputs;
mod lqr;
mod margins;
mod problems;
mod recorded;
mod reports;
mod size;
mod stages;
mod study;
mod task;
mod urdf;
