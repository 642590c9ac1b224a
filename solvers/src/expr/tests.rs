use num_complex::Complex64;

use super::*;

/// Compiles with `q` -> slot 0, `qd` -> slot 1 and every other symbol a constant from `consts`.
fn prog(src: &str, consts: &[(&str, f64)]) -> Program {
    let e = Expr::parse(src).unwrap_or_else(|e| panic!("{src}: {e}"));
    let bind: Vec<Binding> = e
        .symbols()
        .iter()
        .map(|s| match s.name.as_str() {
            "q" => Binding::Var(0),
            "qd" => Binding::Var(1),
            n => Binding::Const(
                consts
                    .iter()
                    .find(|(c, _)| *c == n)
                    .unwrap_or_else(|| panic!("no constant {n}"))
                    .1,
            ),
        })
        .collect();
    e.compile(&bind, 2)
}

fn val(src: &str, q: f64, qd: f64) -> f64 {
    prog(src, &[("k", 2.0), ("c", 0.5)]).eval(&[q, qd])
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn precedence_and_associativity_follow_the_documented_grammar() {
    let (q, qd) = (0.7, -1.3);
    let cases: [(&str, f64); 16] = [
        ("1 + 2 * 3", 7.0),
        ("(1 + 2) * 3", 9.0),
        ("2 ^ 3 ^ 2", 512.0),
        ("2 ** 3", 8.0),
        ("-q^2", -(q * q)),
        ("q^-2", 1.0 / (q * q)),
        ("-k * q - c * qd", -2.0 * q - 0.5 * qd),
        ("8 / 4 / 2", 1.0),
        ("10 - 4 - 3", 3.0),
        ("1e-3 * 2.5E+2 + .5 + 2.", 0.25 + 0.5 + 2.0),
        ("q > 0 && qd < 0", 1.0),
        ("q < 0 || qd > 0", 0.0),
        ("!(q > 1) + (q == 0.7) + (q != q)", 2.0),
        ("if(q > 0.5, 10, 20) + if(qd >= 0, 1, 2)", 12.0),
        ("min(q, qd, 3) + max(1, q, -4)", qd + 1.0),
        ("2 * pi", 2.0 * std::f64::consts::PI),
    ];
    for (src, want) in cases {
        let got = val(src, q, qd);
        assert!(close(got, want, 1e-15), "{src}: {got} vs {want}");
    }
}

#[test]
fn functions_match_the_standard_library() {
    let x = 0.37;
    let cases: [(&str, f64); 20] = [
        ("sin(q)", x.sin()),
        ("cos(q)", x.cos()),
        ("tan(q)", x.tan()),
        ("asin(q)", x.asin()),
        ("acos(q)", x.acos()),
        ("atan(q)", x.atan()),
        ("atan2(q, -1)", x.atan2(-1.0)),
        ("sinh(q)", x.sinh()),
        ("cosh(q)", x.cosh()),
        ("tanh(q)", x.tanh()),
        ("exp(q)", x.exp()),
        ("ln(q)", x.ln()),
        ("log10(q)", x.log10()),
        ("sqrt(q)", x.sqrt()),
        ("abs(-q)", x),
        ("sign(-q) + sign(0) * 5", -1.0),
        ("pow(q, 2.5)", x.powf(2.5)),
        ("q ^ 3", x * x * x),
        ("hypot(q, 2)", x.hypot(2.0)),
        ("pow(-q, 3)", -(x * x * x)),
    ];
    for (src, want) in cases {
        let got = val(src, x, 0.0);
        assert!(close(got, want, 1e-15), "{src}: {got} vs {want}");
    }
}

#[test]
fn domain_errors_give_nan_and_comparisons_on_nan_propagate() {
    for src in [
        "ln(q)",
        "sqrt(q)",
        "q ^ 0.5",
        "if(ln(q) > 0, 1, 2)",
        "min(sqrt(q), 1)",
        "abs(ln(q))",
        "sign(sqrt(q))",
        "!(ln(q))",
    ] {
        assert!(val(src, -1.0, 0.0).is_nan(), "{src}");
    }
    // a branch not taken may be undefined
    assert_eq!(val("if(q > 0, sqrt(q), 0)", -1.0, 0.0), 0.0);
    assert!(val("1 / q", 0.0, 0.0).is_infinite());
}

/// Central complex-step derivative of a compiled program in slot `i`.
fn complex_step(p: &Program, x: [f64; 2], i: usize) -> f64 {
    let h = 1e-30;
    let mut z = [Complex64::new(x[0], 0.0), Complex64::new(x[1], 0.0)];
    z[i].im = h;
    p.eval_with(&z).im / h
}

#[test]
fn dual_derivatives_match_complex_step() {
    let laws = [
        "-k * sin(q) - c * qd",
        "-k * q - 3 * q^3 - c * qd",
        "-k * 2 * (q / 0.3) / (1 + (q / 0.3)^2)",
        "-k * tanh(q / 0.1) * exp(-q^2) + atan(qd) * cos(2 * q)",
        "-k * sqrt(1 + q^2) * ln(2 + q) - c * abs(qd) * qd",
        "-k * q * if(q > 0, 2, 0.5) - c * sign(qd) * qd^2",
        "pow(1.5 + q, qd) + hypot(q, qd) + atan2(q, 1 + qd)",
        "sinh(q) * cosh(qd) / (1 + tan(q)^2) + log10(3 + q) - asin(q / 2) + acos(qd / 3)",
        "max(q, qd) * min(-k * q, 1)",
        "-k * q / (1 + c * qd^2)",
    ];
    let points = [[0.31, -0.7], [-0.42, 0.13], [0.9, 1.7], [-0.05, -2.2]];
    for src in laws {
        let p = prog(src, &[("k", 2.0), ("c", 0.5)]);
        for x in points {
            let (f, g) = p.gradient::<2>(&x);
            assert!(close(f, p.eval(&x), 1e-15), "{src} at {x:?}");
            for (i, gi) in g.iter().enumerate() {
                let cs = complex_step(&p, x, i);
                assert!(
                    close(*gi, cs, 1e-12),
                    "{src} at {x:?}: d/dx{i} = {gi} vs complex step {cs}"
                );
            }
        }
    }
}

#[test]
fn the_affine_analysis_is_sound_and_folds_parameters() {
    let affine = [
        "-k * q - c * qd",
        "-k * (q - 0.1) + 3",
        "q / k - qd * c * 2",
        "-(q + qd) * (k - 1)",
        "k",
        "0 * q^3 - k * q",
        "q ^ 1 + qd * 1 - 0",
        "if(k > 1, -k * q, q^2)",
        "-k * q - k3 * q^3",
    ];
    let general = [
        "-k * q - 3 * q^3",
        "q * qd",
        "sin(q)",
        "k / q",
        "abs(q)",
        "if(q > 0, q, 0)",
        "0 * ln(q) + q",
        "q ^ 2.5",
        "min(q, 1)",
        "-k * q - k3 * q^3 + 0 * sqrt(q)",
    ];
    for src in affine {
        let p = prog(src, &[("k", 2.0), ("c", 0.5), ("k3", 0.0)]);
        assert!(p.is_affine(), "{src}");
    }
    for src in general {
        let p = prog(src, &[("k", 2.0), ("c", 0.5), ("k3", 0.0)]);
        assert!(!p.is_affine(), "{src}");
    }
    // constants are folded into single instructions
    let p = prog("-k * q - c * qd", &[("k", 2.0), ("c", 0.5)]);
    assert_eq!(p.len(), 2, "{p:?}");
    assert_eq!(prog("k * 2 + 1", &[("k", 3.0)]).constant_value(), Some(7.0));
    assert!(prog("k * 2 + 1", &[("k", 3.0)]).is_constant());
}

#[test]
fn restating_the_linear_law_is_bit_identical() {
    let (k, c) = (9.0, 0.25);
    let p = prog("-k * q - c * qd", &[("k", k), ("c", c)]);
    for (q, qd) in [(0.2, -0.1), (-1.7, 3.3), (1e-9, 1e9)] {
        let want = -k * q - c * qd;
        assert_eq!(p.eval(&[q, qd]).to_bits(), want.to_bits());
    }
}

#[test]
fn errors_name_the_column_and_kind() {
    let cases: [(&str, ExprErrorKind, usize, &str); 16] = [
        ("", ExprErrorKind::Syntax, 1, "empty"),
        ("-k * ", ExprErrorKind::Syntax, 6, "expected a number"),
        (
            "-k * q)",
            ExprErrorKind::Syntax,
            7,
            "after a complete expression",
        ),
        (
            "(q + 1",
            ExprErrorKind::Syntax,
            7,
            "close the '(' at column 1",
        ),
        (
            "sine(q)",
            ExprErrorKind::UnknownFunction,
            1,
            "unknown function \"sine\"",
        ),
        ("2 * sin", ExprErrorKind::Arity, 5, "sin is a function"),
        (
            "atan2(q)",
            ExprErrorKind::Arity,
            1,
            "takes 2 argument(s), given 1",
        ),
        ("if(q, 1)", ExprErrorKind::Arity, 1, "takes 3"),
        ("min(q)", ExprErrorKind::Arity, 1, "at least 2"),
        ("q = 1", ExprErrorKind::Syntax, 3, "write =="),
        ("q & qd", ExprErrorKind::Syntax, 3, "&&"),
        ("1e", ExprErrorKind::Syntax, 1, "exponent has no digits"),
        ("1e999", ExprErrorKind::Syntax, 1, "out of range"),
        ("2 q", ExprErrorKind::Syntax, 3, "missing operator"),
        ("k·q", ExprErrorKind::Syntax, 2, "unexpected character '·'"),
        ("max(q,, 1)", ExprErrorKind::Syntax, 7, "expected a number"),
    ];
    for (src, kind, col, needle) in cases {
        let e = Expr::parse(src).unwrap_err();
        assert_eq!(e.kind, kind, "{src}: {e}");
        assert_eq!(e.column, col, "{src}: {e}");
        assert!(e.to_string().contains(needle), "{src}: {e}");
        assert!(e.to_string().starts_with(&format!("column {col}: ")));
    }
}

#[test]
fn deep_or_long_text_is_an_error_not_a_crash() {
    let deep = format!("{}q{}", "(".repeat(5000), ")".repeat(5000));
    assert_eq!(
        Expr::parse(&deep).unwrap_err().kind,
        ExprErrorKind::TooComplex
    );
    let neg = format!("{}q", "-".repeat(5000));
    assert_eq!(
        Expr::parse(&neg).unwrap_err().kind,
        ExprErrorKind::TooComplex
    );
    let long = vec!["q"; 20_000].join(" + ");
    assert_eq!(
        Expr::parse(&long).unwrap_err().kind,
        ExprErrorKind::TooComplex
    );
    // a long but reasonable sum is fine, and needs a deep stack only when nested to the right
    let sum = vec!["q"; 150].join(" + ");
    assert_eq!(prog(&sum, &[]).eval(&[1.0, 0.0]), 150.0);
    let right = format!("{}q{}", "q + (".repeat(100), ")".repeat(100));
    assert_eq!(prog(&right, &[]).eval(&[1.0, 0.0]), 101.0);
}

#[test]
fn random_text_never_panics() {
    // seeded LCG over an alphabet of the grammar's characters and some others
    let alphabet: Vec<char> = "qdk+-*/^()<>=!&|,.e0123456789 sincoxpabgnlrtmh_·é\t\n"
        .chars()
        .collect();
    let mut s: u64 = 0x2545_f491_4f6c_dd1d;
    for _ in 0..20_000 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let len = (s >> 59) as usize + 1;
        let mut text = String::new();
        for _ in 0..len {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            text.push(alphabet[(s >> 33) as usize % alphabet.len()]);
        }
        if let Ok(e) = Expr::parse(&text) {
            let bind: Vec<Binding> = (0..e.symbols().len())
                .map(|i| Binding::Var(i % 2))
                .collect();
            let p = e.compile(&bind, 2);
            let _ = p.eval(&[0.3, -0.2]);
            let _ = p.gradient::<2>(&[0.3, -0.2]);
        } else if let Err(e) = Expr::parse(&text) {
            assert!(
                e.span.start <= text.len() && e.column >= 1,
                "{text:?}: {e:?}"
            );
        }
    }
}

