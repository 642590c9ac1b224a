//! `codesign components [--library FILE] [--class CLASS [--angular]] [--json]`: the component
//! library (step 3), or the components ranked for a portrait class
//! ([`codesign::api::components`]).

use std::io::Write as _;
use std::path::PathBuf;

use codesign::api::{self, ComponentsOptions};
use codesign::fit::Family;

use crate::error::{CliError, CliResult};

/// Arguments of `codesign components`.
#[derive(Debug, clap::Args)]
pub struct ComponentsArgs {
    /// Extra component library (TOML): its components are added to the embedded library or
    /// replace ones of the same name.
    #[arg(long, value_name = "FILE")]
    pub library: Option<PathBuf>,
    /// Rank the components that can render this portrait class (spiral, centre, star, improper,
    /// node, saddle).
    #[arg(long, value_name = "CLASS", value_parser = parse_class)]
    pub class: Option<Family>,
    /// With --class: the DoF is angular (rank rotational components first; translational
    /// otherwise).
    #[arg(long, requires = "class")]
    pub angular: bool,
    /// Print JSON: {"components": [...]} or, with --class, {"class", "angular", "suggestions"}.
    #[arg(long)]
    pub json: bool,
}

/// Parses a class name (`spiral`, ...), listing the valid ones otherwise.
fn parse_class(s: &str) -> Result<Family, codesign::fit::family::UnknownFamily> {
    s.parse()
}

/// Writes the output in one piece; a closed pipe (`codesign components | head`) is not an error.
fn emit(text: &str) -> CliResult {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

/// Runs `codesign components`.
pub fn run(args: &ComponentsArgs) -> CliResult {
    let report = api::components(&ComponentsOptions {
        library: args.library.clone(),
        class: args.class,
        angular: args.angular,
    })?;
    for w in report.warnings() {
        eprintln!("warning: {w}");
    }
    if args.json {
        let mut s =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::Internal(e.into()))?;
        s.push('\n');
        emit(&s)
    } else {
        emit(&report.to_text())
    }
}
