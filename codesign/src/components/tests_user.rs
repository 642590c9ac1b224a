//! Unit tests of user-defined laws: expressions, tables, derived classes and warnings.

use std::path::PathBuf;

use num_complex::Complex64;

use super::table_file;
use super::*;
use crate::component_law::ForceLaw;
use crate::component_law::TableExtrapolation;
use crate::fit::Family;

/// A one-component library text: `law` line(s), then parameters `(name, default, lo, hi)`.
fn lib_text(law: &str, params: &[(&str, f64, f64, f64)]) -> String {
    let mut s = format!(
        "[[component]]\nname = \"user\"\ndomain = \"rotational\"\ndescription = \"a user law\"\n{law}\n"
    );
    for (n, d, lo, hi) in params {
        s.push_str(&format!(
            "\n[[component.parameter]]\nname = \"{n}\"\nunit = \"1\"\ndefault = {d:?}\nbounds = [{lo:?}, {hi:?}]\n"
        ));
    }
    s
}

fn user(law: &str, params: &[(&str, f64, f64, f64)]) -> Component {
    let lib = Library::from_toml("u.toml", &lib_text(law, params))
        .unwrap_or_else(|e| panic!("{e}\n{}", lib_text(law, params)));
    lib.get("user").unwrap().clone()
}

