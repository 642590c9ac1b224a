//! `[plant]`: one spec struct and one builder per plant kind.
//!
//! The table is read in two steps: its `kind` first, then the whole table into that kind's
//! struct, which denies unknown keys (so a key of another kind is reported as unknown, with the
//! keys this kind accepts). Adding a plant kind is one file here (its spec and `build`), one
//! variant of [`PlantSpec`] and one arm in [`parse_plant`] and [`PlantSpec::build`].

mod cart_pole;
mod mechanical;
mod state_space;
mod urdf;

use std::path::Path;

use serde::de::{DeserializeOwned, IntoDeserializer};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

pub use cart_pole::CartPoleSpec;
pub use mechanical::MechanicalSpec;
pub use state_space::StateSpaceSpec;
pub use urdf::{UrdfSpec, add_position_limits};

use super::error::{ProblemError, Source};
use crate::plant::{Plant, PlantError};

/// The plant kinds a problem file may name, as written there.
pub const KINDS: &[&str] = &["state_space", "mechanical", "cart_pole", "urdf"];

/// A parsed `[plant]` table, by kind.
#[derive(Debug, Clone)]
pub enum PlantSpec {
    /// `kind = "state_space"`.
    StateSpace(StateSpaceSpec),
    /// `kind = "mechanical"`.
    Mechanical(MechanicalSpec),
    /// `kind = "cart_pole"`.
    CartPole(CartPoleSpec),
    /// `kind = "urdf"`.
    Urdf(UrdfSpec),
}

/// A located error from a toml deserialisation error.
pub(crate) fn toml_error(src: &Source<'_>, e: &toml::de::Error) -> ProblemError {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => ProblemError {
            file: src.name.to_string(),
            location: Some(src.line_col(span.start)),
            key: src.key_path_at(span.start),
            message: msg,
        },
        None => src.file(msg),
    }
}

/// The kind's struct from the table; a key of no field of it is reported as not a key of this
/// kind of plant.
fn typed<T: DeserializeOwned>(
    src: &Source<'_>,
    kind: &str,
    v: Spanned<DeValue<'_>>,
) -> Result<T, ProblemError> {
    T::deserialize(v.into_deserializer()).map_err(|e| {
        let mut err = toml_error(src, &e);
        if let Some(rest) = err.message.strip_prefix("unknown field ") {
            err.message = format!("is not a key of a {kind} plant (unknown field {rest})");
        }
        err
    })
}

/// Reads the `[plant]` table of a problem file into its kind's spec.
pub fn parse_plant(src: &Source<'_>) -> Result<PlantSpec, ProblemError> {
    let doc = DeTable::parse(src.text).map_err(|e| toml_error(src, &e))?;
    let (_, plant) = doc
        .into_inner()
        .into_iter()
        .find(|(k, _)| k.get_ref() == "plant")
        .ok_or_else(|| src.key("plant", "missing: a problem needs a [plant] table"))?;
    let span = plant.span();
    let kind = match plant.get_ref() {
        DeValue::Table(t) => t
            .iter()
            .find(|(k, _)| k.get_ref() == "kind")
            .map(|(_, v)| (v.get_ref().as_str().map(str::to_string), v.span())),
        _ => return Err(src.at(span, "plant", "expected a table")),
    };
    let (kind, kspan) = match kind {
        Some((Some(k), s)) => (k, s),
        Some((None, s)) => return Err(src.at(s, "plant.kind", "expected a string")),
        None => {
            return Err(src.at(
                span,
                "plant.kind",
                format!("missing: expected one of {}", KINDS.join(", ")),
            ));
        }
    };
    Ok(match kind.as_str() {
        "state_space" => PlantSpec::StateSpace(typed(src, &kind, plant)?),
        "mechanical" => PlantSpec::Mechanical(typed(src, &kind, plant)?),
        "cart_pole" => PlantSpec::CartPole(typed(src, &kind, plant)?),
        "urdf" => PlantSpec::Urdf(typed(src, &kind, plant)?),
        other => {
            return Err(src.at(
                kspan,
                "plant.kind",
                format!(
                    "unknown plant kind {other:?}: expected one of {}",
                    KINDS.join(", ")
                ),
            ));
        }
    })
}

