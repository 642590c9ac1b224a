//! The component library: step 3 of the method ("physical equivalent").
//!
//! The paper maps a phase-portrait class to a physical component by hand (section II-C: a spiral
//! or centre asks for an elastic potential at the joint, i.e. a spring or a magnet) and asks for
//! "a library" as future work. This module is that library: each [`Component`] names a physical
//! element, its [`Domain`], the [`ForceLaw`] it applies at a DoF, its tunable magnitudes
//! ([`ComponentParam`]: unit, default, bounds, and the law field each sets), and the classes of
//! Table 1 it can render, primary class first.
//!
//! - The default library is data, not code: `codesign/components.toml`, embedded in the binary
//!   ([`Library::embedded`]). A user file in the same format adds components or replaces ones of
//!   the same name ([`Library::from_toml`], [`Library::load`], [`Library::extend`]).
//! - [`Component::force_law`] turns parameter values into the law the simulator applies (step 4
//!   tunes them).
//! - [`Library::rank`] orders the candidates for a class at a DoF ([`Suggestion`]).
//!
//! ```
//! use codesign::components::Library;
//! use codesign::component_law::ForceLaw;
//! use codesign::fit::Family;
//!
//! let lib = Library::embedded();
//! let best = &lib.rank(Family::Spiral, true)[0];
//! assert_eq!(best.component, "torsional_spring");
//! let law = lib.get("torsional_spring").unwrap().force_law(&[("k".into(), 9.0)]).unwrap();
//! assert_eq!(law, ForceLaw::Linear { k: 9.0, c: 0.0, q0: 0.0 });
//! ```

mod library;
mod rank;

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::component_law::ForceLaw;
use crate::fit::Family;

pub use library::Library;
pub use rank::Suggestion;

/// The physical domain of a component: what the DoF's coordinate `q` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Domain {
    /// `q` is an angle (rad), the force is a torque (N m).
    Rotational,
    /// `q` is a length (m), the force is a force (N).
    Translational,
    /// Force-voltage analogue: `q` is a charge (C), `qd` a current (A), the force a voltage (V).
    Electrical,
}

impl Domain {
    /// All domains.
    pub const ALL: [Domain; 3] = [
        Domain::Rotational,
        Domain::Translational,
        Domain::Electrical,
    ];

    /// The snake-case name (as in files and JSON).
    pub fn name(self) -> &'static str {
        match self {
            Domain::Rotational => "rotational",
            Domain::Translational => "translational",
            Domain::Electrical => "electrical",
        }
    }

    /// The mechanical domain of a DoF: rotational for an angular DoF, translational otherwise.
    pub fn of_dof(angular: bool) -> Domain {
        if angular {
            Domain::Rotational
        } else {
            Domain::Translational
        }
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which [`ForceLaw`] a component applies (the law's tag in files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// [`ForceLaw::Linear`]: `F = -k (q - q0) - c qd`.
    Linear,
    /// [`ForceLaw::Duffing`]: `F = -k q - k3 q^3 - c qd`.
    Duffing,
    /// [`ForceLaw::Magnet`]: `F = -polarity f_max 2u / (1 + u^2)`, `u = (q - q0) / d`.
    Magnet,
}

impl LawKind {
    /// All law kinds.
    pub const ALL: [LawKind; 3] = [LawKind::Linear, LawKind::Duffing, LawKind::Magnet];

    /// The snake-case name (as in files and JSON).
    pub fn name(self) -> &'static str {
        match self {
            LawKind::Linear => "linear",
            LawKind::Duffing => "duffing",
            LawKind::Magnet => "magnet",
        }
    }

    /// The law's fields, in the order of the [`ForceLaw`] variant.
    pub fn fields(self) -> &'static [&'static str] {
        match self {
            LawKind::Linear => &["k", "c", "q0"],
            LawKind::Duffing => &["k", "k3", "c"],
            LawKind::Magnet => &["f_max", "d", "q0", "polarity"],
        }
    }

    /// The law with the given field values; a field not in `values` is 0.
    fn build(self, values: &BTreeMap<&str, f64>) -> ForceLaw {
        let v = |f: &str| values.get(f).copied().unwrap_or(0.0);
        match self {
            LawKind::Linear => ForceLaw::Linear {
                k: v("k"),
                c: v("c"),
                q0: v("q0"),
            },
            LawKind::Duffing => ForceLaw::Duffing {
                k: v("k"),
                k3: v("k3"),
                c: v("c"),
            },
            LawKind::Magnet => ForceLaw::Magnet {
                f_max: v("f_max"),
                d: v("d"),
                q0: v("q0"),
                polarity: v("polarity"),
            },
        }
    }
}

impl fmt::Display for LawKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A tunable magnitude of a component (step 4 searches over it).
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentParam {
    /// Name (unique within the component; what problem files and [`Component::force_law`] use).
    pub name: String,
    /// Physical unit of the value, e.g. `N m/rad`.
    pub unit: String,
    /// A typical magnitude, inside `bounds`.
    pub default: f64,
    /// Admissible values `(lo, hi)`, `lo < hi`, inclusive.
    pub bounds: (f64, f64),
    /// The [`ForceLaw`] field the value sets.
    pub field: String,
    /// The law field is `scale * value` (e.g. `-1` for a negative-stiffness magnitude).
    pub scale: f64,
}

impl ComponentParam {
    /// Whether `value` is finite and inside the bounds (inclusive).
    pub fn admits(&self, value: f64) -> bool {
        value.is_finite() && value >= self.bounds.0 && value <= self.bounds.1
    }
}

