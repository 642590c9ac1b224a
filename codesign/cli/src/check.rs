//! `codesign check FILE...`: validates problem files without simulating
//! ([`codesign::api::check`]). The component library's warnings (declared classes that
//! contradict the law) go to stderr without failing.

use std::path::PathBuf;

use codesign::api::{self, CheckOptions};

use crate::error::{CliError, CliResult, one_line};

/// Arguments of `codesign check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Problem files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

/// Runs `codesign check`.
pub fn run(args: &CheckArgs) -> CliResult {
    let report = api::check(&CheckOptions {
        files: args.files.clone(),
    })?;
    let mut errors = Vec::new();
    for f in &report.files {
        let name = f.file.display().to_string();
        match &f.outcome {
            Err(e) => errors.push(one_line(&e.to_string())),
            Ok(c) => {
                for w in &c.warnings {
                    eprintln!("warning: {name}: {w}");
                }
                println!("{}", c.summary.line(&name));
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
