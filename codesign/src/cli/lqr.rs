//! `codesign lqr PROBLEM.toml [--json]`: the LQR design of a problem file.

use std::path::PathBuf;

use serde_json::json;

use super::{CliError, CliResult};
use crate::control::ControllerOrigin;
use crate::problem;

/// Arguments of `codesign lqr`.
#[derive(Debug, clap::Args)]
pub struct LqrArgs {
    /// Problem file (TOML) with `[plant]` and an lqr `[controller]`.
    pub problem: PathBuf,
    /// Print JSON: {"K", "X", "closed_loop_eigenvalues", "residual_rel", "equation",
    /// "ill_conditioned", "u0"} (`u0`: the feed-forward, one per input).
    #[arg(long)]
    pub json: bool,
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn fmt_matrix(name: &str, m: &nalgebra::DMatrix<f64>) -> String {
    let mut s = format!("{name} ({}x{}):\n", m.nrows(), m.ncols());
    for i in 0..m.nrows() {
        s.push_str("  [");
        for j in 0..m.ncols() {
            s.push_str(&format!(" {:>12.6}", m[(i, j)]));
        }
        s.push_str(" ]\n");
    }
    s
}

/// Runs `codesign lqr`.
pub fn run(args: &LqrArgs) -> CliResult {
    let p = problem::load(&args.problem).map_err(|e| CliError::input(e.to_string()))?;
    let design = match &p.controller.origin {
        ControllerOrigin::Lqr(d) => d,
        ControllerOrigin::Given => {
            return Err(CliError::Input(format!(
                "{}: controller.kind: is \"gains\": there is no LQR to design (use kind = \"lqr\" with q and r)",
                args.problem.display()
            )));
        }
    };
    let ev: Vec<[f64; 2]> = design
        .closed_loop_eigenvalues
        .iter()
        .map(|e| [e.re, e.im])
        .collect();
    if args.json {
        let doc = json!({
            "K": rows(&design.k),
            "X": rows(&design.x),
            "closed_loop_eigenvalues": ev,
            "residual_rel": design.residual_rel,
            "equation": design.equation,
            "ill_conditioned": design.ill_conditioned,
            "u0": p.controller.u_ref,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).map_err(|e| CliError::Internal(e.into()))?
        );
        return Ok(());
    }
    println!(
        "LQR design for {} ({} equation)",
        p.name,
        design.equation.name().to_uppercase()
    );
    print!("{}", fmt_matrix("K", &design.k));
    if p.plant.has_feedforward() {
        let u0: Vec<String> = p
            .controller
            .u_ref
            .iter()
            .map(|v| format!("{v:.6}"))
            .collect();
        println!("feed-forward u0 = [{}]", u0.join(", "));
    }
    print!("{}", fmt_matrix("X", &design.x));
    println!("closed-loop eigenvalues:");
    for e in &ev {
        println!("  {:>12.6} {:+.6}i", e[0], e[1]);
    }
    println!(
        "relative residual: {:.3e}{}",
        design.residual_rel,
        if design.ill_conditioned {
            "  (ill-conditioned: check the result)"
        } else {
            ""
        }
    );
    Ok(())
}
