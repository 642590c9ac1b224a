//! Portrait classes from a force law (section II-C read backwards): the energy form a law adds
//! at the DoF, from its linearisation, decides which classes of Table 1 it pushes the DoF's
//! portrait towards.
//!
//! With `F ~ f0 - k (q - q_eq) - c qd` at the equilibrium (`k = -dF/dq`, `c = -dF/dqd`):
//! - `k > 0, c = 0`: an elastic potential (a well): **spiral, centre**;
//! - `k > 0, c > 0`: elastic with dissipation: **spiral, improper, node**;
//! - `k = 0, c > 0`: dissipation only: **node, improper, star**;
//! - `k < 0`: negative stiffness (a potential hill, `dF/dq > 0`): **saddle**.
//!
//! A law with neither stiffness nor damping at the equilibrium (or with negative damping, which
//! renders unstable portraits the templates do not fit) has no class to derive: list `classes`.

use serde::Serialize;

use super::{Component, LibraryWarning};
use crate::component_law::ForceLaw;
use crate::fit::Family;

/// The energy form a law adds at a DoF, from the signs of its linearisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EnergyForm {
    /// Restoring stiffness, no damping: a potential well.
    Elastic,
    /// Restoring stiffness with damping.
    ViscoElastic,
    /// Damping only.
    Dissipative,
    /// Negative stiffness: a potential hill.
    NegativeStiffness,
}

impl EnergyForm {
    /// The classes the form renders, primary first.
    pub fn classes(self) -> &'static [Family] {
        use Family::*;
        match self {
            EnergyForm::Elastic => &[Spiral, Centre],
            EnergyForm::ViscoElastic => &[Spiral, Improper, Node],
            EnergyForm::Dissipative => &[Node, Improper, Star],
            EnergyForm::NegativeStiffness => &[Saddle],
        }
    }

    /// The form in words.
    pub fn describe(self) -> &'static str {
        match self {
            EnergyForm::Elastic => "elastic potential (a well)",
            EnergyForm::ViscoElastic => "elastic potential with dissipation",
            EnergyForm::Dissipative => "dissipation",
            EnergyForm::NegativeStiffness => "negative stiffness (a potential hill)",
        }
    }
}

/// Classes derived from a law's linearisation (see the module docs of `classes`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassDerivation {
    /// The equilibrium the law was linearised at.
    pub q_eq: f64,
    /// `dF/dq` there.
    pub df_dq: f64,
    /// `dF/dqd` there.
    pub df_dqd: f64,
    /// The energy form.
    pub form: EnergyForm,
    /// The classes, primary first.
    pub classes: Vec<Family>,
    /// The derivation in words.
    pub explanation: String,
}

fn num(x: f64) -> String {
    crate::format::compact(x)
}

/// Why a law's linearisation decides no class.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClassError {
    /// `dF/dq` or `dF/dqd` is not finite at the equilibrium.
    #[error(
        "its derivatives at q = {}, qd = 0 are not finite (dF/dq = {df_dq}, dF/dqd = {df_dqd})",
        num(*q_eq)
    )]
    NotFinite {
        /// The equilibrium.
        q_eq: f64,
        /// `dF/dq` there.
        df_dq: f64,
        /// `dF/dqd` there.
        df_dqd: f64,
    },
    /// `dF/dqd > 0`: negative damping.
    #[error(
        "dF/dqd = {} > 0 at q = {}, qd = 0: negative damping renders unstable portraits, which the templates do not fit",
        num(*df_dqd),
        num(*q_eq)
    )]
    NegativeDamping {
        /// The equilibrium.
        q_eq: f64,
        /// `dF/dqd` there.
        df_dqd: f64,
    },
    /// Neither stiffness nor damping at the equilibrium.
    #[error(
        "dF/dq = 0 and dF/dqd = 0 at q = {}, qd = 0: the law has no stiffness or damping there",
        num(*q_eq)
    )]
    Neutral {
        /// The equilibrium.
        q_eq: f64,
    },
}

/// The classes a law renders near `q_eq`, from `dF/dq` and `dF/dqd` at `(q_eq, 0)`; an error
/// when the linearisation is not finite or decides no class.
pub fn derive_classes(law: &ForceLaw, q_eq: f64) -> Result<ClassDerivation, ClassError> {
    let (_, k, c) = law.linearise(q_eq);
    let (df_dq, df_dqd) = (-k, -c);
    let at = format!("at q = {}, qd = 0", num(q_eq));
    if !(df_dq.is_finite() && df_dqd.is_finite()) {
        return Err(ClassError::NotFinite {
            q_eq,
            df_dq,
            df_dqd,
        });
    }
    let form = if df_dq > 0.0 {
        EnergyForm::NegativeStiffness
    } else if df_dqd > 0.0 {
        return Err(ClassError::NegativeDamping { q_eq, df_dqd });
    } else if df_dq < 0.0 && df_dqd < 0.0 {
        EnergyForm::ViscoElastic
    } else if df_dq < 0.0 {
        EnergyForm::Elastic
    } else if df_dqd < 0.0 {
        EnergyForm::Dissipative
    } else {
        return Err(ClassError::Neutral { q_eq });
    };
    let classes = form.classes().to_vec();
    let names: Vec<&str> = classes.iter().map(|f| f.name()).collect();
    let term = |name: &str, x: f64| match x {
        x if x > 0.0 => format!("{name} = {} > 0", num(x)),
        x if x < 0.0 => format!("{name} = {} < 0", num(x)),
        _ => format!("{name} = 0"),
    };
    let explanation = format!(
        "{} and {} {at}: {} -> {}",
        term("dF/dq", df_dq),
        term("dF/dqd", df_dqd),
        form.describe(),
        names.join(", ")
    );
    Ok(ClassDerivation {
        q_eq,
        df_dq,
        df_dqd,
        form,
        classes,
        explanation,
    })
}

impl Component {
    /// The derivation of its classes from its law with default parameters at `q = 0` (the
    /// DoF's zero, about which components act).
    pub fn derive_classes(&self) -> Result<ClassDerivation, ClassError> {
        derive_classes(&self.default_law(), 0.0)
    }

    /// Warnings about its declared classes: classes its law does not render at its defaults
    /// (none when the classes are derived, or when the law decides no class).
    pub fn class_warnings(&self) -> Vec<LibraryWarning> {
        if matches!(self.class_origin(), super::ClassOrigin::Derived(_)) {
            return Vec::new();
        }
        let Ok(d) = self.derive_classes() else {
            return Vec::new();
        };
        let foreign: Vec<&str> = self
            .classes()
            .iter()
            .filter(|f| !d.classes.contains(f))
            .map(|f| f.name())
            .collect();
        if foreign.is_empty() {
            return Vec::new();
        }
        let primary = self.primary_class();
        let others: Vec<&str> = foreign
            .iter()
            .copied()
            .filter(|n| *n != primary.name())
            .collect();
        let what = match (d.classes.contains(&primary), others.is_empty()) {
            (true, _) => format!("declared class(es) {}", others.join(", ")),
            (false, true) => format!("declared primary class {primary}"),
            (false, false) => format!(
                "declared primary class {primary} (and {})",
                others.join(", ")
            ),
        };
        vec![LibraryWarning {
            file: self.source().to_string(),
            component: self.name().to_string(),
            key: "classes".into(),
            message: format!(
                "{what}: not rendered by the law at its default parameters: {}",
                d.explanation
            ),
        }]
    }
}
