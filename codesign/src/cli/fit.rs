//! `codesign fit DATA.csv`: classify one DoF's recorded or simulated trajectory.

/// Arguments of `codesign fit`.
#[derive(Debug, clap::Args)]
pub struct FitArgs {
    /// CSV file with a header row.
    pub data: std::path::PathBuf,
}

/// Runs `codesign fit`.
pub fn run(_args: &FitArgs) -> super::CliResult {
    Err(super::CliError::input("codesign fit: not built yet"))
}
