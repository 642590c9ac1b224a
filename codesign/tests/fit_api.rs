//! The library API of steps 1-2: settings as a `[fit]` table, typed errors, determinism, the
//! fitted template's evaluation, and the real recording.

use codesign::data::{ColumnRef, Selection};
use codesign::fit::{
    DecisionRule, Family, FitError, FitSettings, Portrait, SavitzkyGolay, Window, classify,
    derivative,
};

fn spiral(n: usize, dt: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let q = t
        .iter()
        .map(|&t| (-0.3 * t).exp() * (4.0 * t).cos())
        .collect();
    let qd = t
        .iter()
        .map(|&t| (-0.3 * t).exp() * (-0.3 * (4.0 * t).cos() - 4.0 * (4.0 * t).sin()))
        .collect();
    (t, q, qd)
}

#[test]
fn settings_deserialise_from_a_fit_table() {
    let s: FitSettings = toml::from_str(
        "families = [\"spiral\", \"centre\"]\nwindow = { from = 0.5 }\nrule = \"aic\"\nnormalise = true\n",
    )
    .unwrap();
    assert_eq!(s.families, vec![Family::Spiral, Family::Centre]);
    assert_eq!(s.window, Window::From(0.5));
    assert_eq!(s.rule, DecisionRule::Aic);
    assert!(s.normalise);
    assert_eq!(s.starts, FitSettings::default().starts);
    let s: FitSettings = toml::from_str("window = \"from_peak_velocity\"").unwrap();
    assert_eq!(s.window, Window::FromPeakVelocity);
    let e = toml::from_str::<FitSettings>("famlies = [\"spiral\"]").unwrap_err();
    assert!(e.to_string().contains("famlies"), "{e}");
    assert!(toml::from_str::<FitSettings>("families = [\"spiril\"]").is_err());
}

#[test]
fn bad_settings_and_data_are_typed_errors() {
    let (t, q, qd) = spiral(500, 0.01);
    let p = Portrait::new(&t, &q, &qd);
    let bad = |s: FitSettings| classify(&p, &s).unwrap_err();
    assert!(matches!(
        bad(FitSettings {
            families: vec![],
            ..Default::default()
        }),
        FitError::Setting {
            name: "families",
            ..
        }
    ));
    assert!(matches!(
        bad(FitSettings {
            families: vec![Family::Star, Family::Star],
            ..Default::default()
        }),
        FitError::Setting {
            name: "families",
            ..
        }
    ));
    assert!(matches!(
        bad(FitSettings {
            w_min: Some(-1.0),
            ..Default::default()
        }),
        FitError::Setting { name: "w_min", .. }
    ));
    assert!(matches!(
        bad(FitSettings {
            w_min: Some(1e6),
            ..Default::default()
        }),
        FitError::Setting { name: "w_min", .. }
    ));
    assert!(matches!(
        bad(FitSettings {
            delta: Some(f64::NAN),
            ..Default::default()
        }),
        FitError::Setting { name: "delta", .. }
    ));
    assert!(matches!(
        bad(FitSettings {
            starts: 0,
            ..Default::default()
        }),
        FitError::Setting { name: "starts", .. }
    ));
    assert!(matches!(
        bad(FitSettings {
            window: Window::From(9.0),
            ..Default::default()
        }),
        FitError::WindowOutside { .. }
    ));
    let s = FitSettings::default();
    let short = Portrait::new(&t[..10], &q[..10], &qd[..10]);
    assert!(matches!(
        classify(&short, &s),
        Err(FitError::TooFewSamples {
            found: 10,
            needed: 20
        })
    ));
    assert!(matches!(
        classify(&Portrait::new(&t, &q, &qd[..5]), &s),
        Err(FitError::LengthMismatch { .. })
    ));
    let mut qn = q.clone();
    qn[7] = f64::NAN;
    assert_eq!(
        classify(&Portrait::new(&t, &qn, &qd), &s).unwrap_err(),
        FitError::NonFinite {
            column: "q",
            index: 7
        }
    );
    let mut tb = t.clone();
    tb[9] = tb[8];
    assert!(matches!(
        classify(&Portrait::new(&tb, &q, &qd), &s),
        Err(FitError::TimeNotIncreasing { index: 9, .. })
    ));
    let flat = vec![2.0; t.len()];
    assert_eq!(
        classify(&Portrait::new(&t, &flat, &qd), &s).unwrap_err(),
        FitError::ConstantSignal { column: "q" }
    );
}

