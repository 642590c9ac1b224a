//! `kind = "state_space"`: `x' = A x + B u (+ E tau)` with named states and DoFs.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

use super::{check_angular, plant_err};
use crate::plant::state_space::StateSpaceDof;
use crate::plant::{Plant, StateSpace};
use crate::problem::error::{ProblemError, Source};
use crate::problem::matrix::{Flat, matrix};
use crate::problem::spec::MatrixSpec;

/// `[plant]` of a state-space plant.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateSpaceSpec {
    /// `"state_space"`.
    pub kind: Spanned<String>,
    /// State matrix A.
    pub a: Option<Spanned<MatrixSpec>>,
    /// Input matrix B.
    pub b: Option<Spanned<MatrixSpec>>,
    /// State names.
    pub states: Option<Spanned<Vec<String>>>,
    /// DoFs: name -> [position state, velocity state].
    pub dofs: Option<Spanned<BTreeMap<String, Vec<String>>>>,
    /// Generalised-force input vector per DoF.
    pub force_input: Option<BTreeMap<String, Spanned<Vec<f64>>>>,
    /// Names of the DoFs whose position is an angle.
    pub angular: Option<Spanned<Vec<String>>>,
    /// Equilibrium state (default zeros).
    pub equilibrium: Option<Spanned<Vec<f64>>>,
}

impl StateSpaceSpec {
    /// Builds the plant.
    pub fn build(&self, src: &Source<'_>) -> Result<Plant, ProblemError> {
        let a_spec = self.a.as_ref().ok_or_else(|| {
            src.key(
                "plant.a",
                "missing: a state_space plant needs the state matrix a",
            )
        })?;
        let a = matrix(src, a_spec, "plant.a", (None, None), Flat::Diagonal)?;
        let n = a.nrows();
        if a.ncols() != n {
            return Err(src.at(
                a_spec.span(),
                "plant.a",
                format!("is {n}x{}, expected a square matrix", a.ncols()),
            ));
        }
        let b_spec = self.b.as_ref().ok_or_else(|| {
            src.key(
                "plant.b",
                "missing: a state_space plant needs the input matrix b",
            )
        })?;
        let b = matrix(src, b_spec, "plant.b", (Some(n), None), Flat::Column)?;
        let states = self.states.as_ref().map(|s| s.get_ref().clone());
        let state_names: Vec<String> = states
            .clone()
            .unwrap_or_else(|| (1..=n).map(|i| format!("x{i}")).collect());
        let dofs = self.dofs(src, &state_names)?;
        let plant = Plant::StateSpace(
            StateSpace::new(a, b, states, dofs).map_err(|e| plant_err(src, self.kind.span(), e))?,
        );
        check_angular(src, &plant, &self.angular)?;
        Ok(plant)
    }

    fn dofs(
        &self,
        src: &Source<'_>,
        state_names: &[String],
    ) -> Result<Vec<StateSpaceDof>, ProblemError> {
        let angular: Vec<String> = self
            .angular
            .as_ref()
            .map(|a| a.get_ref().clone())
            .unwrap_or_default();
        let mut dofs = Vec::new();
        if let Some(d) = &self.dofs {
            for (name, pair) in d.get_ref() {
                let key = format!("plant.dofs.{name}");
                if pair.len() != 2 {
                    return Err(src.at(
                        d.span(),
                        &key,
                        "expected [position state, velocity state] (two state names)",
                    ));
                }
                let mut idx = [0usize; 2];
                for (j, sname) in pair.iter().enumerate() {
                    idx[j] = state_names.iter().position(|x| x == sname).ok_or_else(|| {
                        src.at(
                            d.span(),
                            &key,
                            format!(
                                "unknown state {sname:?} (states: {})",
                                state_names.join(", ")
                            ),
                        )
                    })?;
                }
                let force_input = self
                    .force_input
                    .as_ref()
                    .and_then(|f| f.get(name))
                    .map(|f| f.get_ref().clone());
                dofs.push(StateSpaceDof {
                    name: name.clone(),
                    position: idx[0],
                    velocity: idx[1],
                    force_input,
                    angular: angular.contains(name),
                });
            }
        }
        if let Some(fi) = &self.force_input {
            for (name, v) in fi {
                if !dofs.iter().any(|d| &d.name == name) {
                    return Err(src.at(
                        v.span(),
                        format!("plant.force_input.{name}"),
                        "names no DoF declared in plant.dofs",
                    ));
                }
            }
        }
        Ok(dofs)
    }
}
