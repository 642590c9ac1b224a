//! `codesign init [PATH] [--force]`: writes a commented starter problem that runs as written.

use std::path::PathBuf;

use super::{CliError, CliResult};

/// The starter problem.
pub const STARTER: &str = include_str!("../../../problems/starter.toml");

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
    if args.path.exists() && !args.force {
        return Err(CliError::Input(format!(
            "{}: exists already (use --force to overwrite)",
            args.path.display()
        )));
    }
    crate::atomic::write(&args.path, STARTER.as_bytes())
        .map_err(|e| CliError::Internal(anyhow::anyhow!("{}: {e}", args.path.display())))?;
    println!(
        "wrote {} (run it with: codesign run {})",
        args.path.display(),
        args.path.display()
    );
    Ok(())
}