#[test]
fn results_do_not_depend_on_parallelism() {
    let (t, q, qd) = spiral(2001, 0.004);
    let noisy: Vec<f64> = q
        .iter()
        .enumerate()
        .map(|(i, v)| v + 0.01 * ((i * 7919) % 101) as f64 / 101.0)
        .collect();
    let p = Portrait::new(&t, &noisy, &qd);
    let a = classify(
        &p,
        &FitSettings {
            parallel: true,
            ..Default::default()
        },
    )
    .unwrap();
    let b = classify(
        &p,
        &FitSettings {
            parallel: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(a.to_json().to_string(), b.to_json().to_string());
    for f in Family::ALL {
        assert_eq!(a.cost(f).to_bits(), b.cost(f).to_bits());
    }
}

#[test]
fn fitted_template_evaluates_and_normalisation_keeps_data_units() {
    let (t, q, qd) = spiral(1001, 0.004);
    let q5: Vec<f64> = q.iter().map(|v| 5.0 * v).collect();
    let qd5: Vec<f64> = qd.iter().map(|v| 5.0 * v).collect();
    let p = Portrait::new(&t, &q5, &qd5);
    let plain = classify(&p, &FitSettings::default()).unwrap();
    let norm = classify(
        &p,
        &FitSettings {
            normalise: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(norm.best, Family::Spiral);
    assert!((norm.window.scale - 5.0).abs() < 1e-12);
    let (fa, fb) = (plain.best_fit(), norm.best_fit());
    assert!((fa.param("a").unwrap() - fb.param("a").unwrap()).abs() < 1e-6);
    assert!((fa.param("a").unwrap() - 5.0).abs() < 1e-6);
    // C scales with the square of the amplitude.
    assert!((plain.cost(Family::Centre) / norm.cost(Family::Centre) - 25.0).abs() < 1e-3);
    let (qh, qdh) = fb.evaluate(&t);
    for i in (0..t.len()).step_by(50) {
        assert!((qh[i] - q5[i]).abs() < 1e-6 && (qdh[i] - qd5[i]).abs() < 1e-5);
    }
}

#[test]
fn window_from_a_time_restarts_the_template_clock() {
    let (t, q, qd) = spiral(1501, 0.004);
    let c = classify(
        &Portrait::new(&t, &q, &qd),
        &FitSettings {
            window: Window::From(1.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(c.window.start_index, 250);
    let f = c.best_fit();
    // e^{-0.3 (t' + 1)} cos(4 (t' + 1)): the amplitude at the new origin is e^{-0.3} cos 4.
    assert!((f.param("a").unwrap() - (-0.3f64).exp() * 4.0f64.cos()).abs() < 1e-6);
    let (qh, _) = f.evaluate(&t[250..]);
    assert!((qh[100] - q[350]).abs() < 1e-8);
}

#[test]
fn unstable_variants_when_asked() {
    let t: Vec<f64> = (0..1001).map(|i| i as f64 * 0.004).collect();
    let q: Vec<f64> = t
        .iter()
        .map(|&t| (0.25 * t).exp() * (3.0 * t).sin())
        .collect();
    let qd: Vec<f64> = t
        .iter()
        .map(|&t| (0.25 * t).exp() * (0.25 * (3.0 * t).sin() + 3.0 * (3.0 * t).cos()))
        .collect();
    let c = classify(
        &Portrait::new(&t, &q, &qd),
        &FitSettings {
            include_unstable: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(c.best, Family::Spiral);
    assert!(!c.stable);
    assert!((c.best_fit().param("chi").unwrap() - 0.25).abs() < 1e-6);
    assert!(c.agree);
}

#[test]
fn real_free_swing_recording() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures/fit_free_swing_01.csv");
    let rec = codesign::data::read(&path, &Default::default()).unwrap();
    let sel = Selection {
        q: Some(ColumnRef::Name("angle_deg".into())),
        ..Selection::default()
    };
    let s = rec.select(&sel).unwrap();
    let (t, q) = (&s.t[..], &s.q[..]);
    assert_eq!(t.len(), 4000);
    let qd = derivative(t, q, &SavitzkyGolay::default()).unwrap();
    let c = classify(
        &Portrait::new(t, q, &qd),
        &FitSettings {
            window: Window::From(0.356),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(c.window.start_index, 356);
    assert_eq!(c.best, Family::Spiral);
    assert_eq!(c.paper_argmin, Family::Spiral);
    assert!(c.agree, "linear model {:?}", c.linear_model);
    let f = c.best_fit();
    let (chi, w) = (f.param("chi").unwrap(), f.param("w").unwrap());
    assert!(chi < 0.0 && chi > -1.0, "chi {chi}");
    let half = std::f64::consts::PI / w;
    assert!((0.29..=0.38).contains(&half), "half period {half}");
    // Decay per half swing: the README says about 0.89 (large swings of a real pendulum are
    // not exactly a linear spiral, so allow a band).
    let ratio = (chi * half).exp();
    assert!((0.85..0.95).contains(&ratio), "decay ratio {ratio}");
    // The spiral beats the centre clearly (the swing decays).
    assert!(c.cost(Family::Spiral) < 0.7 * c.cost(Family::Centre));
}