impl PlantSpec {
    /// Builds the plant and its equilibrium; `dir` resolves files the plant refers to.
    pub fn build(
        &self,
        src: &Source<'_>,
        dir: Option<&Path>,
    ) -> Result<(Plant, Vec<f64>), ProblemError> {
        // every kind but urdf accepts `equilibrium` (serde's `flatten` cannot be combined
        // with `deny_unknown_fields`, so each struct declares it); a robot's is its
        // operating point
        let none = None;
        let (plant, eq, kind) = match self {
            PlantSpec::StateSpace(s) => (s.build(src)?, &s.equilibrium, &s.kind),
            PlantSpec::Mechanical(s) => (s.build(src)?, &s.equilibrium, &s.kind),
            PlantSpec::CartPole(s) => (s.build(src)?, &s.equilibrium, &s.kind),
            PlantSpec::Urdf(s) => (s.build(src, dir)?, &none, &s.kind),
        };
        check_size(src, &plant, kind)?;
        let x_eq = equilibrium(src, &plant, eq)?;
        Ok((plant, x_eq))
    }
}

/// A plant past [`crate::plant::MAX_STATES`] or [`crate::plant::MAX_INPUTS`] is refused at load, located at its `kind`.
fn check_size(src: &Source<'_>, plant: &Plant, kind: &Spanned<String>) -> Result<(), ProblemError> {
    let Err(e) = plant.check_size() else {
        return Ok(());
    };
    let hint = match plant {
        Plant::Urdf(_) => {
            " (freeze joints with `locked = { joint = value }`, or actuate fewer with `actuated`)"
        }
        _ => "",
    };
    Err(src.at(kind.span(), "plant", format!("{e}{hint}")))
}

fn equilibrium(
    src: &Source<'_>,
    plant: &Plant,
    eq: &Option<Spanned<Vec<f64>>>,
) -> Result<Vec<f64>, ProblemError> {
    let n = plant.nx();
    match eq {
        Some(e) => {
            let v = e.get_ref();
            if v.len() != n {
                return Err(src.at(
                    e.span(),
                    "plant.equilibrium",
                    format!("has {} values, expected {n}", v.len()),
                ));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(src.at(e.span(), "plant.equilibrium", "expected finite values"));
            }
            Ok(v.clone())
        }
        None => Ok(plant.default_equilibrium()),
    }
}

/// Checks that every name in `plant.angular` is a DoF.
pub(crate) fn check_angular(
    src: &Source<'_>,
    plant: &Plant,
    angular: &Option<Spanned<Vec<String>>>,
) -> Result<(), ProblemError> {
    if let Some(a) = angular {
        for name in a.get_ref() {
            if plant.dof_index(name).is_none() {
                return Err(src.at(a.span(), "plant.angular", format!("unknown DoF {name:?}")));
            }
        }
    }
    Ok(())
}

/// A located error from a plant constructor's error.
pub(crate) fn plant_err(
    src: &Source<'_>,
    span: std::ops::Range<usize>,
    e: PlantError,
) -> ProblemError {
    let (key, msg) = match &e {
        PlantError::Shape {
            what,
            expected,
            got,
        } => (what.clone(), format!("expected {expected}, got {got}")),
        PlantError::NonFinite { what } => (what.clone(), "contains a non-finite value".into()),
        PlantError::MassNotPositiveDefinite { what } => {
            (what.clone(), "must be symmetric positive definite".into())
        }
        PlantError::Parameter { what, message } | PlantError::Name { what, message } => {
            (what.clone(), message.clone())
        }
        PlantError::TooLarge { .. } => ("plant".into(), e.to_string()),
    };
    src.at(span, key, msg)
}
