//! A validated component: its parameters, its law definition and its classes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use solvers::expr::Expr;

use super::{ClassDerivation, ComponentError, Domain, LawKind};
use crate::component_law::{ExpressionLaw, ForceLaw, ForceTable, TableLaw};
use crate::fit::Family;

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
    /// The [`ForceLaw`] field the value sets (for an expression: the constant it binds).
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

/// What a component's law is made of beyond its kind.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum LawDef {
    /// A built-in formula (the kind says which).
    Builtin,
    /// A parsed formula.
    Expression(Arc<Expr>),
    /// A loaded table.
    Table {
        /// The data and interpolant.
        table: Arc<ForceTable>,
        /// The file as written in the library.
        file: String,
        /// The file as read (relative to the library file's folder).
        path: PathBuf,
    },
}

/// Where a component's classes come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ClassOrigin {
    /// Listed in the library file.
    Declared,
    /// Derived from the law (the file omits `classes`).
    Derived(ClassDerivation),
}

/// A validated component of the library (built by [`Library::from_toml`](super::Library::from_toml)).
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub(super) name: String,
    pub(super) domain: Domain,
    pub(super) description: String,
    pub(super) law: LawKind,
    pub(super) law_def: LawDef,
    pub(super) energy: String,
    pub(super) energy_derived: bool,
    pub(super) fixed: Vec<(String, f64)>,
    pub(super) params: Vec<ComponentParam>,
    pub(super) classes: Vec<Family>,
    pub(super) class_origin: ClassOrigin,
    pub(super) source: String,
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

    /// The kind of force law it applies.
    pub fn law(&self) -> LawKind {
        self.law
    }

    /// The formula of an expression law.
    pub fn force_expression(&self) -> Option<&str> {
        match &self.law_def {
            LawDef::Expression(e) => Some(e.source()),
            _ => None,
        }
    }

    /// A table law's file: `(as written in the library, as read)`.
    pub fn table_file(&self) -> Option<(&str, &Path)> {
        match &self.law_def {
            LawDef::Table { file, path, .. } => Some((file, path)),
            _ => None,
        }
    }

    /// A table law's data.
    pub fn table(&self) -> Option<&ForceTable> {
        match &self.law_def {
            LawDef::Table { table, .. } => Some(table),
            _ => None,
        }
    }

    /// The law's fields: a built-in law's fixed list, an expression's constants (its symbols
    /// other than `q` and `qd`, in order of first use), a table's `scale`.
    pub fn law_fields(&self) -> Vec<&str> {
        match &self.law_def {
            LawDef::Expression(e) => e
                .symbols()
                .iter()
                .map(|s| s.name.as_str())
                .filter(|n| !crate::component_law::VARIABLES.contains(n))
                .collect(),
            _ => self.law.fields().to_vec(),
        }
    }

    /// The energy form it adds at the DoF (section II-C), as text (derived from the law when
    /// the file omits it).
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

    /// Whether the classes were declared or derived from the law.
    pub fn class_origin(&self) -> &ClassOrigin {
        &self.class_origin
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
    pub(super) fn law_with(&self, value: impl Fn(&ComponentParam) -> f64) -> ForceLaw {
        let mut fields: BTreeMap<String, f64> = self.fixed.iter().cloned().collect();
        for p in &self.params {
            fields.insert(p.field.clone(), p.scale * value(p));
        }
        let v = |f: &str| fields.get(f).copied().unwrap_or(0.0);
        match (&self.law_def, self.law) {
            (LawDef::Expression(e), _) => ExpressionLaw::new(e.clone(), fields)
                // the library checked that the constants bind the formula exactly
                .unwrap_or_else(|m| panic!("component {:?}: {m}", self.name))
                .into(),
            (LawDef::Table { table, .. }, _) => TableLaw::new(table.clone(), v("scale")).into(),
            (LawDef::Builtin, LawKind::Duffing) => ForceLaw::Duffing {
                k: v("k"),
                k3: v("k3"),
                c: v("c"),
            },
            (LawDef::Builtin, LawKind::Magnet) => ForceLaw::Magnet {
                f_max: v("f_max"),
                d: v("d"),
                q0: v("q0"),
                polarity: v("polarity"),
            },
            (LawDef::Builtin, _) => ForceLaw::Linear {
                k: v("k"),
                c: v("c"),
                q0: v("q0"),
            },
        }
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