#[test]
fn symbols_are_listed_once_in_order_with_their_first_column() {
    let e = Expr::parse("k*q + k*qd + c_2 - pi").unwrap();
    let s: Vec<(&str, usize)> = e
        .symbols()
        .iter()
        .map(|s| (s.name.as_str(), s.column))
        .collect();
    assert_eq!(s, [("k", 1), ("q", 3), ("qd", 9), ("c_2", 14)]);
    assert_eq!(e.symbol_index("qd"), Some(2));
    assert_eq!(e.source(), "k*q + k*qd + c_2 - pi");
}

#[test]
fn nested_branches_stay_within_the_stack() {
    // each `if` nested in the last argument leaves two operands pending
    let mut accepted = 0;
    for n in [10, 60, 99, 150, 199, 250] {
        let src = format!("{}q{}", "if(q < 0, 0, ".repeat(n), ")".repeat(n));
        match Expr::parse(&src) {
            Ok(_) => {
                let p = prog(&src, &[]);
                assert_eq!(p.eval(&[0.5, 0.0]), 0.5, "{n}");
                assert_eq!(p.gradient::<2>(&[0.5, 0.0]).1, [1.0, 0.0], "{n}");
                accepted = n;
            }
            Err(e) => assert_eq!(e.kind, ExprErrorKind::TooComplex, "{n}: {e}"),
        }
    }
    assert!(accepted >= 150, "{accepted}");
}
