//! The `codesign` command-line tool: a thin layer over the `codesign` library. Each subcommand
//! (one file each) parses its arguments (clap), turns them into the library's options struct,
//! makes one call of [`codesign::api`] and prints the result. Errors the user can fix (bad
//! files, bad arguments) exit with code 2, others with 1; a batch shard whose combinations wait
//! for other shards exits with 3 ([`error::CliError`]).

mod batch;
mod check;
mod components;
mod error;
mod fit;
mod init;
mod linearise;
mod lqr;
mod merge;
mod progress;
mod run;
mod slurm_script;

use clap::{Parser, Subcommand};
use error::CliError;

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
    Fit(fit::FitArgs),
    /// Design the LQR of a problem file: gain K, Riccati solution X, closed-loop eigenvalues.
    Lqr(lqr::LqrArgs),
    /// Linearise a problem's plant at its operating point: A, B, the feed-forward u0.
    Linearise(linearise::LineariseArgs),
    /// Run the whole method on a problem file (default: the paper's simulation study).
    Run(run::RunArgs),
    /// The component library (step 3), or the components ranked for a portrait class.
    Components(components::ComponentsArgs),
    /// Validate problem files without simulating.
    Check(check::CheckArgs),
    /// Write a commented starter problem file.
    Init(init::InitArgs),
    /// Run many problems and their [batch] variants, resumably, optionally one shard of N.
    Batch(batch::BatchArgs),
    /// Check the shards of a batch folder and write its summary.json and summary.csv.
    Merge(merge::MergeArgs),
    /// Print the shards of a batch folder that have no result (a SLURM --array= list).
    Missing(merge::MissingArgs),
    /// Print a bash script that runs a sharded batch as a SLURM job array, then merges it.
    SlurmScript(slurm_script::SlurmScriptArgs),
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
        Command::Fit(a) => fit::run(a),
        Command::Lqr(a) => lqr::run(a),
        Command::Linearise(a) => linearise::run(a),
        Command::Run(a) => run::run(a),
        Command::Components(a) => components::run(a),
        Command::Check(a) => check::run(a),
        Command::Init(a) => init::run(a),
        Command::Batch(a) => batch::run(a),
        Command::Merge(a) => merge::run_merge(a),
        Command::Missing(a) => merge::run_missing(a),
        Command::SlurmScript(a) => slurm_script::run(a),
    };
    if let Err(e) = result {
        let code = e.exit_code();
        match &e {
            CliError::Input(m) => eprintln!("error: {m}"),
            CliError::Internal(err) => eprintln!("error: {err:#}"),
            CliError::Incomplete(m) => eprintln!("{m}"),
        }
        std::process::exit(code);
    }
}
