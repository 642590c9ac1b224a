//! [`ExpressionLaw`]: a force law written as a formula in `q`, `qd` and named constants.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use solvers::expr::{Binding, Expr, Program};

/// The law's variables: the DoF's position and velocity.
pub const VARIABLES: [&str; 2] = ["q", "qd"];

/// A force law `F(q, qd)` given by an expression (see [`solvers::expr`] for the grammar), with
/// every other symbol bound to a constant (a component's parameters and fixed values).
///
/// Parsed once (the [`Expr`] is shared), bound and constant-folded per set of constants into a
/// postfix [`Program`]: evaluating the force does no string work. Derivatives are exact
/// (forward-mode dual numbers), and [`ExpressionLaw::is_affine`] is decided on the folded tree.
///
/// Serialised canonically as `{"force": "<source>", "constants": {name: value, ...}}` (names
/// sorted); deserialising parses the source again and checks that the constants bind it exactly.
#[derive(Clone)]
pub struct ExpressionLaw {
    expr: Arc<Expr>,
    constants: BTreeMap<String, f64>,
    program: Arc<Program>,
}

/// The serde form of an [`ExpressionLaw`].
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExpressionSpec {
    force: String,
    #[serde(default)]
    constants: BTreeMap<String, f64>,
}

/// Why constants do not bind an expression exactly.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BindError {
    /// A symbol of the expression has no constant.
    #[error("column {column}: no value for {name:?} in {source_text:?}")]
    Unbound {
        /// The symbol.
        name: String,
        /// Its 1-based column in the expression.
        column: usize,
        /// The expression.
        source_text: String,
    },
    /// A constant the expression does not use.
    #[error("constant {name:?} is not used by {source_text:?}")]
    Unused {
        /// The constant.
        name: String,
        /// The expression.
        source_text: String,
    },
    /// A constant named like a variable of the law.
    #[error("{0} is a variable of the law, not a constant")]
    Variable(&'static str),
}

impl ExpressionLaw {
    /// Binds `expr`'s symbols other than `q` and `qd` to `constants`. Errors: a symbol without
    /// a constant, or a constant the expression does not use.
    pub fn new(
        expr: Arc<Expr>,
        constants: BTreeMap<String, f64>,
    ) -> Result<ExpressionLaw, BindError> {
        for s in expr.symbols() {
            if !VARIABLES.contains(&s.name.as_str()) && !constants.contains_key(&s.name) {
                return Err(BindError::Unbound {
                    name: s.name.clone(),
                    column: s.column,
                    source_text: expr.source().to_string(),
                });
            }
        }
        if let Some(unused) = constants.keys().find(|k| expr.symbol_index(k).is_none()) {
            return Err(BindError::Unused {
                name: unused.clone(),
                source_text: expr.source().to_string(),
            });
        }
        if let Some(v) = VARIABLES.iter().find(|v| constants.contains_key(**v)) {
            return Err(BindError::Variable(v));
        }
        let bind: Vec<Binding> = expr
            .symbols()
            .iter()
            .map(|s| match s.name.as_str() {
                "q" => Binding::Var(0),
                "qd" => Binding::Var(1),
                n => Binding::Const(constants[n]),
            })
            .collect();
        let program = Arc::new(expr.compile(&bind, 2));
        Ok(ExpressionLaw {
            expr,
            constants,
            program,
        })
    }

    /// The expression's text.
    pub fn source(&self) -> &str {
        self.expr.source()
    }

    /// The bound constants, by name.
    pub fn constants(&self) -> &BTreeMap<String, f64> {
        &self.constants
    }

    /// The force.
    #[inline]
    pub fn force(&self, q: f64, qd: f64) -> f64 {
        self.program.eval(&[q, qd])
    }

    /// The force and its exact partial derivatives `(F, dF/dq, dF/dqd)`.
    pub fn force_and_gradient(&self, q: f64, qd: f64) -> (f64, f64, f64) {
        let (f, g) = self.program.gradient::<2>(&[q, qd]);
        (f, g[0], g[1])
    }

    /// Whether the bound law is affine in `(q, qd)` (sound: only when it certainly is).
    pub fn is_affine(&self) -> bool {
        self.program.is_affine()
    }

    /// The compiled program (for inspection and benchmarks).
    pub fn program(&self) -> &Program {
        &self.program
    }
}

impl fmt::Debug for ExpressionLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ExpressionLaw")
            .field("force", &self.source())
            .field("constants", &self.constants)
            .finish()
    }
}

impl PartialEq for ExpressionLaw {
    fn eq(&self, other: &Self) -> bool {
        self.source() == other.source() && self.constants == other.constants
    }
}

impl Serialize for ExpressionLaw {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ExpressionSpec {
            force: self.source().to_string(),
            constants: self.constants.clone(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for ExpressionLaw {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let spec = ExpressionSpec::deserialize(d)?;
        let expr = Expr::parse(&spec.force)
            .map_err(|e| serde::de::Error::custom(format!("force {:?}: {e}", spec.force)))?;
        ExpressionLaw::new(Arc::new(expr), spec.constants).map_err(serde::de::Error::custom)
    }
}
