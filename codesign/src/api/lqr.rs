//! [`lqr`]: the LQR design of a problem (`codesign lqr`).

use serde::Serialize;

use super::{Error, ProblemInput};
use crate::control::{ControllerOrigin, LqrDesign};
use crate::problem::ProblemError;

/// Options of [`lqr`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LqrOptions {
    /// The problem, with an lqr `[controller]` (default: the embedded paper study).
    pub problem: ProblemInput,
}

impl LqrOptions {
    /// Checks the options (nothing to check before the problem is loaded).
    pub fn validate(&self) -> Result<(), Error> {
        Ok(())
    }
}

/// What [`lqr`] returns. Its serialisation is the document `codesign lqr --json` prints:
/// `{"K", "X", "closed_loop_eigenvalues", "equation", "ill_conditioned", "residual_rel",
/// "u0"}` (`u0`: the feed-forward, one per input).
#[derive(Debug, Clone)]
pub struct LqrReport {
    /// The problem's name.
    pub problem: String,
    /// The design: gain, Riccati solution, closed-loop eigenvalues, residual.
    pub design: LqrDesign,
    /// The feed-forward, one per input (zeros where the plant needs none).
    pub u0: Vec<f64>,
    /// Whether the plant has a feed-forward (a URDF robot's gravity torque).
    pub has_feedforward: bool,
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

impl LqrReport {
    fn eigenvalues(&self) -> Vec<[f64; 2]> {
        self.design
            .closed_loop_eigenvalues
            .iter()
            .map(|e| [e.re, e.im])
            .collect()
    }

    /// The readable form `codesign lqr` prints.
    pub fn to_text(&self) -> String {
        let d = &self.design;
        let mut s = format!(
            "LQR design for {} ({} equation)\n",
            self.problem,
            d.equation.name().to_uppercase()
        );
        s.push_str(&matrix_text("K", &d.k));
        if self.has_feedforward {
            let u0: Vec<String> = self.u0.iter().map(|v| format!("{v:.6}")).collect();
            s.push_str(&format!("feed-forward u0 = [{}]\n", u0.join(", ")));
        }
        s.push_str(&matrix_text("X", &d.x));
        s.push_str("closed-loop eigenvalues:\n");
        for e in self.eigenvalues() {
            s.push_str(&format!("  {:>12.6} {:+.6}i\n", e[0], e[1]));
        }
        s.push_str(&format!(
            "relative residual: {:.3e}{}\n",
            d.residual_rel,
            if d.ill_conditioned {
                "  (ill-conditioned: check the result)"
            } else {
                ""
            }
        ));
        s
    }
}

fn matrix_text(name: &str, m: &nalgebra::DMatrix<f64>) -> String {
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

impl Serialize for LqrReport {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let d = &self.design;
        serde_json::json!({
            "K": rows(&d.k),
            "X": rows(&d.x),
            "closed_loop_eigenvalues": self.eigenvalues(),
            "residual_rel": d.residual_rel,
            "equation": d.equation,
            "ill_conditioned": d.ill_conditioned,
            "u0": self.u0,
        })
        .serialize(s)
    }
}

/// Loads the problem and returns its controller's LQR design (designed at load).
pub fn lqr(options: &LqrOptions) -> Result<LqrReport, Error> {
    options.validate()?;
    let p = options.problem.load()?;
    let design = match &p.controller.origin {
        ControllerOrigin::Lqr(d) => (**d).clone(),
        ControllerOrigin::Given => {
            return Err(ProblemError {
                file: options.problem.source_name(),
                location: None,
                key: Some("controller.kind".into()),
                message:
                    "is \"gains\": there is no LQR to design (use kind = \"lqr\" with q and r)"
                        .into(),
            }
            .into());
        }
    };
    Ok(LqrReport {
        problem: p.name.clone(),
        design,
        u0: p.controller.u_ref.clone(),
        has_feedforward: p.plant.has_feedforward(),
    })
}
