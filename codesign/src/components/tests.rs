//! Unit tests of the library format, its validation and the force-law mapping.

use super::library::EMBEDDED_NAME;
use super::*;
use crate::component_law::ForceLaw;
use crate::fit::Family;

/// A valid one-component library whose component table is `body` (after the name line).
fn one(body: &str) -> String {
    format!("[[component]]\nname = \"foo\"\n{body}")
}

const SPRING: &str = r#"domain = "rotational"
description = "a test spring"
law = "linear"
fixed = { c = 0.0, q0 = 0.0 }
classes = ["spiral", "centre"]
energy = "k q^2 / 2"

[[component.parameter]]
name = "k"
unit = "N m/rad"
default = 1.0
bounds = [0.0, 10.0]
"#;

fn invalid_err(text: &str) -> String {
    match Library::from_toml("my.toml", text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_embedded_component_builds_its_law_at_defaults_and_bounds() {
    let lib = Library::embedded();
    assert!(lib.len() >= 16, "{:?}", lib.names());
    for c in lib.components() {
        assert_eq!(c.source(), EMBEDDED_NAME);
        let law = c.default_law();
        assert_eq!(c.force_law(&[]).unwrap(), law, "{}", c.name());
        // the law is the declared kind
        let kind = match law {
            ForceLaw::Linear { .. } => LawKind::Linear,
            ForceLaw::Duffing { .. } => LawKind::Duffing,
            ForceLaw::Magnet { .. } => LawKind::Magnet,
            ForceLaw::Expression(_) => LawKind::Expression,
            ForceLaw::Table(_) => LawKind::Table,
        };
        assert_eq!(kind, c.law(), "{}", c.name());
        for p in c.params() {
            for v in [p.bounds.0, p.bounds.1, p.default] {
                let law = c.force_law(&[(p.name.clone(), v)]).unwrap();
                for q in [-0.3, 0.0, 0.02, 0.7] {
                    assert!(law.force(q, 0.1).is_finite(), "{} {}={v}", c.name(), p.name);
                }
            }
        }
        // magnets: d > 0, polarity +-1 everywhere in the box
        if let ForceLaw::Magnet {
            d, polarity, f_max, ..
        } = law
        {
            assert!(
                d > 0.0 && f_max >= 0.0 && polarity.abs() == 1.0,
                "{}",
                c.name()
            );
        }
    }
}

#[test]
fn embedded_library_has_the_required_components_and_domains() {
    let lib = Library::embedded();
    for name in [
        "torsional_spring",
        "linear_spring",
        "rotary_damper",
        "linear_damper",
        "visco_elastic_rotational",
        "visco_elastic_translational",
        "duffing_spring",
        "duffing_spring_rotational",
        "magnet_attracting",
        "magnet_repelling",
        "negative_stiffness",
        "capacitor",
        "resistor",
    ] {
        assert!(lib.get(name).is_some(), "missing {name}");
    }
    for d in Domain::ALL {
        assert!(
            lib.components().iter().any(|c| c.domain() == d),
            "no {d} component"
        );
    }
    // every class of Table 1 is rendered by some component
    for f in Family::ALL {
        assert!(
            lib.components().iter().any(|c| c.renders(f)),
            "nothing renders {f}"
        );
    }
}

#[test]
fn elastic_dissipative_and_destabilising_components_render_their_classes() {
    let lib = Library::embedded();
    let classes = |n: &str| lib.get(n).unwrap().classes().to_vec();
    use Family::*;
    assert_eq!(classes("torsional_spring"), [Spiral, Centre]);
    assert_eq!(classes("rotary_damper"), [Node, Improper, Star]);
    assert_eq!(
        classes("visco_elastic_rotational"),
        [Spiral, Improper, Node]
    );
    assert_eq!(classes("negative_stiffness"), [Saddle]);
    assert_eq!(classes("magnet_repelling"), [Saddle]);
    // the signs of the laws agree: restoring for springs, destabilising for the saddle makers
    for (n, restoring) in [
        ("torsional_spring", true),
        ("magnet_attracting", true),
        ("negative_stiffness", false),
        ("magnet_repelling", false),
    ] {
        let law = lib.get(n).unwrap().default_law();
        let (_, k, _) = law.linearise(0.0);
        assert_eq!(k > 0.0, restoring, "{n}: k_eff = {k}");
    }
    let (_, _, c) = lib
        .get("linear_damper")
        .unwrap()
        .default_law()
        .linearise(0.0);
    assert!(c > 0.0);
}

#[test]
fn field_and_scale_map_parameters_onto_the_law() {
    let lib = Library::embedded();
    let neg = lib.get("negative_stiffness").unwrap();
    assert_eq!(
        neg.force_law(&[("k".into(), 7.0)]).unwrap(),
        ForceLaw::Linear {
            k: -7.0,
            c: 0.0,
            q0: 0.0
        }
    );
    let cap = lib.get("capacitor").unwrap();
    assert_eq!(cap.param("elastance").unwrap().field, "k");
    assert_eq!(
        cap.force_law(&[("elastance".into(), 1.0e4)]).unwrap(),
        ForceLaw::Linear {
            k: 1.0e4,
            c: 0.0,
            q0: 0.0
        }
    );
    let rc = lib.get("rc_series").unwrap();
    assert_eq!(
        rc.force_law(&[("R".into(), 5.0), ("elastance".into(), 200.0)])
            .unwrap(),
        ForceLaw::Linear {
            k: 200.0,
            c: 5.0,
            q0: 0.0
        }
    );
    // a parameter not given takes its default
    let ve = lib.get("visco_elastic_rotational").unwrap();
    let d = ve.param("c").unwrap().default;
    assert_eq!(
        ve.force_law(&[("k".into(), 9.0)]).unwrap(),
        ForceLaw::Linear {
            k: 9.0,
            c: d,
            q0: 0.0
        }
    );
    let rep = lib.get("magnet_repelling").unwrap();
    assert_eq!(
        rep.force_law(&[("f_max".into(), 3.0), ("d".into(), 0.05)])
            .unwrap(),
        ForceLaw::Magnet {
            f_max: 3.0,
            d: 0.05,
            q0: 0.0,
            polarity: -1.0
        }
    );
    // fields set by neither fixed nor a parameter are 0
    let text = one(
        "domain = \"translational\"\ndescription = \"x\"\nlaw = \"duffing\"\nclasses = [\"spiral\"]\nenergy = \"e\"\n\
         [[component.parameter]]\nname = \"hardening\"\nunit = \"N/m^3\"\ndefault = 2.0\nbounds = [0.0, 4.0]\nfield = \"k3\"\nscale = 0.5\n",
    );
    let lib = Library::from_toml("d.toml", &text).unwrap();
    assert_eq!(
        lib.get("foo").unwrap().default_law(),
        ForceLaw::Duffing {
            k: 0.0,
            k3: 1.0,
            c: 0.0
        }
    );
}

#[test]
fn force_law_rejects_unknown_repeated_and_inadmissible_values() {
    let lib = Library::embedded();
    let s = lib.get("torsional_spring").unwrap();
    let e = s.force_law(&[("kk".into(), 1.0)]).unwrap_err();
    assert!(matches!(e, ComponentError::UnknownParameter { .. }));
    assert_eq!(
        e.to_string(),
        "component \"torsional_spring\": unknown parameter \"kk\" (its parameters: k)"
    );
    let e = s
        .force_law(&[("k".into(), 1.0), ("k".into(), 2.0)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("parameter k: is given more than once"), "{e}");
    let e = s.force_law(&[("k".into(), 101.0)]).unwrap_err().to_string();
    assert_eq!(
        e,
        "component \"torsional_spring\": parameter k: value 101 is outside its bounds [0, 100] N m/rad"
    );
    let e = s
        .force_law(&[("k".into(), f64::NAN)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("not finite"), "{e}");
    // bounds are inclusive
    assert!(s.force_law(&[("k".into(), 0.0)]).is_ok());
    assert!(s.force_law(&[("k".into(), 100.0)]).is_ok());
}

#[test]
fn a_user_file_adds_and_replaces_components() {
    let mut lib = Library::embedded();
    let n0 = lib.len();
    let pos = lib
        .names()
        .iter()
        .position(|n| *n == "torsional_spring")
        .unwrap();
    let text = format!(
        "[[component]]\nname = \"torsional_spring\"\n{}\n[[component]]\nname = \"bar\"\n{}",
        SPRING.replace("[0.0, 10.0]", "[0.0, 3.0]"),
        SPRING
    );
    lib.extend(Library::from_toml("user.toml", &text).unwrap());
    assert_eq!(lib.len(), n0 + 1);
    assert_eq!(lib.names()[pos], "torsional_spring");
    let t = lib.get("torsional_spring").unwrap();
    assert_eq!(t.source(), "user.toml");
    assert_eq!(t.param("k").unwrap().bounds, (0.0, 3.0));
    assert_eq!(lib.names().last(), Some(&"bar"));
    // the embedded library itself is untouched
    assert_eq!(
        Library::embedded()
            .get("torsional_spring")
            .unwrap()
            .param("k")
            .unwrap()
            .bounds,
        (0.0, 100.0)
    );
}

#[test]
fn the_library_round_trips_through_its_file_format() {
    let lib = Library::embedded();
    let text = lib.to_toml();
    let back = Library::from_toml(EMBEDDED_NAME, &text).unwrap();
    assert_eq!(back, lib);
}

#[test]
fn syntax_and_type_errors_are_located() {
    let text = one(&SPRING.replace("unit = \"N m/rad\"", "unit = \"N m/rad\"\nunits = \"x\""));
    let e = invalid_err(&text);
    assert!(e.starts_with("my.toml:"), "{e}");
    assert!(e.contains("component[0].parameter[0]"), "{e}");
    assert!(e.contains("units"), "{e}");

    let e = invalid_err(&one(&SPRING.replace("\"centre\"]", "\"circle\"]")));
    assert!(e.starts_with("my.toml:7:"), "{e}");
    assert!(
        e.contains("component[0].classes") && e.contains("circle"),
        "{e}"
    );

    let e = invalid_err(&one(&SPRING.replace("law = \"linear\"", "law = \"cubic\"")));
    assert!(e.contains("component[0].law") && e.contains("cubic"), "{e}");

    let e = invalid_err(&one(
        &SPRING.replace("domain = \"rotational\"", "domain = \"thermal\"")
    ));
    assert!(
        e.contains("component[0].domain") && e.contains("thermal"),
        "{e}"
    );

    let e = invalid_err(&one(&SPRING.replace("default = 1.0", "default = \"one\"")));
    assert!(e.contains("component[0].parameter[0].default"), "{e}");

    // an omitted energy form is derived from the law
    let lib = Library::from_toml(
        "my.toml",
        &one(&SPRING.replace("energy = \"k q^2 / 2\"\n", "")),
    )
    .unwrap();
    assert_eq!(
        lib.get("foo").unwrap().energy(),
        "elastic potential (a well) (derived from the law)"
    );

    let e = invalid_err("[[component]\nname = 1");
    assert!(e.starts_with("my.toml:1:"), "{e}");

    let e = invalid_err("");
    assert_eq!(
        e,
        "my.toml: component: the library has no [[component]] tables"
    );
}

#[test]
fn each_validation_rule_names_file_component_and_key() {
    let cases: Vec<(String, &str)> = vec![
        (
            one(&SPRING.replace("bounds = [0.0, 10.0]", "bounds = [5.0, 1.0]")),
            "my.toml: component[0] \"foo\": parameter k: bounds: [5, 1] must satisfy lo < hi",
        ),
        (
            one(&SPRING.replace("bounds = [0.0, 10.0]", "bounds = [0.0, 10.0, 20.0]")),
            "parameter k: bounds: expected [lo, hi], got 3 values",
        ),
        (
            one(&SPRING.replace("bounds = [0.0, 10.0]", "bounds = [0.0, inf]")),
            "parameter k: bounds: [0, inf] must be finite",
        ),
        (
            one(&SPRING.replace("default = 1.0", "default = 11.0")),
            "parameter k: default: 11 must lie inside bounds [0, 10]",
        ),
        (
            one(&SPRING.replace(
                "fixed = { c = 0.0, q0 = 0.0 }",
                "fixed = { c = 0.0, k = 0.0 }",
            )),
            "parameter k: field: sets law field k, which fixed.k also sets",
        ),
        (
            one(&SPRING.replace(
                "fixed = { c = 0.0, q0 = 0.0 }",
                "fixed = { c = 0.0, k3 = 1.0 }",
            )),
            "fixed.k3: is not a field of the linear law (fields: k, c, q0)",
        ),
        (
            one(&SPRING.replace("fixed = { c = 0.0, q0 = 0.0 }", "fixed = { c = nan }")),
            "fixed.c: value NaN is not finite",
        ),
        (
            one(&SPRING.replace("name = \"k\"", "name = \"stiffness\"")),
            "parameter stiffness: field (defaults to the parameter's name): \"stiffness\" is not a field",
        ),
        (
            one(&SPRING.replace("unit = \"N m/rad\"", "unit = \" \"")),
            "parameter k: unit: must not be empty",
        ),
        (
            one(&SPRING.replace("bounds = [0.0, 10.0]", "bounds = [0.0, 10.0]\nscale = 0.0")),
            "parameter k: scale: value 0: expected a finite, non-zero number",
        ),
        (
            one(&SPRING.replace("classes = [\"spiral\", \"centre\"]", "classes = []")),
            "classes: must list at least one portrait class",
        ),
        (
            one(&SPRING.replace(
                "classes = [\"spiral\", \"centre\"]",
                "classes = [\"spiral\", \"spiral\"]",
            )),
            "classes: lists spiral twice",
        ),
        (
            one(&SPRING.replace("description = \"a test spring\"", "description = \"\"")),
            "description: must not be empty",
        ),
        (
            one(&SPRING.replace("energy = \"k q^2 / 2\"", "energy = \"  \"")),
            "energy: must not be empty",
        ),
        (
            one(SPRING.split("[[component.parameter]]").next().unwrap()),
            "parameter: a component needs at least one tunable",
        ),
        (
            format!(
                "[[component]]\nname = \"foo\"\n{SPRING}\n[[component.parameter]]\nname = \"k\"\nunit = \"N m/rad\"\ndefault = 1.0\nbounds = [0.0, 2.0]\n"
            ),
            "parameter k: duplicate parameter name",
        ),
        (
            format!("[[component]]\nname = \"two words\"\n{SPRING}"),
            "component[0] \"two words\": name: expected an ASCII letter",
        ),
        (
            format!(
                "[[component]]\nname = \"foo\"\n{SPRING}\n[[component]]\nname = \"foo\"\n{SPRING}"
            ),
            "my.toml: component[1] \"foo\": name: duplicate component name (also component[0])",
        ),
    ];
    for (text, needle) in cases {
        let e = invalid_err(&text);
        assert!(e.contains(needle), "expected {needle:?} in: {e}");
        assert!(e.starts_with("my.toml: component"), "{e}");
    }
}

#[test]
fn magnet_rules() {
    let magnet = |fixed: &str, params: &str| {
        one(&format!(
            "domain = \"translational\"\ndescription = \"m\"\nlaw = \"magnet\"\nfixed = {{ {fixed} }}\nclasses = [\"spiral\"]\nenergy = \"e\"\n{params}"
        ))
    };
    let fmax = "[[component.parameter]]\nname = \"f_max\"\nunit = \"N\"\ndefault = 1.0\nbounds = [0.0, 5.0]\n";
    let dpar = |lo: f64, scale: f64| {
        format!(
            "[[component.parameter]]\nname = \"d\"\nunit = \"m\"\ndefault = 0.5\nbounds = [{lo:?}, 1.0]\nscale = {scale:?}\n"
        )
    };
    // valid: d fixed, or tunable with a positive range
    assert!(Library::from_toml("m.toml", &magnet("polarity = 1.0, d = 0.1", fmax)).is_ok());
    assert!(
        Library::from_toml(
            "m.toml",
            &magnet("polarity = -1.0", &format!("{fmax}{}", dpar(0.01, 1.0)))
        )
        .is_ok()
    );
    let cases = [
        (
            magnet("d = 0.1", fmax),
            "fixed.polarity: missing: a magnet must fix polarity",
        ),
        (
            magnet("polarity = 0.5, d = 0.1", fmax),
            "fixed.polarity: value 0.5: must be 1 (attracting) or -1 (repelling)",
        ),
        (
            magnet("polarity = 1.0", fmax),
            "fixed.d: missing: the magnet's length scale d",
        ),
        (
            magnet("polarity = 1.0, d = 0.0", fmax),
            "fixed.d: value 0: the field's length scale d must be > 0",
        ),
        (
            magnet("polarity = 1.0, d = 0.1, f_max = -1.0", &dpar(0.1, 1.0)),
            "fixed.f_max: value -1: the peak force f_max must be >= 0",
        ),
        (
            magnet("polarity = 1.0", &format!("{fmax}{}", dpar(0.0, 1.0))),
            "parameter d: bounds: [0, 1] give law field d = 0 at an end",
        ),
        (
            magnet("polarity = 1.0", &format!("{fmax}{}", dpar(0.1, -1.0))),
            "parameter d: bounds: [0.1, 1] give law field d = -0.1 at an end",
        ),
        (
            magnet(
                "d = 0.1",
                &format!(
                    "{fmax}[[component.parameter]]\nname = \"polarity\"\nunit = \"1\"\ndefault = 0.5\nbounds = [0.0, 1.0]\n"
                ),
            ),
            "parameter polarity: field: the magnet's polarity is not tunable",
        ),
    ];
    for (text, needle) in cases {
        let e = invalid_err(&text);
        assert!(e.contains(needle), "expected {needle:?} in: {e}");
        assert!(e.starts_with("my.toml: component[0] \"foo\": "), "{e}");
    }
}
