//! The `codesign` command-line tool: a thin layer over the `codesign` library.

use clap::{Parser, Subcommand};
use codesign::cli::{self, CliError};

#[derive(Parser)]
#[command(name = "codesign", version, about = "Control co-design by phase portraits")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Classify one DoF's trajectory from a CSV file (steps 1-2).
    Fit(cli::fit::FitArgs),
}

fn main() {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // clap prints help/version with exit 0 and usage errors with exit 2.
            e.exit();
        }
    };
    let result = match &cli.command {
        Command::Fit(a) => cli::fit::run(a),
    };
    if let Err(e) = result {
        let code = e.exit_code();
        match &e {
            CliError::Input(m) => eprintln!("error: {m}"),
            CliError::Internal(err) => eprintln!("error: {err:#}"),
        }
        std::process::exit(code);
    }
}
