//! `codesign check FILE...`: validates problem files without simulating, including what would
//! make a run fail before it starts (R not positive definite, an unstabilisable pair, a DoF out
//! of range, an unknown component or parameter, a bad `[fit]` table). The component library's
//! warnings (declared classes that contradict the law) go to stderr without failing.

use std::path::PathBuf;

use super::{CliError, CliResult};
use crate::problem::{self, Problem};

/// Arguments of `codesign check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Problem files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

/// What `codesign check` reports of a valid problem (also the Python binding's `check`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CheckSummary {
    /// The problem's name.
    pub name: String,
    /// The plant's kind (`state_space`, `mechanical`, `cart_pole`, ...).
    pub plant: &'static str,
    /// Number of states.
    pub states: usize,
    /// Number of degrees of freedom.
    pub dofs: usize,
    /// `lqr` or `given-gains`.
    pub controller: &'static str,
    /// Number of disturbances.
    pub disturbances: usize,
    /// Trials over all disturbances.
    pub trials: usize,
    /// Number of studies.
    pub studies: usize,
    /// With `[explore]`: the number of DoFs it explores.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub explore_dofs: Option<usize>,
}

impl CheckSummary {
    /// The summary of a loaded (hence valid) problem.
    pub fn of(p: &Problem) -> Self {
        CheckSummary {
            name: p.name.clone(),
            plant: p.plant.kind(),
            states: p.plant.nx(),
            dofs: p.plant.dofs().len(),
            controller: match p.controller.origin {
                crate::control::ControllerOrigin::Lqr(_) => "lqr",
                crate::control::ControllerOrigin::Given => "given-gains",
            },
            disturbances: p.disturbances.len(),
            trials: p.disturbances.iter().map(|d| d.1).sum(),
            studies: p.studies.len(),
            explore_dofs: p.explore.as_ref().map(|e| e.dofs.len()),
        }
    }

    /// The line `codesign check` prints for file `name`.
    pub fn line(&self, name: &str) -> String {
        let explore = self
            .explore_dofs
            .map(|n| format!("; explore at {n} DoF{}", if n == 1 { "" } else { "s" }))
            .unwrap_or_default();
        format!(
            "{name}: ok ({} plant, {} states, {} DoFs; {} controller; {} disturbances, {} trials; {} studies{explore})",
            self.plant,
            self.states,
            self.dofs,
            self.controller,
            self.disturbances,
            self.trials,
            self.studies
        )
    }
}

/// Runs `codesign check`.
pub fn run(args: &CheckArgs) -> CliResult {
    let mut errors = Vec::new();
    for f in &args.files {
        let name = f.display().to_string();
        match problem::load(f) {
            Err(e) => errors.push(super::one_line(&e.to_string())),
            Ok(p) => {
                for w in p.library.warnings() {
                    eprintln!("warning: {name}: {w}");
                }
                println!("{}", CheckSummary::of(&p).line(&name));
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        // One line per file.
        Err(CliError::Input(errors.join("\nerror: ")))
    }
}
