//! `codesign run [PROBLEM.toml] [--out DIR] [--json] [--jobs N] [--quiet]`: the whole method on
//! a problem file (the embedded paper simulation study by default), a readable summary, and the
//! report folder (report.md, result.json, CSV, SVG figures), written atomically.

use std::path::PathBuf;

use codesign::api::{self, ProblemInput, ReportDir, RunOptions};
use codesign::report::render_summary;
use codesign::study::Stage;

use crate::error::{CliError, CliResult};
use crate::progress::Progress;

/// Arguments of `codesign run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Problem file (TOML); without it, the embedded paper simulation study.
    pub problem: Option<PathBuf>,
    /// Output folder for report.md, result.json, CSV and figures (default: out/ and the problem
    /// name as a safe folder name: ASCII letters, digits, -, _ and . kept, others and leading
    /// dots replaced by _).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the result document as JSON instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Do not write the report folder.
    #[arg(long)]
    pub no_write: bool,
    /// Keep simulations in this folder across runs (content-hash keyed): a rerun that changes
    /// only the cost or fit settings re-uses them.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Stop after this stage (simulate, portrait, fit, classify, suggest, optimise, verify,
    /// report); before `report` no files are written.
    #[arg(long, value_enum, default_value = "report")]
    pub until: StageArg,
}

/// A stage as `--until` takes it.
#[derive(Debug, Clone, Copy)]
pub struct StageArg(pub Stage);

impl clap::ValueEnum for StageArg {
    fn value_variants<'a>() -> &'a [Self] {
        const ALL: [StageArg; 8] = [
            StageArg(Stage::ALL[0]),
            StageArg(Stage::ALL[1]),
            StageArg(Stage::ALL[2]),
            StageArg(Stage::ALL[3]),
            StageArg(Stage::ALL[4]),
            StageArg(Stage::ALL[5]),
            StageArg(Stage::ALL[6]),
            StageArg(Stage::ALL[7]),
        ];
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()).help(self.0.about()))
    }
}

impl RunArgs {
    /// The library's options.
    fn options(&self) -> RunOptions {
        RunOptions {
            problem: match &self.problem {
                Some(p) => ProblemInput::File(p.clone()),
                None => ProblemInput::Embedded,
            },
            jobs: self.jobs,
            report: match (&self.out, self.no_write) {
                (_, true) => ReportDir::None,
                (Some(d), false) => ReportDir::At(d.clone()),
                (None, false) => ReportDir::Default,
            },
            cache: self.cache.clone(),
            until: self.until.0,
        }
    }
}

/// Runs `codesign run`.
pub fn run(args: &RunArgs) -> CliResult {
    let progress = Progress::new(!args.quiet && !args.json);
    let out = api::run(&args.options(), &progress)?;
    drop(progress);
    if out.cache_write_failures > 0
        && let Some(dir) = &args.cache
    {
        eprintln!(
            "warning: --cache: {} simulation records could not be written to {} (a later run \
             simulates them again)",
            out.cache_write_failures,
            dir.display()
        );
    }
    if let Some(dir) = &out.report_dir
        && !args.json
        && !args.quiet
    {
        eprintln!("report written to {}", dir.display());
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&out.result).map_err(|e| CliError::Internal(e.into()))?
        );
    } else {
        print!("{}", render_summary(&out.result));
    }
    Ok(())
}
