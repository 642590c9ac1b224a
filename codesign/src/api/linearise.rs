//! [`linearise`]: a problem's plant linearised at its operating point (`codesign linearise`):
//! `A`, `B`, the feed-forward `u0` and the equilibrium state, for every plant kind; the numbers
//! come from [`crate::engine::linearisation`].

use serde::Serialize;

use super::{Error, ProblemInput};
use crate::engine::{Linearised, linearisation};

/// Options of [`linearise`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LineariseOptions {
    /// The problem, with a `[plant]` table (default: the embedded paper study).
    pub problem: ProblemInput,
}

impl LineariseOptions {
    /// Checks the options (nothing to check before the problem is loaded).
    pub fn validate(&self) -> Result<(), Error> {
        Ok(())
    }
}

/// What [`linearise`] returns. Its serialisation is the document `codesign linearise --json`
/// prints: the [`Linearised`] fields `{"states", "inputs", "a", "b", "u0",
/// "operating_point"}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineariseReport {
    /// The problem's name.
    #[serde(skip)]
    pub problem: String,
    /// The plant's kind.
    #[serde(skip)]
    pub kind: &'static str,
    /// The linearisation.
    #[serde(flatten)]
    pub linearisation: Linearised,
}

/// Loads the problem and linearises its plant.
pub fn linearise(options: &LineariseOptions) -> Result<LineariseReport, Error> {
    options.validate()?;
    let p = options.problem.load()?;
    Ok(LineariseReport {
        linearisation: linearisation(&p),
        problem: p.name,
        kind: p.plant.kind(),
    })
}

impl LineariseReport {
    /// The readable form: the operating point by state, `u0` by input, then `A` and `B` with
    /// their rows and columns named.
    pub fn to_text(&self) -> String {
        let l = &self.linearisation;
        let mut s = format!(
            "linearisation of {} ({} plant, {} states, {} inputs)\n",
            self.problem,
            self.kind,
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
