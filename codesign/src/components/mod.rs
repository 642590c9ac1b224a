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
//! - A component's law is built in (`linear`, `duffing`, `magnet`), an `expression` in `q`, `qd`,
//!   its parameters and fixed constants, or a measured `table` (a CSV file beside the library,
//!   times a tunable `scale`). Both are compiled when the library is loaded.
//! - [`Component::force_law`] turns parameter values into the law the simulator applies (step 4
//!   tunes them).
//! - When a component omits `classes`, they are derived from its law ([`derive_classes`]: the
//!   linearisation at `q = 0` with the default parameters); declared classes that contradict
//!   the law give a warning ([`Library::warnings`]).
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

mod classes;
mod component;
mod error;
mod library;
mod rank;
mod spec;
mod table_file;
mod validate;

use std::fmt;

use serde::{Deserialize, Serialize};

#[cfg(doc)]
use crate::component_law::ForceLaw;

pub use classes::{ClassDerivation, ClassError, EnergyForm, derive_classes};
pub use component::{ClassOrigin, Component, ComponentParam};
pub use error::{ComponentError, LibraryWarning};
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
    /// [`ForceLaw::Expression`]: `F` given by the component's `force` formula.
    Expression,
    /// [`ForceLaw::Table`]: `F = scale * table(q[, qd])` from the component's `table` file.
    Table,
}

impl LawKind {
    /// All law kinds.
    pub const ALL: [LawKind; 5] = [
        LawKind::Linear,
        LawKind::Duffing,
        LawKind::Magnet,
        LawKind::Expression,
        LawKind::Table,
    ];

    /// The snake-case name (as in files and JSON).
    pub fn name(self) -> &'static str {
        match self {
            LawKind::Linear => "linear",
            LawKind::Duffing => "duffing",
            LawKind::Magnet => "magnet",
            LawKind::Expression => "expression",
            LawKind::Table => "table",
        }
    }

    /// The law's fixed set of fields, in the order of the [`ForceLaw`] variant. An expression's
    /// fields are the constants its formula uses ([`Component::law_fields`]), so none are listed
    /// here.
    pub fn fields(self) -> &'static [&'static str] {
        match self {
            LawKind::Linear => &["k", "c", "q0"],
            LawKind::Duffing => &["k", "k3", "c"],
            LawKind::Magnet => &["f_max", "d", "q0", "polarity"],
            LawKind::Expression => &[],
            LawKind::Table => &["scale"],
        }
    }

    /// Whether the law is one of the built-in formulas.
    pub fn is_builtin(self) -> bool {
        matches!(self, LawKind::Linear | LawKind::Duffing | LawKind::Magnet)
    }
}

impl fmt::Display for LawKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_user;