/// A validated component of the library (built by [`Library::from_toml`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    name: String,
    domain: Domain,
    description: String,
    law: LawKind,
    energy: String,
    fixed: Vec<(String, f64)>,
    params: Vec<ComponentParam>,
    classes: Vec<Family>,
    source: String,
}

impl Component {
    /// Unique name in the library.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Physical domain.
    pub fn domain(&self) -> Domain {
        self.domain
    }

    /// One-line description.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The force law it applies.
    pub fn law(&self) -> LawKind {
        self.law
    }

    /// The energy form it adds at the DoF (section II-C), as text.
    pub fn energy(&self) -> &str {
        &self.energy
    }

    /// Law fields held constant, in the law's field order.
    pub fn fixed(&self) -> &[(String, f64)] {
        &self.fixed
    }

    /// Tunable parameters, in file order.
    pub fn params(&self) -> &[ComponentParam] {
        &self.params
    }

    /// A tunable parameter by name.
    pub fn param(&self, name: &str) -> Option<&ComponentParam> {
        self.params.iter().find(|p| p.name == name)
    }

    /// The portrait classes it can render, primary first (never empty).
    pub fn classes(&self) -> &[Family] {
        &self.classes
    }

    /// The primary class (the first listed).
    pub fn primary_class(&self) -> Family {
        self.classes[0]
    }

    /// Whether it can render `class`.
    pub fn renders(&self, class: Family) -> bool {
        self.classes.contains(&class)
    }

    /// The file the component was loaded from (`<embedded>` for the default library).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The force law for the given parameter values; parameters not given take their defaults.
    ///
    /// Errors: a name that is not one of the component's parameters, a name given twice, and a
    /// value that is not finite or lies outside the parameter's bounds.
    pub fn force_law(&self, values: &[(String, f64)]) -> Result<ForceLaw, ComponentError> {
        for (i, (name, value)) in values.iter().enumerate() {
            let Some(p) = self.param(name) else {
                return Err(ComponentError::UnknownParameter {
                    component: self.name.clone(),
                    parameter: name.clone(),
                    known: self
                        .params
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            };
            if values[..i].iter().any(|(n, _)| n == name) {
                return Err(self.value_error(name, *value, "is given more than once".into()));
            }
            if !p.admits(*value) {
                let msg = if value.is_finite() {
                    format!(
                        "value {value} is outside its bounds [{}, {}] {}",
                        p.bounds.0, p.bounds.1, p.unit
                    )
                } else {
                    format!("value {value} is not finite")
                };
                return Err(self.value_error(name, *value, msg));
            }
        }
        Ok(self.law_with(|p| {
            values
                .iter()
                .find(|(n, _)| *n == p.name)
                .map_or(p.default, |(_, v)| *v)
        }))
    }

    /// The force law with every parameter at its default.
    pub fn default_law(&self) -> ForceLaw {
        self.law_with(|p| p.default)
    }

    /// The law with each parameter's value from `value` (already checked against its bounds).
    fn law_with(&self, value: impl Fn(&ComponentParam) -> f64) -> ForceLaw {
        let mut fields: BTreeMap<&str, f64> =
            self.fixed.iter().map(|(f, v)| (f.as_str(), *v)).collect();
        for p in &self.params {
            fields.insert(p.field.as_str(), p.scale * value(p));
        }
        self.law.build(&fields)
    }

    fn value_error(&self, parameter: &str, value: f64, message: String) -> ComponentError {
        ComponentError::Value {
            component: self.name.clone(),
            parameter: parameter.to_string(),
            value,
            message,
        }
    }
}

/// An error in a component library file, or in parameter values given to a component.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ComponentError {
    /// The file cannot be read or is not UTF-8 text.
    #[error("{file}: cannot read the component library: {message}")]
    Read {
        /// File name as given.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// TOML syntax or type error: a malformed file, an unknown key, a wrong type, an unknown
    /// domain, law or class.
    #[error("{file}{}: {}{message}", location.map(|(l, c)| format!(":{l}:{c}")).unwrap_or_default(), key.as_ref().map(|k| format!("{k}: ")).unwrap_or_default())]
    Syntax {
        /// File name as given.
        file: String,
        /// 1-based line and column, when known.
        location: Option<(usize, usize)>,
        /// Key path (`component[2].parameter[0].bounds`), when known.
        key: Option<String>,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A component breaks a rule of the library format.
    #[error("{file}: {}{key}: {message}", index.map(|i| format!("component[{i}] {:?}: ", component.as_deref().unwrap_or(""))).unwrap_or_default())]
    Invalid {
        /// File name as given.
        file: String,
        /// 0-based index of the `[[component]]` table, if the error is about one.
        index: Option<usize>,
        /// Its name.
        component: Option<String>,
        /// The key (`parameter k: bounds`, `fixed.polarity`, `classes`).
        key: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// [`Component::force_law`] was given a name that is not one of the component's parameters.
    #[error("component {component:?}: unknown parameter {parameter:?} (its parameters: {known})")]
    UnknownParameter {
        /// Component name.
        component: String,
        /// The unknown name.
        parameter: String,
        /// The component's parameter names, comma-separated.
        known: String,
    },
    /// [`Component::force_law`] was given an inadmissible value.
    #[error("component {component:?}: parameter {parameter}: {message}")]
    Value {
        /// Component name.
        component: String,
        /// Parameter name.
        parameter: String,
        /// The value given.
        value: f64,
        /// What is wrong.
        message: String,
    },
}

#[cfg(test)]
mod tests;