fn err(law: &str, params: &[(&str, f64, f64, f64)]) -> String {
    match Library::from_toml("u.toml", &lib_text(law, params)) {
        Ok(_) => panic!("accepted: {law}"),
        Err(e) => e.to_string(),
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

fn values(v: &[(&str, f64)]) -> Vec<(String, f64)> {
    v.iter().map(|(n, x)| (n.to_string(), *x)).collect()
}

/// Asserts that two laws give 1e-12-close forces and linearisations over a grid of states.
fn assert_same_law(a: &ForceLaw, b: &ForceLaw, what: &str) {
    for q in [-0.8, -0.21, 0.0, 0.013, 0.3, 1.1] {
        for qd in [-2.0, 0.0, 0.7] {
            let (fa, fb) = (a.force(q, qd), b.force(q, qd));
            assert!(close(fa, fb, 1e-12), "{what} F({q}, {qd}): {fa} vs {fb}");
        }
        let (la, lb) = (a.linearise(q), b.linearise(q));
        for (x, y) in [(la.0, lb.0), (la.1, lb.1), (la.2, lb.2)] {
            assert!(
                close(x, y, 1e-12),
                "{what} linearise({q}): {la:?} vs {lb:?}"
            );
        }
    }
    assert_eq!(a.is_linear(), b.is_linear(), "{what}");
}

#[test]
fn expressions_restating_the_built_in_laws_match_them() {
    let lib = Library::embedded();
    // linear: the visco-elastic element, with a rest position
    let lin = user(
        "law = \"expression\"\nforce = \"-k * (q - q0) - c * qd\"\nfixed = { q0 = 0.05 }",
        &[("k", 1.0, 0.0, 500.0), ("c", 0.1, 0.0, 20.0)],
    );
    // duffing
    let duf = user(
        "law = \"expression\"\nforce = \"-k * q - k3 * q^3 - c * qd\"\nfixed = { c = 0.0 }",
        &[("k", 1.0, 0.0, 100.0), ("k3", 1.0, 0.0, 1000.0)],
    );
    // magnet
    let mag = user(
        "law = \"expression\"\nforce = \"-polarity * f_max * 2 * ((q - q0) / d) / (1 + ((q - q0) / d)^2)\"\nfixed = { q0 = 0.0, polarity = 1.0 }",
        &[("f_max", 0.5, 0.0, 20.0), ("d", 0.3, 0.01, 3.0)],
    );
    for (k, c) in [(0.0, 0.0), (9.0, 0.3), (250.0, 20.0)] {
        let v = values(&[("k", k), ("c", c)]);
        let want = ForceLaw::Linear { k, c, q0: 0.05 };
        assert_same_law(&lin.force_law(&v).unwrap(), &want, "linear");
    }
    let builtin = lib.get("duffing_spring_rotational").unwrap();
    for (k, k3) in [(1.0, 0.0), (3.0, 5.0), (100.0, 1000.0)] {
        let v = values(&[("k", k), ("k3", k3)]);
        let what = format!("duffing k3 = {k3}");
        assert_same_law(
            &duf.force_law(&v).unwrap(),
            &builtin.force_law(&v).unwrap(),
            &what,
        );
    }
    let builtin = lib.get("magnetic_torsion_spring").unwrap();
    for (f, d) in [(0.5, 0.3), (20.0, 0.01), (3.0, 3.0)] {
        let v = values(&[("f_max", f), ("d", d)]);
        let law = mag.force_law(&v).unwrap();
        // the magnet is never affine (f_max > 0), so is_linear agrees too
        assert_same_law(&law, &builtin.force_law(&v).unwrap(), "magnet");
    }
    // the same classes as the built-in counterparts, derived
    assert_eq!(
        lin.classes(),
        lib.get("visco_elastic_rotational").unwrap().classes()
    );
    assert_eq!(duf.classes(), builtin.classes());
    assert_eq!(mag.classes(), builtin.classes());
    assert!(matches!(mag.class_origin(), ClassOrigin::Derived(_)));
}

#[test]
fn linearisation_matches_complex_step_for_a_nonlinear_expression() {
    let c = user(
        "law = \"expression\"\nforce = \"-k * sin(q) - c * qd * (1 + tanh(q)^2) + b * atan(qd / 0.1)\"\nfixed = { b = 0.2 }\nclasses = [\"spiral\"]\nenergy = \"e\"",
        &[("k", 2.0, 0.0, 10.0), ("c", 0.4, 0.0, 2.0)],
    );
    let law = c.default_law();
    let ForceLaw::Expression(e) = &law else {
        panic!("{law:?}")
    };
    assert!(!law.is_linear());
    for q in [-1.2, -0.1, 0.0, 0.4, 2.5] {
        let (f0, k, cc) = law.linearise(q);
        let h = 1e-30;
        let dq = e
            .program()
            .eval_with(&[Complex64::new(q, h), Complex64::new(0.0, 0.0)])
            .im
            / h;
        let dqd = e
            .program()
            .eval_with(&[Complex64::new(q, 0.0), Complex64::new(0.0, h)])
            .im
            / h;
        assert!(close(f0, law.force(q, 0.0), 1e-15));
        assert!(close(-k, dq, 1e-13), "q = {q}: {} vs {dq}", -k);
        assert!(close(-cc, dqd, 1e-13), "q = {q}: {} vs {dqd}", -cc);
    }
}

#[test]
fn affine_expressions_are_linear_and_others_are_not() {
    let one = |f: &str| {
        user(
            &format!(
                "law = \"expression\"\nforce = \"{f}\"\nclasses = [\"spiral\"]\nenergy = \"e\""
            ),
            &[("k", 1.0, -5.0, 5.0)],
        )
    };
    let linear = one("-k * q").default_law();
    assert!(linear.is_linear());
    assert_eq!(linear.linearise(0.3), (-0.3, 1.0, 0.0));
    assert!(!one("-k * sin(q)").default_law().is_linear());
    assert!(!one("-k * q * abs(q)").default_law().is_linear());
    // a constant that is undefined at these parameters: not linear, and the force is NaN
    let bad = one("-k * q + ln(k - 2)").default_law();
    assert!(!bad.is_linear());
    assert!(bad.force(0.1, 0.0).is_nan());
    let why = bad.diagnose(0.1, 0.0).unwrap();
    assert!(why.contains("ln(k - 2)") && why.contains("NaN"), "{why}");
    assert_eq!(linear.diagnose(0.1, 0.0), None);
}

#[test]
fn classes_are_derived_from_the_law_and_explained() {
    use Family::*;
    let cases: [(&str, &[Family], &str); 4] = [
        ("-k * q", &[Spiral, Centre], "elastic"),
        ("-k * qd", &[Node, Improper, Star], "dissipation"),
        (
            "-k * sin(q) - 0.1 * qd",
            &[Spiral, Improper, Node],
            "with dissipation",
        ),
        ("k * q - k * q^3", &[Saddle], "negative stiffness"),
    ];
    for (f, want, words) in cases {
        let c = user(
            &format!("law = \"expression\"\nforce = \"{f}\""),
            &[("k", 2.0, 0.0, 5.0)],
        );
        assert_eq!(c.classes(), want, "{f}");
        let ClassOrigin::Derived(d) = c.class_origin() else {
            panic!("{f}: not derived")
        };
        assert!(d.explanation.contains(words), "{f}: {}", d.explanation);
        assert!(
            c.energy().contains("derived from the law"),
            "{}",
            c.energy()
        );
        assert!(c.class_warnings().is_empty());
    }
    let c = user(
        "law = \"expression\"\nforce = \"-k * q\"",
        &[("k", 2.0, 0.0, 5.0)],
    );
    let ClassOrigin::Derived(d) = c.class_origin() else {
        panic!()
    };
    assert_eq!(
        d.explanation,
        "dF/dq = -2 < 0 and dF/dqd = 0 at q = 0, qd = 0: elastic potential (a well) -> spiral, centre"
    );
    // nothing to derive from: an error that asks for classes
    let e = err(
        "law = \"expression\"\nforce = \"-k * q^3\"",
        &[("k", 2.0, 0.0, 5.0)],
    );
    assert!(
        e.contains("classes: omitted") && e.contains("no stiffness or damping"),
        "{e}"
    );
    let e = err(
        "law = \"expression\"\nforce = \"k * qd\"",
        &[("k", 2.0, 0.0, 5.0)],
    );
    assert!(e.contains("negative damping"), "{e}");
    // declared classes and energy are kept
    let c = user(
        "law = \"expression\"\nforce = \"-k * q^3\"\nclasses = [\"centre\"]\nenergy = \"k q^4 / 4\"",
        &[("k", 2.0, 0.0, 5.0)],
    );
    assert_eq!(c.classes(), [Centre]);
    assert_eq!(c.energy(), "k q^4 / 4");
}

#[test]
fn declared_classes_that_contradict_the_law_warn() {
    let c = user(
        "law = \"expression\"\nforce = \"-k * q\"\nclasses = [\"saddle\", \"node\"]\nenergy = \"e\"",
        &[("k", 2.0, 0.0, 5.0)],
    );
    let w = c.class_warnings();
    assert_eq!(w.len(), 1);
    let text = w[0].to_string();
    assert!(
        text.starts_with(
            "u.toml: component \"user\": classes: declared primary class saddle (and node)"
        ),
        "{text}"
    );
    assert!(text.contains("elastic"), "{text}");
    let c = user(
        "law = \"linear\"\nfixed = { c = 0.0, q0 = 0.0 }\nclasses = [\"spiral\", \"star\"]\nenergy = \"e\"",
        &[("k", 2.0, 0.0, 5.0)],
    );
    let w = c.class_warnings();
    assert!(
        w[0].message
            .starts_with("declared class(es) star: not rendered"),
        "{:?}",
        w
    );
    // the embedded library's declarations agree with its laws
    let lib = Library::embedded();
    assert!(lib.warnings().is_empty(), "{:?}", lib.warnings());
    for c in lib.components() {
        assert_eq!(
            c.derive_classes().unwrap().classes,
            c.classes(),
            "{}",
            c.name()
        );
    }
}

#[test]
fn expression_errors_name_the_file_line_component_and_column() {
    let p = [("k", 1.0, 0.0, 5.0)];
    let cases = [
        (
            "force = \"-k * sin(q\"",
            "u.toml:6: component[0] \"user\": force, column 11: expected ',' or ')'",
        ),
        (
            "force = \"-k * sine(q)\"",
            "force, column 6: unknown function \"sine\"",
        ),
        (
            "force = \"-kk * q\"",
            "force, column 2: unknown variable \"kk\": not q, qd, a parameter (k) or a fixed constant (none)",
        ),
        ("force = \"\"", "force, column 1: empty expression"),
        (
            "force = \"-k * q\"\nfixed = { c = 1.0 }",
            "fixed.c: \"c\" is declared but not used by the expression \"-k * q\"",
        ),
        (
            "force = \"-3 * q + 0 * k\"\nfixed = { q = 1.0 }",
            "fixed.q: q is a variable of the law",
        ),
    ];
    for (body, needle) in cases {
        let e = err(&format!("law = \"expression\"\n{body}"), &p);
        assert!(e.contains(needle), "expected {needle:?} in {e}");
        assert!(e.starts_with("u.toml"), "{e}");
    }
    let e = err(
        "law = \"expression\"\nforce = \"-k * q\"",
        &[("k", 1.0, 0.0, 5.0), ("c", 1.0, 0.0, 2.0)],
    );
    assert!(
        e.contains(
            "parameter c: field (defaults to the parameter's name): \"c\" is declared but not used"
        ),
        "{e}"
    );
    let e = err("law = \"expression\"", &p);
    assert!(
        e.contains("force: missing: law = \"expression\" needs force"),
        "{e}"
    );
    let e = err(
        "law = \"linear\"\nforce = \"-k * q\"\nclasses = [\"spiral\"]",
        &p,
    );
    assert!(
        e.contains("force: applies to law = \"expression\" only"),
        "{e}"
    );
    let e = err(
        "law = \"linear\"\nextrapolate = \"linear\"\nclasses = [\"spiral\"]",
        &p,
    );
    assert!(
        e.contains("extrapolate: applies to law = \"table\" only"),
        "{e}"
    );
    // a wrong type for force is a located syntax error
    let e = err("law = \"expression\"\nforce = 3", &p);
    assert!(e.starts_with("u.toml:6:") && e.contains("force"), "{e}");
}

#[test]
fn random_expression_text_in_a_library_never_panics() {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let alphabet: Vec<char> = "qdk+-*/^(),<>=!&| sinabsexp0123456789.e".chars().collect();
    for _ in 0..2000 {
        let mut f = String::new();
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
        for _ in 0..(s >> 60) + 1 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            f.push(alphabet[(s >> 33) as usize % alphabet.len()]);
        }
        let text = lib_text(
            &format!(
                "law = \"expression\"\nforce = {:?}\nclasses = [\"spiral\"]\nenergy = \"e\"",
                f
            ),
            &[("k", 1.0, 0.0, 5.0)],
        );
        if let Ok(lib) = Library::from_toml("r.toml", &text) {
            let law = lib.get("user").unwrap().default_law();
            let _ = (law.force(0.1, 0.2), law.linearise(0.0), law.is_linear());
        }
    }
}

/// A unique scratch folder for table files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("codesign-tables-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The unit spring F = -q sampled at 401 points on [-1, 1].
fn unit_spring_csv() -> String {
    let mut s = String::from("# unit spring, F = -q\nq,force\n");
    for i in 0..=400 {
        let q = -1.0 + i as f64 * 0.005;
        s.push_str(&format!("{q},{}\n", -q));
    }
    s
}

fn table_lib(dir: &std::path::Path, extra: &str) -> Result<Library, ComponentError> {
    let text = lib_text(
        &format!("law = \"table\"\ntable = \"spring.csv\"\n{extra}"),
        &[("scale", 1.0, 0.0, 100.0)],
    );
    let file = dir.join("lib.toml");
    std::fs::write(&file, text).unwrap();
    Library::load(&file)
}

#[test]
fn a_table_of_the_unit_spring_with_a_scale_is_the_linear_spring() {
    let dir = scratch("unit");
    std::fs::write(dir.join("spring.csv"), unit_spring_csv()).unwrap();
    let lib = table_lib(&dir, "").unwrap();
    let c = lib.get("user").unwrap();
    assert_eq!(c.law(), LawKind::Table);
    assert_eq!(c.classes(), [Family::Spiral, Family::Centre]);
    assert_eq!(c.table().unwrap().q().len(), 401);
    assert_eq!(c.table_file().unwrap().0, "spring.csv");
    let law = c.force_law(&values(&[("scale", 9.0)])).unwrap();
    assert!(!law.is_linear());
    let spring = ForceLaw::Linear {
        k: 9.0,
        c: 0.0,
        q0: 0.0,
    };
    for i in 0..=1000 {
        let q = -1.0 + 2.0 * i as f64 / 1000.0;
        assert!(
            (law.force(q, 0.3) - spring.force(q, 0.3)).abs() < 1e-12,
            "{q}"
        );
        let (f0, k, cc) = law.linearise(q);
        assert!(
            (f0 + 9.0 * q).abs() < 1e-12 && (k - 9.0).abs() < 1e-10 && cc == 0.0,
            "{q}"
        );
    }
    // outside: no force, and the reason
    assert!(law.force(1.01, 0.0).is_nan());
    let why = law.diagnose(-1.5, 0.0).unwrap();
    assert_eq!(why, "q = -1.5 is outside the table's range [-1, 1]");
    // unless extrapolation is asked for
    let lib = table_lib(&dir, "extrapolate = \"linear\"").unwrap();
    let law = lib
        .get("user")
        .unwrap()
        .force_law(&values(&[("scale", 2.0)]))
        .unwrap();
    assert!((law.force(1.5, 0.0) + 3.0).abs() < 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn laws_serialise_canonically_and_round_trip() {
    let dir = scratch("serde");
    std::fs::write(dir.join("spring.csv"), "q,force\n-1,1\n0,0\n1,-2\n").unwrap();
    let table = table_lib(&dir, "")
        .unwrap()
        .get("user")
        .unwrap()
        .force_law(&values(&[("scale", 3.0)]))
        .unwrap();
    let json = serde_json::to_string(&table).unwrap();
    assert_eq!(
        json,
        r#"{"law":"table","q":[-1.0,0.0,1.0],"force":[1.0,0.0,-2.0],"extrapolate":"error","scale":3.0}"#
    );
    assert_eq!(serde_json::from_str::<ForceLaw>(&json).unwrap(), table);
    let e = user(
        "law = \"expression\"\nforce = \"-k * sin(q) - c * qd\"",
        &[("k", 2.0, 0.0, 5.0), ("c", 0.5, 0.0, 1.0)],
    )
    .default_law();
    let json = serde_json::to_string(&e).unwrap();
    assert_eq!(
        json,
        r#"{"law":"expression","force":"-k * sin(q) - c * qd","constants":{"c":0.5,"k":2.0}}"#
    );
    let back: ForceLaw = serde_json::from_str(&json).unwrap();
    assert_eq!(back, e);
    assert_eq!(back.force(0.3, 0.1), e.force(0.3, 0.1));
    // a form that does not bind the formula exactly is an error
    for bad in [
        r#"{"law":"expression","force":"-k * q","constants":{}}"#,
        r#"{"law":"expression","force":"-k * q","constants":{"k":1.0,"c":2.0}}"#,
        r#"{"law":"expression","force":"-k * ","constants":{"k":1.0}}"#,
        r#"{"law":"table","q":[1.0,0.0],"force":[1.0,0.0],"scale":1.0}"#,
    ] {
        assert!(serde_json::from_str::<ForceLaw>(bad).is_err(), "{bad}");
    }
    // Debug is short and content-addressed for tables
    let d = format!("{table:?}");
    assert!(d.contains("points: 3") && d.contains("content_hash"), "{d}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn user_libraries_round_trip_through_the_file_format() {
    let dir = scratch("roundtrip");
    std::fs::write(dir.join("spring.csv"), unit_spring_csv()).unwrap();
    let lib = table_lib(&dir, "extrapolate = \"linear\"").unwrap();
    let text = lib.to_toml();
    assert!(!text.contains("classes"), "{text}");
    let back = Library::from_toml(&dir.join("lib.toml").display().to_string(), &text).unwrap();
    assert_eq!(back, lib);
    let e = Library::from_toml(
        "e.toml",
        &lib_text(
            "law = \"expression\"\nforce = \"-k * q\"",
            &[("k", 1.0, 0.0, 2.0)],
        ),
    )
    .unwrap();
    assert_eq!(Library::from_toml("e.toml", &e.to_toml()).unwrap(), e);
    let _ = std::fs::remove_dir_all(&dir);
}

fn table_err(text: &str) -> (Option<usize>, String) {
    let e = table_file::parse(text, TableExtrapolation::Error).unwrap_err();
    (e.line, e.message)
}

#[test]
fn bad_tables_are_errors_naming_the_line() {
    let cases: [(&str, Option<usize>, &str); 11] = [
        ("", None, "the table is empty"),
        ("# only a comment\n", None, "the table is empty"),
        ("q,torque\n0,1\n", Some(1), "unknown column \"torque\""),
        ("q\n0\n1\n", Some(1), "must name the columns q and force"),
        (
            "q,force,q\n0,1,2\n1,2,3\n",
            Some(1),
            "column \"q\" appears twice",
        ),
        ("q,force\n0,1\n0.5\n", Some(3), "expected 2 values, found 1"),
        ("q,force\n0,1\n1,x\n", Some(3), "force: 'x' is not a number"),
        (
            "q,force\n0,1\n1,nan\n",
            Some(3),
            "force: 'nan' is not finite",
        ),
        (
            "q,force\n0,1\n# gap\n\n0,2\n",
            Some(5),
            "q = 0 is not greater than q = 0 on line 2",
        ),
        ("q,force\n0,1\n", None, "at least 2 rows"),
        ("q,force\n1,1\n0,2\n", Some(3), "strictly increasing in q"),
    ];
    for (text, line, needle) in cases {
        let (l, m) = table_err(text);
        assert_eq!(l, line, "{text:?}: {m}");
        assert!(m.contains(needle), "{text:?}: {m}");
    }
    let grid = [
        (
            "q,qd,force\n0,0,1\n0,1,2\n1,0,3\n1,2,4\n",
            Some(5),
            "same qd values",
        ),
        (
            "q,qd,force\n0,0,1\n0,1,2\n1,0,3\n",
            Some(4),
            "has 1 qd values",
        ),
        (
            "q,qd,force\n0,0,1\n0,0,2\n",
            Some(3),
            "qd must be strictly increasing",
        ),
        (
            "q,qd,force\n1,0,1\n1,1,2\n0,0,3\n0,1,4\n",
            Some(4),
            "group the rows by q",
        ),
        ("q,qd,force\n0,0,1\n0,1,2\n", None, "at least 2 values of q"),
        (
            "q,qd,force\n0,0,1\n1,0,2\n",
            None,
            "at least 2 values of qd",
        ),
    ];
    for (text, line, needle) in grid {
        let (l, m) = table_err(text);
        assert_eq!(l, line, "{text:?}: {m}");
        assert!(m.contains(needle), "{text:?}: {m}");
    }
}

#[test]
fn a_spreadsheet_export_reads_as_the_plain_table() {
    let plain = "q,force\n-1,2\n0,0\n0.5,-1.25\n1,-2\n";
    let want = table_file::parse(plain, TableExtrapolation::Error).unwrap();
    for text in [
        // a BOM, `;`, decimal commas and CRLF (a spreadsheet in a decimal-comma locale)
        "\u{feff}q;force\r\n-1;2\r\n0;0\r\n0,5;-1,25\r\n1;-2\r\n",
        // comments, quoted names with units, tabs
        "# bench run 3\n\"q [rad]\"\t\"force (N m)\"\n-1\t2\n0\t0\n// mid\n0,5\t-1,25\n1\t-2\n",
        // a title line and a units row
        "Spring pack bench\nq,force\nrad,N m\n-1,2\n0,0\n0.5,-1.25\n1,-2\n",
        "q force\n-1 2\n0 0\n0.5 -1.25\n1 -2\n",
    ] {
        let t = table_file::parse(text, TableExtrapolation::Error);
        assert_eq!(t.as_ref().ok(), Some(&want), "{text:?}: {t:?}");
    }
    let (l, m) = table_err("q [deg],force\n-1,2\n0,0\n1,-2\n");
    assert_eq!(l, Some(1));
    assert!(m.contains("column \"q\" is in \"deg\""), "{m}");
    let (l, m) = table_err("0,1\n1,2\n2,3\n3,4\n");
    assert_eq!(l, None);
    assert!(m.contains("no header line"), "{m}");
}

#[test]
fn a_rate_dependent_table_interpolates_in_q_and_qd() {
    // F = -2 q - 0.5 qd on a 5 x 4 grid, tab-separated with CRLF and quoted names: reproduced
    let mut s = String::from("\"q\"\t\"qd\"\t\"force\"\r\n");
    for i in 0..5 {
        for j in 0..4 {
            let (q, qd) = (-1.0 + 0.5 * i as f64, -3.0 + 2.0 * j as f64);
            s.push_str(&format!("{q}\t{qd}\t{}\r\n", -2.0 * q - 0.5 * qd));
        }
    }
    let t = table_file::parse(&s, TableExtrapolation::Error).unwrap();
    assert_eq!((t.q().len(), t.qd().len()), (5, 4));
    let (v, dq, dqd) = t.eval(0.3, 1.1).unwrap();
    assert!(
        (v - (-0.6 - 0.55)).abs() < 1e-12 && (dq + 2.0).abs() < 1e-12 && (dqd + 0.5).abs() < 1e-12
    );
    assert!(t.eval(0.3, 3.5).is_none());
    assert_eq!(
        t.out_of_range(0.3, 3.5).unwrap(),
        "qd = 3.5 is outside the table's range [-3, 3]"
    );
}

#[test]
fn table_library_errors_name_the_table_file_and_component() {
    let dir = scratch("errors");
    let e = table_lib(&dir, "").unwrap_err().to_string();
    assert!(
        e.contains("spring.csv: cannot read the table")
            && e.contains("component[0] \"user\"")
            && e.contains("lib.toml"),
        "{e}"
    );
    std::fs::write(dir.join("spring.csv"), "q,force\n0,0\n0.5,-1\n0.25,-2\n").unwrap();
    let e = table_lib(&dir, "").unwrap_err().to_string();
    assert!(
        e.contains("spring.csv:4: q = 0.25 is not greater than q = 0.5 on line 3"),
        "{e}"
    );
    std::fs::write(dir.join("spring.csv"), "q,force\n0,0\n1,-1\n").unwrap();
    let e = table_lib(&dir, "fixed = { k = 1.0 }")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("fixed.k: is not a field of the table law (fields: scale)"),
        "{e}"
    );
    std::fs::write(dir.join("spring.csv"), "q,force\n0.1,0\n1,-1\n").unwrap();
    let e = table_lib(&dir, "").unwrap_err().to_string();
    assert!(
        e.contains("must cover q = 0") && e.contains("q = 0 is outside the table's range [0.1, 1]"),
        "{e}"
    );
    assert!(table_lib(&dir, "extrapolate = \"linear\"").is_ok());
    let e = Library::from_toml(
        "t.toml",
        &lib_text("law = \"table\"", &[("scale", 1.0, 0.0, 2.0)]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("table: missing"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn several_parameters_and_scales_bind_an_expression() {
    let c = user(
        "law = \"expression\"\nforce = \"-k * q - kn * q^3 - c * qd\"\nfixed = { c = 0.05 }",
        &[("k", 1.0, 0.0, 10.0), ("kn", 0.5, 0.0, 10.0)],
    );
    assert_eq!(c.law_fields(), ["k", "kn", "c"]);
    let law = c.force_law(&values(&[("kn", 2.0), ("k", 3.0)])).unwrap();
    let (q, qd) = (0.4, -0.2);
    assert!(close(
        law.force(q, qd),
        -3.0 * q - 2.0 * q * q * q - 0.05 * qd,
        1e-15
    ));
    assert!(c.force_law(&values(&[("kn", 11.0)])).is_err());
    assert!(c.force_law(&values(&[("c", 1.0)])).is_err());
    // a parameter with a field and a scale
    let text = lib_text("law = \"expression\"\nforce = \"kneg * q\"", &[])
        + "\n[[component.parameter]]\nname = \"k\"\nunit = \"N m/rad\"\ndefault = 1.0\nbounds = [0.0, 5.0]\nfield = \"kneg\"\nscale = -1.0\n";
    let lib = Library::from_toml("f.toml", &text).unwrap();
    let c = lib.get("user").unwrap();
    assert_eq!(c.classes(), [Family::Spiral, Family::Centre]);
    let law = c.force_law(&values(&[("k", 4.0)])).unwrap();
    assert_eq!(law.force(0.5, 0.0), -2.0);
}

#[test]
fn random_table_text_never_panics() {
    let alphabet: Vec<char> = "qdforce,\t\n#.-0123456789einaf \"".chars().collect();
    let mut s: u64 = 0x1234_5678_9abc_def1;
    for _ in 0..5000 {
        let mut text = String::from(if s.is_multiple_of(3) {
            "q,qd,force\n"
        } else {
            "q,force\n"
        });
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
        for _ in 0..(s >> 58) {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            text.push(alphabet[(s >> 33) as usize % alphabet.len()]);
        }
        if let Ok(t) = table_file::parse(&text, TableExtrapolation::Linear) {
            let _ = (
                t.eval(0.0, 0.0),
                t.eval(1e9, -1e9),
                t.out_of_range(f64::NAN, 0.0),
            );
        }
    }
}
