//! `codesign linearise PROBLEM [--json]`: the plant of a problem file linearised at its
//! operating point (`A`, `B`, the feed-forward `u0` and the equilibrium state), for every plant
//! kind. The numbers come from [`crate::engine::linearisation`].

use std::path::PathBuf;

use super::{CliError, CliResult};
use crate::engine::{Linearised, linearisation};
use crate::problem;

/// Arguments of `codesign linearise`.
#[derive(Debug, clap::Args)]
pub struct LineariseArgs {
    /// Problem file (TOML) with a `[plant]` table.
    pub problem: PathBuf,
    /// Print JSON: {"states", "inputs", "a", "b", "u0", "operating_point"}.
    #[arg(long)]
    pub json: bool,
}

/// Runs `codesign linearise`.
pub fn run(args: &LineariseArgs) -> CliResult {
    let p = problem::load(&args.problem).map_err(|e| CliError::input(e.to_string()))?;
    let lin = linearisation(&p);
    if args.json {
        let text = serde_json::to_string_pretty(&lin).map_err(|e| CliError::Internal(e.into()))?;
        println!("{text}");
    } else {
        print!("{}", text(&p.name, p.plant.kind(), &lin));
    }
    Ok(())
}

/// The readable form: the operating point by state, `u0` by input, then `A` and `B` with
/// their rows and columns named.
pub fn text(name: &str, kind: &str, l: &Linearised) -> String {
    let mut s = format!(
        "linearisation of {name} ({kind} plant, {} states, {} inputs)\n",
        l.states.len(),
        l.inputs.len()
    );
    s.push_str("operating point:\n");
    let w = l.states.iter().map(String::len).max().unwrap_or(1);
    for (n, v) in l.states.iter().zip(&l.operating_point) {
        s.push_str(&format!("  {n:<w$} = {v:.6}\n"));
    }
    s.push_str("feed-forward u0:\n");
    let wi = l.inputs.iter().map(String::len).max().unwrap_or(1);
    for (n, v) in l.inputs.iter().zip(&l.u0) {
        s.push_str(&format!("  {n:<wi$} = {v:.6}\n"));
    }
    s.push_str(&matrix("A", &l.a, &l.states, &l.states));
    s.push_str(&matrix("B", &l.b, &l.states, &l.inputs));
    s
}

fn matrix(name: &str, m: &[Vec<f64>], rows: &[String], cols: &[String]) -> String {
    let w = rows.iter().map(String::len).max().unwrap_or(1);
    let mut s = format!("{name} ({}x{}):\n  {:<w$}", m.len(), cols.len(), "");
    for c in cols {
        s.push_str(&format!(" {:>12}", short(c)));
    }
    s.push('\n');
    for (r, row) in rows.iter().zip(m) {
        s.push_str(&format!("  {r:<w$}"));
        for v in row {
            s.push_str(&format!(" {v:>12.6}"));
        }
        s.push('\n');
    }
    s
}

/// A column header of at most 12 characters.
fn short(name: &str) -> String {
    if name.chars().count() <= 12 {
        name.to_string()
    } else {
        let tail: String = name
            .chars()
            .rev()
            .take(11)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        format!("~{tail}")
    }
}
