//! `codesign init [PATH] [--force]`: writes a commented starter problem that runs as written
//! ([`codesign::api::init`]).

use std::path::PathBuf;

use codesign::api::{self, InitOptions};

use crate::error::CliResult;

/// Arguments of `codesign init`.
#[derive(Debug, clap::Args)]
pub struct InitArgs {
    /// Where to write the file (default `problem.toml`).
    #[arg(default_value = "problem.toml")]
    pub path: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// Runs `codesign init`.
pub fn run(args: &InitArgs) -> CliResult {
    let path = api::init(&InitOptions {
        path: args.path.clone(),
        force: args.force,
    })?;
    println!(
        "wrote {} (run it with: codesign run {})",
        path.display(),
        path.display()
    );
    Ok(())
}
