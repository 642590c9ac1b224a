//! `kind = "cart_pole"`: the nonlinear cart-pole of the paper's eqs (7)-(8).

use serde::Deserialize;
use toml::Spanned;

use super::plant_err;
use crate::plant::{CartPole, CartPoleParams, Plant};
use crate::problem::error::{ProblemError, Source};
use crate::problem::matrix::number;

/// `[plant]` of the nonlinear cart-pole (every key optional; defaults are Table 3's).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartPoleSpec {
    /// `"cart_pole"`.
    pub kind: Spanned<String>,
    /// Cart mass M (kg).
    pub cart_mass: Option<Spanned<f64>>,
    /// Pole mass m (kg).
    pub pole_mass: Option<Spanned<f64>>,
    /// Pivot to centre of mass l (m).
    pub length: Option<Spanned<f64>>,
    /// Pole inertia about its centre of mass (kg m^2).
    pub inertia: Option<Spanned<f64>>,
    /// Viscous cart friction (N s/m).
    pub cart_friction: Option<Spanned<f64>>,
    /// Viscous pivot friction (N m s/rad).
    pub pivot_friction: Option<Spanned<f64>>,
    /// Coulomb cart friction (N).
    pub cart_coulomb: Option<Spanned<f64>>,
    /// Coulomb pivot friction (N m).
    pub pivot_coulomb: Option<Spanned<f64>>,
    /// Gravity (m/s^2).
    pub gravity: Option<Spanned<f64>>,
    /// Cart force per unit of control input (N per unit, e.g. N/A), default 1.
    pub force_per_input: Option<Spanned<f64>>,
    /// Equilibrium state (default zeros: upright).
    pub equilibrium: Option<Spanned<Vec<f64>>>,
}

impl CartPoleSpec {
    /// Builds the plant.
    pub fn build(&self, src: &Source<'_>) -> Result<Plant, ProblemError> {
        let d = CartPoleParams::default();
        let get = |v: &Option<Spanned<f64>>, key: &str, def: f64| match v {
            Some(x) => number(src, x, key, |_| true, ""),
            None => Ok(def),
        };
        let params = CartPoleParams {
            cart_mass: get(&self.cart_mass, "plant.cart_mass", d.cart_mass)?,
            pole_mass: get(&self.pole_mass, "plant.pole_mass", d.pole_mass)?,
            length: get(&self.length, "plant.length", d.length)?,
            inertia: get(&self.inertia, "plant.inertia", d.inertia)?,
            cart_friction: get(&self.cart_friction, "plant.cart_friction", d.cart_friction)?,
            pivot_friction: get(
                &self.pivot_friction,
                "plant.pivot_friction",
                d.pivot_friction,
            )?,
            cart_coulomb: get(&self.cart_coulomb, "plant.cart_coulomb", d.cart_coulomb)?,
            pivot_coulomb: get(&self.pivot_coulomb, "plant.pivot_coulomb", d.pivot_coulomb)?,
            gravity: get(&self.gravity, "plant.gravity", d.gravity)?,
            coulomb_smoothing: d.coulomb_smoothing,
            force_per_input: get(
                &self.force_per_input,
                "plant.force_per_input",
                d.force_per_input,
            )?,
        };
        Ok(Plant::CartPole(
            CartPole::new(params).map_err(|e| plant_err(src, self.kind.span(), e))?,
        ))
    }
}
