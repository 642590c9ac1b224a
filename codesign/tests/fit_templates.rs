//! The template families: analytic derivatives against finite differences, the velocity rows
//! against the time derivative of the position rows, and the boxes keeping each family in its
//! class.

use codesign::fit::basis::Grid;
use codesign::fit::linear_model::class_of;
use codesign::fit::{Family, Hints, Scales, Variant, template};

fn scales() -> Scales {
    Scales {
        span: 4.0,
        dt: 0.01,
        w_min: std::f64::consts::PI / 4.0,
        w_max: 300.0,
        delta: 0.25,
        decay_max: 100.0,
        growth_max: 7.5,
    }
}

/// A point inside the box of each family variant.
fn theta(f: Family, v: Variant) -> Vec<f64> {
    let s = match v {
        Variant::Stable => -1.0,
        Variant::Unstable => 1.0,
    };
    match f {
        Family::Spiral => vec![0.7 * s, 3.1],
        Family::Centre => vec![2.3],
        Family::Star | Family::Improper => vec![0.9 * s],
        Family::Node => match v {
            Variant::Stable => vec![-0.6, 1.7],
            Variant::Unstable => vec![0.4, 1.1],
        },
        Family::Saddle => vec![-1.3, 0.6],
    }
}

/// An uneven grid (direct evaluation) and a uniform one (recurrences).
fn grids() -> [Grid; 2] {
    let uneven: Vec<f64> = (0..300)
        .map(|i| i as f64 * 0.013 + 0.004 * ((i * 7) % 5) as f64)
        .collect();
    let uniform: Vec<f64> = (0..401).map(|i| i as f64 * 0.01).collect();
    [Grid::new(&uneven), Grid::new(&uniform)]
}

fn columns(f: Family, th: &[f64], g: &Grid) -> Vec<f64> {
    let tpl = template(f);
    let mut phi = vec![0.0; 2 * g.len() * tpl.n_linear()];
    tpl.columns(th, g, &mut phi);
    phi
}

