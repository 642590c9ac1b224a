//! Scalar expressions: parsed once, bound to constants, evaluated fast with exact derivatives.
//!
//! - [`Expr::parse`] reads a formula such as `-k * sin(q) - c * qd` into a tree. Its
//!   [`symbols`](Expr::symbols) are the identifiers it uses (besides function names and the
//!   constant `pi`); the caller decides which are variables and which are constants.
//! - [`Expr::compile`] binds each symbol to a variable slot or a constant value, folds
//!   constants, and emits a small postfix program ([`Program`]). No text is touched when the
//!   program runs.
//! - [`Program::eval`] evaluates it on `f64`; [`Program::eval_with`] on any [`Scalar`]:
//!   [`Dual`] numbers give exact first derivatives by forward-mode differentiation
//!   ([`Program::gradient`]), [`Taylor2`] numbers the first and second derivative along one
//!   variable (a reference trajectory's velocity and acceleration from its formula in `t`),
//!   and complex numbers give complex-step derivatives for tests.
//! - [`Program::is_affine`] says, soundly, whether the bound program is affine in its variables
//!   (decided on the folded tree: sums and constant multiples of variables; anything through a
//!   function, a division by a variable or a branch on a variable counts as nonlinear).
//!
//! Grammar, loosest first: `||`; `&&`; comparisons `< <= > >= == !=` (true is 1, false 0);
//! `+ -`; `* /`; unary `- + !`; `^` or `**` (right-associative, binds tighter than a unary minus
//! on its left: `-q^2 = -(q^2)`, `q^-2 = q^(-2)`). Numbers: `3`, `2.5`, `.5`, `1e-3`,
//! `6.02E+23`. Functions: sin, cos, tan, asin, acos, atan, atan2(y, x), sinh, cosh, tanh, exp,
//! ln, log10, sqrt, abs, sign, min(a, b, ...), max(a, b, ...), pow(a, b), hypot(a, b) and
//! `if(cond, a, b)` (`a` where `cond != 0`, else `b`; both branches are evaluated, so a branch
//! not taken may be undefined there: `if(q > 0, sqrt(q), 0)` is fine).
//!
//! Undefined values (`ln` of a negative number, `sqrt(-1)`, `0/0`) evaluate to NaN: the caller
//! decides what a non-finite value means. Nothing here panics on any text; parse errors carry the
//! byte span and the 1-based character column.
//!
//! ```
//! use solvers::expr::{Binding, Expr};
//! let e = Expr::parse("-k * sin(q) - c * qd").unwrap();
//! let names: Vec<&str> = e.symbols().iter().map(|s| s.name.as_str()).collect();
//! assert_eq!(names, ["k", "q", "c", "qd"]);
//! // k = 2, c = 0.5; variables q -> slot 0, qd -> slot 1
//! let p = e.compile(&[Binding::Const(2.0), Binding::Var(0), Binding::Const(0.5), Binding::Var(1)], 2);
//! let (f, g) = p.gradient::<2>(&[0.3, -1.0]);
//! assert!((f - (-2.0 * 0.3f64.sin() + 0.5)).abs() < 1e-15);
//! assert!((g[0] - (-2.0 * 0.3f64.cos())).abs() < 1e-15 && g[1] == -0.5);
//! assert!(!p.is_affine());
//! ```

mod compile;
mod eval;
mod parse;
mod taylor;
#[cfg(test)]
mod tests;

pub use compile::Binding;
pub use eval::{Dual, Program, Scalar};
pub use taylor::Taylor2;

/// A byte range `start..end` of the source text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

/// What kind of mistake an [`ExprError`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ExprErrorKind {
    /// Malformed text: an unexpected character or token, an unclosed parenthesis, a bad number.
    Syntax,
    /// A call of a name that is not a function.
    UnknownFunction,
    /// A function called with the wrong number of arguments, or named without a call.
    Arity,
    /// The expression is too long or too deeply nested.
    TooComplex,
}

