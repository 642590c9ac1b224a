//! [`ExpressionProfile`]: a reference given as a formula in `t` (the expression language of
//! user laws, [`solvers::expr`]), with exact velocity and acceleration from one evaluation on
//! [`Taylor2`] numbers.

use std::fmt;
use std::sync::Arc;

use serde::Serialize;
use solvers::expr::{Binding, Expr, Program, Taylor2};

use super::TaskError;

/// The only variable of a reference expression.
pub const VARIABLE: &str = "t";

/// `q(t)` given by an expression; `qd` and `qdd` are its exact derivatives.
#[derive(Clone)]
pub struct ExpressionProfile {
    source: String,
    program: Arc<Program>,
}

impl ExpressionProfile {
    /// Parses and compiles `source`. Errors: a syntax error, or a name other than `t`.
    pub fn new(source: &str) -> Result<Self, TaskError> {
        let expr = Expr::parse(source)?;
        if let Some(s) = expr.symbols().iter().find(|s| s.name != VARIABLE) {
            return Err(TaskError::UnknownName {
                name: s.name.clone(),
                column: s.column,
            });
        }
        let bind = vec![Binding::Var(0); expr.symbols().len()];
        Ok(ExpressionProfile {
            source: source.to_string(),
            program: Arc::new(expr.compile(&bind, 1)),
        })
    }

    /// The text as given.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// `[q, qd, qdd]` at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 3] {
        self.program.eval_with(&[Taylor2::variable(t)]).parts()
    }
}

impl fmt::Debug for ExpressionProfile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_tuple("ExpressionProfile")
            .field(&self.source)
            .finish()
    }
}

impl PartialEq for ExpressionProfile {
    fn eq(&self, other: &Self) -> bool {
        self.source == other.source
    }
}

impl Serialize for ExpressionProfile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.source)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_derivatives_and_unknown_names() {
        let p = ExpressionProfile::new("0.3*sin(2*pi*1.2*t)").unwrap();
        let w = 2.0 * std::f64::consts::PI * 1.2;
        let t = 0.21;
        let [q, qd, qdd] = p.eval(t);
        assert!((q - 0.3 * (w * t).sin()).abs() < 1e-15);
        assert!((qd - 0.3 * w * (w * t).cos()).abs() < 1e-14);
        assert!((qdd + 0.3 * w * w * (w * t).sin()).abs() < 1e-13);
        let e = ExpressionProfile::new("A * sin(t)").unwrap_err();
        assert!(matches!(&e, TaskError::UnknownName { name, column: 1 } if name == "A"));
        assert!(e.to_string().contains("an expression in t"), "{e}");
        assert!(matches!(
            ExpressionProfile::new("sin(t"),
            Err(TaskError::Expression(_))
        ));
        // a constant
        assert_eq!(
            ExpressionProfile::new("0.5").unwrap().eval(3.0),
            [0.5, 0.0, 0.0]
        );
    }
}
