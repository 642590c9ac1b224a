//! `codesign check FILE...`: validates problem files without simulating, including what would
//! make a run fail before it starts (R not positive definite, an unstabilisable pair, a DoF out
//! of range, an unknown component or parameter, a bad `[fit]` table). The component library's
//! warnings (declared classes that contradict the law) go to stderr without failing.

use std::path::PathBuf;

use super::{CliError, CliResult};
use crate::problem;

/// Arguments of `codesign check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Problem files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

/// Runs `codesign check`.
pub fn run(args: &CheckArgs) -> CliResult {
    let mut errors = Vec::new();
    for f in &args.files {
        let name = f.display().to_string();
        match problem::load(f) {
            Err(e) => errors.push(e.to_string()),
            Ok(p) => {
                for w in p.library.warnings() {
                    eprintln!("warning: {name}: {w}");
                }
                let trials: usize = p.disturbances.iter().map(|d| d.1).sum();
                println!(
                    "{name}: ok ({} plant, {} states, {} DoFs; {} controller; {} disturbances, {} trials; {} studies)",
                    p.plant.kind(),
                    p.plant.nx(),
                    p.plant.dofs().len(),
                    match p.controller.origin {
                        crate::control::ControllerOrigin::Lqr(_) => "lqr",
                        crate::control::ControllerOrigin::Given => "given-gains",
                    },
                    p.disturbances.len(),
                    trials,
                    p.studies.len()
                );
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(CliError::Input(errors.join("\nerror: ")))
    }
}