/// A parse error, located in the source.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("column {column}: {message}")]
pub struct ExprError {
    /// What kind of mistake.
    pub kind: ExprErrorKind,
    /// Where, in bytes.
    pub span: Span,
    /// 1-based character column of `span.start`.
    pub column: usize,
    /// What is wrong and what was expected.
    pub message: String,
}

/// An identifier an expression uses, with its first occurrence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Symbol {
    /// The identifier.
    pub name: String,
    /// Where it first occurs.
    pub span: Span,
    /// 1-based character column of its first occurrence.
    pub column: usize,
}

/// Unary operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Un {
    Neg,
    Not,
}

/// Binary operators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

/// Built-in functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Func {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Atan2,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Ln,
    Log10,
    Sqrt,
    Abs,
    Sign,
    Min,
    Max,
    Pow,
    Hypot,
    If,
}

impl Func {
    /// Every function, with its name.
    pub(crate) const ALL: [(&'static str, Func); 21] = [
        ("sin", Func::Sin),
        ("cos", Func::Cos),
        ("tan", Func::Tan),
        ("asin", Func::Asin),
        ("acos", Func::Acos),
        ("atan", Func::Atan),
        ("atan2", Func::Atan2),
        ("sinh", Func::Sinh),
        ("cosh", Func::Cosh),
        ("tanh", Func::Tanh),
        ("exp", Func::Exp),
        ("ln", Func::Ln),
        ("log10", Func::Log10),
        ("sqrt", Func::Sqrt),
        ("abs", Func::Abs),
        ("sign", Func::Sign),
        ("min", Func::Min),
        ("max", Func::Max),
        ("pow", Func::Pow),
        ("hypot", Func::Hypot),
        ("if", Func::If),
    ];

    pub(crate) fn by_name(name: &str) -> Option<Func> {
        Func::ALL.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
    }

    /// Allowed argument counts `(min, max)`.
    pub(crate) fn arity(self) -> (usize, usize) {
        match self {
            Func::Atan2 | Func::Pow | Func::Hypot => (2, 2),
            Func::Min | Func::Max => (2, usize::MAX),
            Func::If => (3, 3),
            _ => (1, 1),
        }
    }
}

/// A node of the parsed tree (children are indices into [`Expr`]'s arena).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Node {
    Num(f64),
    /// The constant pi.
    Pi,
    /// Index into the symbol list.
    Sym(usize),
    Unary(Un, usize),
    Binary(Bin, usize, usize),
    Call(Func, Vec<usize>),
}

/// A parsed expression (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    source: String,
    nodes: Vec<Node>,
    root: usize,
    symbols: Vec<Symbol>,
}

/// Most nodes an expression may have.
pub const MAX_NODES: usize = 10_000;
/// Deepest nesting an expression may have (parentheses, operators and calls).
pub const MAX_DEPTH: usize = 200;

impl Expr {
    /// Parses `source`. Errors: malformed text, an unknown function, a wrong argument count, a
    /// text longer than [`MAX_NODES`] nodes or nested deeper than [`MAX_DEPTH`].
    pub fn parse(source: &str) -> Result<Expr, ExprError> {
        parse::parse(source)
    }

    /// The text as given.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The identifiers used, in order of first occurrence (function names and `pi` excluded).
    pub fn symbols(&self) -> &[Symbol] {
        &self.symbols
    }

    /// The index of a symbol by name.
    pub fn symbol_index(&self, name: &str) -> Option<usize> {
        self.symbols.iter().position(|s| s.name == name)
    }

    /// The names of all functions, for error messages.
    pub fn function_names() -> Vec<&'static str> {
        Func::ALL.iter().map(|(n, _)| *n).collect()
    }
}

/// 1-based character column of a byte offset.
pub(crate) fn column(source: &str, offset: usize) -> usize {
    let mut o = offset.min(source.len());
    while !source.is_char_boundary(o) {
        o -= 1;
    }
    source[..o].chars().count() + 1
}
