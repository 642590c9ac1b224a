//! The expression parser of user-defined component laws (`solvers::expr`): random token
//! sequences, random text, and deep nesting. Parsing never panics; an error has a span inside
//! the text and a one-line message; a parsed expression compiles with any binding and its
//! value, gradient and re-parse agree.

use proptest::prelude::*;
use solvers::expr::{Binding, Expr};

use crate::harness::{check, one_line};

fn token() -> impl Strategy<Value = String> {
    let fixed: Vec<String> = [
        "q", "qd", "k", "c", "pi", "x1", "_", "1", "0", "2.5", ".5", "1e-3", "6.02E+23", "1e400",
        "+", "-", "*", "/", "^", "**", "(", ")", ",", "<", "<=", ">", ">=", "==", "!=", "!", "&&",
        "||", " ", "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh",
        "exp", "ln", "log10", "sqrt", "abs", "sign", "min", "max", "pow", "hypot", "if", "nope",
        "θ", "\u{0}", "e", "E", "1.", "..", "=", "&", "|",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    prop_oneof![
        10 => proptest::sample::select(fixed),
        1 => any::<String>().prop_map(|s| s.chars().take(4).collect()),
    ]
}

/// Equal to rounding where both are finite (any two non-finite values pass).
fn close(a: f64, b: f64) -> bool {
    !(a.is_finite() && b.is_finite()) || (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// The property of one text.
fn property(text: &str) -> proptest::test_runner::TestCaseResult {
    let e = match Expr::parse(text) {
        Err(err) => {
            prop_assert!(
                err.span.start <= err.span.end && err.span.end <= text.len(),
                "{err:?}"
            );
            prop_assert!(err.column >= 1, "{err:?}");
            return one_line(&err.to_string());
        }
        Ok(e) => e,
    };
    crate::harness::valid();
    prop_assert_eq!(e.source(), text);
    let n = e.symbols().len();
    // Every symbol a variable, then every symbol a constant.
    let vars: Vec<Binding> = (0..n).map(Binding::Var).collect();
    let p = e.compile(&vars, n);
    let x: Vec<f64> = (0..n).map(|i| 0.3 + i as f64).collect();
    let v = p.eval(&x);
    if n <= 2 {
        let (f, _) = p.gradient::<2>(&[
            x.first().copied().unwrap_or(0.0),
            x.get(1).copied().unwrap_or(0.0),
        ]);
        prop_assert!(close(f, v), "gradient's value {f} vs {v}");
    }
    let consts: Vec<Binding> = x.iter().map(|&c| Binding::Const(c)).collect();
    let pc = e.compile(&consts, 0);
    if let Some(c) = pc.constant_value() {
        prop_assert!(close(c, v), "folded {c} vs {v}");
    }
    let again = Expr::parse(e.source()).expect("the same text parses again");
    prop_assert_eq!(again.symbols(), e.symbols());
    Ok(())
}

#[test]
fn random_token_sequences_parse_or_fail_cleanly() {
    let strategy = proptest::collection::vec(token(), 0..40).prop_map(|t| t.concat());
    check(4000, strategy, |text: String| property(&text));
}

#[test]
fn random_text_parses_or_fails_cleanly() {
    check(2000, any::<String>(), |text: String| property(&text));
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for depth in [150usize, 1_000, 100_000] {
        for text in [
            format!("{}q{}", "(".repeat(depth), ")".repeat(depth)),
            format!("{}q", "-".repeat(depth)),
            format!("{}q{}", "sin(".repeat(depth), ")".repeat(depth)),
            vec!["q"; depth].join("^"),
            vec!["q"; depth].join("+"),
        ] {
            let _ = property(&text).map_err(|e| panic!("depth {depth}: {e}"));
        }
    }
}
