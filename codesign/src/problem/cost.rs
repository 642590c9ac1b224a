//! `[cost]`: the weights of eq (6) and the settling rule.

use nalgebra::DMatrix;
use toml::Spanned;

use super::error::{ProblemError, Source};
use super::matrix::{Flat, matrix, number};
use super::simulation::state_index;
use super::spec::{CostSpec, MatrixSpec, SettleSpec};
use crate::cost::{Cost, SettleRule};
use crate::plant::Plant;

/// Builds the cost of eq (6).
pub fn build_cost(
    src: &Source<'_>,
    c: &CostSpec,
    plant: &Plant,
    x_eq: &[f64],
) -> Result<Cost, ProblemError> {
    let (n, m) = (plant.nx(), plant.nu());
    let gamma_x = weight(src, &c.state_weight, "cost.state_weight", n)?;
    let gamma_u = weight(src, &c.input_weight, "cost.input_weight", m)?;
    let eta = match &c.settle_weight {
        Some(x) => number(src, x, "cost.settle_weight", |x| x >= 0.0, ">= 0")?,
        None => 0.0,
    };
    let work_weight = match &c.work_weight {
        Some(x) => number(src, x, "cost.work_weight", |x| x >= 0.0, ">= 0")?,
        None => 0.0,
    };
    let settle = match &c.settle {
        Some(st) => Some(settle_rule(src, st, plant)?),
        None => None,
    };
    let reference = match &c.reference {
        Some(r) if r.get_ref().len() != n => {
            return Err(src.at(
                r.span(),
                "cost.reference",
                format!("has {} values, expected {n}", r.get_ref().len()),
            ));
        }
        Some(r) => r.get_ref().clone(),
        None => x_eq.to_vec(),
    };
    Ok(Cost {
        gamma_x,
        gamma_u,
        eta,
        settle,
        reference,
        horizon: c.horizon.as_ref().map(|h| *h.get_ref()).unwrap_or_default(),
        work_weight,
    })
}

/// A symmetric positive semidefinite `n x n` weight (default identity).
fn weight(
    src: &Source<'_>,
    spec: &Option<Spanned<MatrixSpec>>,
    key: &str,
    n: usize,
) -> Result<DMatrix<f64>, ProblemError> {
    let Some(s) = spec else {
        return Ok(DMatrix::identity(n, n));
    };
    let w = matrix(src, s, key, (Some(n), Some(n)), Flat::Diagonal)?;
    let scale = w.amax().max(1.0);
    let asym = (&w - w.transpose()).amax();
    let neg = w
        .symmetric_eigenvalues()
        .iter()
        .any(|e| *e < -1e-12 * scale);
    if asym > 1e-12 * scale || neg {
        return Err(src.at(
            s.span(),
            key,
            "expected a symmetric positive semidefinite weight",
        ));
    }
    Ok(w)
}

fn settle_rule(
    src: &Source<'_>,
    st: &SettleSpec,
    plant: &Plant,
) -> Result<SettleRule, ProblemError> {
    let states = match &st.states {
        Some(names) => names
            .get_ref()
            .iter()
            .map(|nm| state_index(src, plant, nm, names.span(), "cost.settle.states"))
            .collect::<Result<Vec<_>, _>>()?,
        None => Vec::new(),
    };
    let band = number(src, &st.band, "cost.settle.band", |x| x > 0.0, "> 0")?;
    Ok(SettleRule {
        states,
        band,
        relative: st.relative.unwrap_or(true),
    })
}
