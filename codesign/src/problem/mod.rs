//! Declarative problem files: parsing (with located errors), validation, and the working model.
//!
//! A problem file is TOML. [`spec`] mirrors it (serde, every table `deny_unknown_fields`);
//! [`Problem::from_source`] validates everything and builds the working model before any work
//! starts, so a bad file fails fast with `file:line:col: key: what was expected`.

mod budget;
mod constraints;
mod controller;
mod cost;
mod disturbances;
pub mod environment;
pub mod error;
mod explore;
pub mod keypath;
pub mod matrix;
mod model;
mod params;
pub mod plants;
mod recorded;
mod simulation;
pub mod spec;
mod study;
mod task;
mod tracking;
mod unsimulated;

pub use budget::{MAX_CANDIDATE_VALUES, MAX_RUN_VALUES};
pub use constraints::{Bound, Constraints};
pub use disturbances::MAX_TRIALS;
pub use environment::{Environment, MAX_ENVIRONMENTS};
pub use error::{ProblemError, Source};
pub use explore::{
    BaselineProblem, ComponentChoice, DEFAULT_TOP, ExploreDef, Fixed, MAX_EXPLORE_GRID,
};
pub use matrix::MAX_DIM;
pub use model::{AdaptationDef, ParamDef, Problem, SearchDef, StudyDef};
pub use params::{DEFAULT_GRID, even_grid, grid_points};
pub use plants::PlantSpec;
pub use spec::Objective;
pub use study::{
    DEFAULT_MAX_EVALS, MAX_GRID, MAX_PARAMS, MAX_SAMPLES, SearchKeys, default_samples, default_tol,
};
pub use task::TaskSpec;
pub use unsimulated::{NotSimulated, Unsimulated};

use std::path::Path;

/// The embedded default problem: the paper's simulation study (section IV).
pub const DEFAULT_PROBLEM: &str = include_str!("../../../problems/paper-simulation.toml");

/// The commented starter problem `codesign init` writes (`problems/starter.toml`); it runs as
/// written.
pub const STARTER: &str = include_str!("../../../problems/starter.toml");

/// Parses TOML text into the file-format structs (the `[plant]` table by its kind), mapping
/// syntax and type errors to located [`ProblemError`]s.
pub fn parse(src: &Source<'_>) -> Result<(spec::ProblemSpec, PlantSpec), ProblemError> {
    if src.text.trim().is_empty() {
        return Err(src.file(
            "the file is empty: expected a problem with at least [plant] and [controller] tables",
        ));
    }
    let spec =
        toml::from_str::<spec::ProblemSpec>(src.text).map_err(|e| plants::toml_error(src, &e))?;
    let plant = plants::parse_plant(src)?;
    Ok((spec, plant))
}

/// Reads a problem file's text: a clear error for a missing file or a file that is not text.
pub fn read_text(path: &Path) -> Result<String, ProblemError> {
    let name = path.display().to_string();
    let bytes =
        crate::input::read(path, crate::input::MAX_TEXT_BYTES).map_err(|e| ProblemError {
            file: name.clone(),
            location: None,
            key: None,
            message: format!("cannot read the file: {e}"),
        })?;
    String::from_utf8(bytes).map_err(|e| ProblemError {
        file: name,
        location: None,
        key: None,
        message: format!(
            "is not a text (UTF-8) TOML file: invalid byte at offset {}",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// Loads and validates a problem file.
pub fn load(path: &Path) -> Result<Problem, ProblemError> {
    let text = read_text(path)?;
    let name = path.display().to_string();
    let src = Source {
        name: &name,
        text: &text,
    };
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "problem".into());
    Problem::from_source(&src, &stem, path.parent())
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    fn read(name: &str) -> Vec<String> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../problems");
        let p = super::load(&dir.join(name)).unwrap();
        for f in &p.inputs {
            let bytes = std::fs::read(&f.path).unwrap();
            assert_eq!(f.sha256.len(), 64);
            assert_eq!(
                crate::input::recording(|| crate::input::read(Path::new(&f.path), 1 << 30)).1[0]
                    .sha256,
                f.sha256,
                "{} ({} bytes)",
                f.path,
                bytes.len()
            );
        }
        p.inputs
            .iter()
            .map(|f| {
                Path::new(&f.path)
                    .file_name()
                    .unwrap()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect()
    }

    #[test]
    fn a_problem_lists_every_file_it_read_in_order() {
        assert_eq!(
            read("ur5-shoulder-spring.toml"),
            [
                "ur5_robot.urdf",
                "ur5-balancers.toml",
                "ur5_shoulder_balancer_unit.csv"
            ]
        );
        assert_eq!(read("pendulum-rig-recorded.toml"), ["free_swing_01.csv"]);
        assert!(read("paper-simulation.toml").is_empty());
    }
}
