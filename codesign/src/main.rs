//! The `codesign` command-line tool: a thin layer over the `codesign` library.

use clap::{Parser, Subcommand};
use codesign::cli::{self, CliError};

#[derive(Parser)]
#[command(
    name = "codesign",
    version,
    about = "Control co-design by phase portraits"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Classify one DoF's trajectory from a CSV file (steps 1-2).
    Fit(cli::fit::FitArgs),
    /// Design the LQR of a problem file: gain K, Riccati solution X, closed-loop eigenvalues.
    Lqr(cli::lqr::LqrArgs),
    /// Linearise a problem's plant at its operating point: A, B, the feed-forward u0.
    Linearise(cli::linearise::LineariseArgs),
    /// Run the whole method on a problem file (default: the paper's simulation study).
    Run(cli::run::RunArgs),
    /// The component library (step 3), or the components ranked for a portrait class.
    Components(cli::components::ComponentsArgs),
    /// Validate problem files without simulating.
    Check(cli::check::CheckArgs),
    /// Write a commented starter problem file.
    Init(cli::init::InitArgs),
    /// Run many problems and their [batch] variants, resumably, optionally one shard of N.
    Batch(cli::batch::BatchArgs),
    /// Check the shards of a batch folder and write its summary.json and summary.csv.
    Merge(cli::merge::MergeArgs),
    /// Print the shards of a batch folder that have no result (a SLURM --array= list).
    Missing(cli::merge::MissingArgs),
    /// Print a bash script that runs a sharded batch as a SLURM job array, then merges it.
    SlurmScript(cli::slurm_script::SlurmScriptArgs),
}

fn main() {
    // Behave like other command-line tools when the reader of our output goes away
    // (`codesign lqr f.toml | head`): end quietly on SIGPIPE instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // clap prints help/version with exit 0 and usage errors with exit 2.
            e.exit();
        }
    };
    let result = match &cli.command {
        Command::Fit(a) => cli::fit::run(a),
        Command::Lqr(a) => cli::lqr::run(a),
        Command::Linearise(a) => cli::linearise::run(a),
        Command::Run(a) => cli::run::run(a),
        Command::Components(a) => cli::components::run(a),
        Command::Check(a) => cli::check::run(a),
        Command::Init(a) => cli::init::run(a),
        Command::Batch(a) => cli::batch::run(a),
        Command::Merge(a) => cli::merge::run_merge(a),
        Command::Missing(a) => cli::merge::run_missing(a),
        Command::SlurmScript(a) => cli::slurm_script::run(a),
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
