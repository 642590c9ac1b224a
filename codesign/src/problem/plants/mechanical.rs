//! `kind = "mechanical"`: `M qdd + D qd + K q = B_u u + tau`, `n` DoFs, `2n` states.

use nalgebra::DMatrix;
use serde::Deserialize;
use toml::Spanned;

use super::{check_angular, plant_err};
use crate::plant::{Mechanical, Plant};
use crate::problem::error::{ProblemError, Source};
use crate::problem::matrix::{Flat, matrix};
use crate::problem::spec::MatrixSpec;

/// `[plant]` of a second-order mechanical plant.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MechanicalSpec {
    /// `"mechanical"`.
    pub kind: Spanned<String>,
    /// Mass matrix M.
    pub mass: Option<Spanned<MatrixSpec>>,
    /// Damping matrix D (default 0).
    pub damping: Option<Spanned<MatrixSpec>>,
    /// Stiffness matrix K (default 0).
    pub stiffness: Option<Spanned<MatrixSpec>>,
    /// Input matrix B_u (`n x m`).
    pub input: Option<Spanned<MatrixSpec>>,
    /// DoF names (default `q1`, `q2`, ...).
    pub dofs: Option<Spanned<Vec<String>>>,
    /// Names of the DoFs whose position is an angle.
    pub angular: Option<Spanned<Vec<String>>>,
    /// Equilibrium state (default zeros).
    pub equilibrium: Option<Spanned<Vec<f64>>>,
}

impl MechanicalSpec {
    /// Builds the plant.
    pub fn build(&self, src: &Source<'_>) -> Result<Plant, ProblemError> {
        let m_spec = self.mass.as_ref().ok_or_else(|| {
            src.key(
                "plant.mass",
                "missing: a mechanical plant needs the mass matrix",
            )
        })?;
        let mass = matrix(src, m_spec, "plant.mass", (None, None), Flat::Diagonal)?;
        let n = mass.nrows();
        if mass.ncols() != n {
            return Err(src.at(m_spec.span(), "plant.mass", "expected a square matrix"));
        }
        let sq = |v: &Option<Spanned<MatrixSpec>>, key: &str| match v {
            Some(m) => matrix(src, m, key, (Some(n), Some(n)), Flat::Diagonal),
            None => Ok(DMatrix::zeros(n, n)),
        };
        let damping = sq(&self.damping, "plant.damping")?;
        let stiffness = sq(&self.stiffness, "plant.stiffness")?;
        let i_spec = self.input.as_ref().ok_or_else(|| {
            src.key(
                "plant.input",
                "missing: a mechanical plant needs the input matrix (n x m)",
            )
        })?;
        let input = matrix(src, i_spec, "plant.input", (Some(n), None), Flat::Column)?;
        let names = self.dofs.as_ref().map(|d| d.get_ref().clone());
        let angular: Vec<String> = self
            .angular
            .as_ref()
            .map(|a| a.get_ref().clone())
            .unwrap_or_default();
        let ang: Vec<bool> = match &names {
            Some(nm) => nm.iter().map(|s| angular.contains(s)).collect(),
            None => (1..=n)
                .map(|i| angular.contains(&format!("q{i}")))
                .collect(),
        };
        let plant = Plant::Mechanical(
            Mechanical::new(mass, damping, stiffness, input, names, ang)
                .map_err(|e| plant_err(src, m_spec.span(), e))?,
        );
        check_angular(src, &plant, &self.angular)?;
        Ok(plant)
    }
}
