//! Steps 3-5 of the method for one adapted DoF: evaluate candidates (parallel, common random
//! numbers), sweep the grid, search the magnitude under the class and feasibility constraints,
//! and report.

pub mod evaluate;
pub mod result;
pub mod search;

pub use evaluate::{EvalPoint, StudyError, StudyRunner, TrialRecord};
pub use result::{RunResult, StudyResult};
pub use search::{StudyOutput, run_study};
