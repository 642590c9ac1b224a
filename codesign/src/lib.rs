//! # codesign
//!
//! Control co-design by phase portraits.
#![warn(missing_docs)]

pub mod cli;
pub mod fit;
pub mod plant;
