//! Structured fuzzing of everything that reads user input, in process: the problem loader, the
//! data readers, the expression parser and the shard merge. Every target runs a fixed number
//! of cases from a fixed seed (the same cases on every run and machine; no files written by
//! proptest), so the whole set takes seconds in release mode.
//!
//! Properties: no input panics; a bad input is the reader's typed error with a one-line
//! message; a valid input still loads after a round trip. A crash found here is fixed and its
//! input kept as a named regression case in the target's file.

mod data;
mod expr;
mod harness;
mod merge;
mod problem;