#[test]
fn parameter_derivatives_match_finite_differences() {
    for f in Family::ALL {
        let tpl = template(f);
        for &v in tpl.variants() {
            for g in grids() {
                let th = theta(f, v);
                let (k, p, m) = (tpl.n_linear(), tpl.n_nonlinear(), 2 * g.len());
                let phi = columns(f, &th, &g);
                let mut dphi = vec![0.0; p * k * m];
                tpl.derivatives(&th, &g, &phi, &mut dphi);
                for j in 0..p {
                    let h = 1e-6 * th[j].abs().max(1.0);
                    let (mut tp, mut tm) = (th.clone(), th.clone());
                    tp[j] += h;
                    tm[j] -= h;
                    let (fp, fm) = (columns(f, &tp, &g), columns(f, &tm, &g));
                    for l in 0..k {
                        for i in 0..m {
                            let fd = (fp[l * m + i] - fm[l * m + i]) / (2.0 * h);
                            let an = dphi[(j * k + l) * m + i];
                            let scale = 1.0 + fd.abs().max(an.abs());
                            assert!(
                                (fd - an).abs() < 1e-6 * scale,
                                "{f} {v:?} d/dtheta{j} col {l} row {i}: fd {fd} vs {an}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn velocity_rows_are_time_derivatives() {
    for f in Family::ALL {
        let tpl = template(f);
        for &v in tpl.variants() {
            let th = theta(f, v);
            let t: Vec<f64> = (0..50).map(|i| 0.05 + i as f64 * 0.07).collect();
            let h = 1e-6;
            let shift = |d: f64| Grid {
                t: t.iter().map(|x| x + d).collect(),
                step: None,
            };
            let (g, gp, gm) = (shift(0.0), shift(h), shift(-h));
            let (c, cp, cm) = (
                columns(f, &th, &g),
                columns(f, &th, &gp),
                columns(f, &th, &gm),
            );
            let n = t.len();
            for l in 0..tpl.n_linear() {
                for i in 0..n {
                    let fd = (cp[l * 2 * n + i] - cm[l * 2 * n + i]) / (2.0 * h);
                    let an = c[l * 2 * n + n + i];
                    assert!(
                        (fd - an).abs() < 1e-6 * (1.0 + an.abs()),
                        "{f} {v:?} col {l} t {}: {fd} vs {an}",
                        t[i]
                    );
                }
            }
        }
    }
}

#[test]
fn boxes_keep_each_family_in_its_class() {
    let s = scales();
    for f in Family::ALL {
        let tpl = template(f);
        for &v in tpl.variants() {
            let (lo, hi) = tpl.bounds(&s, v);
            // Corners and interior points of the box (infinite edges clipped).
            for a in [0.0, 0.1, 0.5, 0.9, 1.0] {
                for b in [0.0, 0.3, 1.0] {
                    let th: Vec<f64> = (0..tpl.n_nonlinear())
                        .map(|j| {
                            let x = if j == 0 { a } else { b };
                            lo[j] + x * (hi[j] - lo[j])
                        })
                        .collect();
                    let ev = tpl.eigenvalues(&th);
                    match f {
                        Family::Spiral | Family::Centre => {
                            assert!(
                                ev[0].im.abs() >= s.w_min && ev[0].im == -ev[1].im,
                                "{f} {th:?}"
                            );
                            if f == Family::Centre {
                                assert_eq!(ev[0].re, 0.0);
                            }
                        }
                        Family::Star | Family::Improper => assert_eq!(ev[0], ev[1]),
                        Family::Node => {
                            assert!(ev[0].re * ev[1].re >= 0.0, "{f} {v:?} {th:?}: {ev:?}");
                            assert!((ev[0].re - ev[1].re).abs() >= s.delta * (1.0 - 1e-12));
                        }
                        Family::Saddle => {
                            assert!(ev[0].re < 0.0 && ev[1].re > 0.0, "{th:?}");
                            assert!((ev[0].re - ev[1].re).abs() >= s.delta);
                        }
                    }
                    if matches!(v, Variant::Stable) && f != Family::Saddle {
                        assert!(ev.iter().all(|e| e.re <= 0.0), "{f} {th:?}");
                    }
                    if matches!(v, Variant::Unstable) {
                        assert!(ev.iter().all(|e| e.re >= 0.0), "{f} {th:?}");
                    }
                }
            }
            // Candidate starts lie inside the box.
            for st in tpl.starts(&s, &Hints::default(), v) {
                for j in 0..st.len() {
                    assert!(st[j] >= lo[j] && st[j] <= hi[j], "{f} {v:?} start {st:?}");
                }
            }
        }
    }
}

#[test]
fn eigenvalue_classes_match_the_families() {
    use num_complex::Complex64 as C;
    let s = scales();
    let class = |ev: [C; 2]| class_of(ev, false, s.span, s.w_min, s.delta);
    assert_eq!(
        class([C::new(-0.5, 3.0), C::new(-0.5, -3.0)]),
        Family::Spiral
    );
    assert_eq!(class([C::new(0.0, 3.0), C::new(0.0, -3.0)]), Family::Centre);
    assert_eq!(
        class([C::new(-1.0, 0.0), C::new(-1.1, 0.0)]),
        Family::Improper
    );
    assert_eq!(class([C::new(-1.0, 0.0), C::new(-3.0, 0.0)]), Family::Node);
    assert_eq!(class([C::new(-1.0, 0.0), C::new(0.5, 0.0)]), Family::Saddle);
    assert_eq!(
        class_of([C::new(-1.0, 0.0); 2], true, s.span, s.w_min, s.delta),
        Family::Star
    );
    // The named parameters carry the paper's names.
    let names: Vec<&str> = template(Family::Node)
        .params(&[-0.5, 1.0], &[1.0, 2.0])
        .iter()
        .map(|p| p.0)
        .collect();
    assert_eq!(names, ["l1", "l2", "a", "b"]);
    assert_eq!(Family::Improper.to_string(), "improper");
}
