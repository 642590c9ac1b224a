//! Step 3: rank the library's components for a portrait class at a DoF.
//!
//! The candidates are the components that list the class. They are ordered, most suitable
//! first, by:
//! 1. domain: the DoF's own mechanical domain (rotational for an angular DoF, translational
//!    otherwise), then the other mechanical domain (it needs a transmission to act on the DoF),
//!    then electrical analogues;
//! 2. the class's position in the component's list (its primary class first);
//! 3. then, to break ties: the simpler law (linear or an affine expression, then Duffing, then
//!    a magnet, a nonlinear expression or a table), fewer tunable parameters (step 4 searches
//!    fewer dimensions), and the name.
//!
//! The score follows the same keys: `w_domain * (1 - position / 12) * (1 - 0.02 law - 0.01
//! (min(n_params, 3) - 1))`, with `w_domain` = 1, 0.5, 0.25 for the three domain tiers, `law` =
//! 0, 1, 2 as in key 3 and `n_params` the number of tunable parameters. A class has at most six
//! positions, so the score never reorders the domain tiers, and the law/parameter factor (at
//! least 0.94) never outweighs one class position; the order is the score, descending, with
//! equal scores by name.
//!
//! Where a component's classes were derived from its law (the file omits them), the reason
//! says so and gives the derivation.
//!
//! Linear laws rank before nonlinear ones of the same class because their portrait class does
//! not depend on the disturbance amplitude (a Duffing spring or a magnet renders its class only
//! near its operating point), and fewer parameters because step 4 then searches fewer dimensions.

use serde::{Deserialize, Serialize};

use super::{ClassOrigin, Component, Domain, LawKind, Library};
use crate::fit::Family;

/// A ranked candidate component for a class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Suggestion {
    /// Component name in the library.
    pub component: String,
    /// Suitability in `(0, 1]`, higher first (see the module docs of `rank`).
    pub score: f64,
    /// Why it is suggested, and where it ranks.
    pub reason: String,
}

/// Domain tier: 0 the DoF's own, 1 the other mechanical domain, 2 electrical.
fn tier(d: Domain, angular: bool) -> usize {
    match d {
        Domain::Electrical => 2,
        d if d == Domain::of_dof(angular) => 0,
        _ => 1,
    }
}

const TIER_WEIGHT: [f64; 3] = [1.0, 0.5, 0.25];

/// The law's simplicity rank: 0 affine, 1 Duffing, 2 any other nonlinear law.
fn law_rank(c: &Component) -> usize {
    match c.law() {
        LawKind::Linear => 0,
        LawKind::Duffing => 1,
        LawKind::Magnet | LawKind::Table => 2,
        LawKind::Expression if c.default_law().is_linear() => 0,
        LawKind::Expression => 2,
    }
}

/// The number of tunable parameters, as the score counts them (at most 3).
fn n_params(c: &Component) -> usize {
    c.params().len().min(3)
}

fn ordinal(n: usize) -> &'static str {
    match n {
        1 => "second",
        2 => "third",
        3 => "fourth",
        4 => "fifth",
        _ => "sixth",
    }
}

impl Library {
    /// The components that can render `class` at a DoF, most suitable first (see the module
    /// docs of `rank` for the order and the score). Deterministic for a given library.
    pub fn rank(&self, class: Family, angular: bool) -> Vec<Suggestion> {
        let mut cands: Vec<(usize, usize, &Component)> = self
            .components()
            .iter()
            .filter_map(|c| {
                c.classes()
                    .iter()
                    .position(|f| *f == class)
                    .map(|pos| (tier(c.domain(), angular), pos, c))
            })
            .collect();
        cands.sort_by(|a, b| {
            (a.0, a.1, law_rank(a.2), a.2.params().len())
                .cmp(&(b.0, b.1, law_rank(b.2), b.2.params().len()))
                .then_with(|| a.2.name().cmp(b.2.name()))
        });
        let dof = if angular {
            "an angular DoF"
        } else {
            "a translational DoF"
        };
        cands
            .into_iter()
            .map(|(t, pos, c)| {
                let domain = match t {
                    0 => format!("{} component, acts directly on {dof}", c.domain()),
                    1 => format!("{} component on {dof}: needs a transmission (lever, pulley, cable) to act on it", c.domain()),
                    _ => format!(
                        "electrical analogue (force-voltage): for {dof} only through an electromechanical transducer"
                    ),
                };
                let role = if pos == 0 {
                    format!("{class} is its primary class")
                } else {
                    format!("{class} is its {} class after {}", ordinal(pos), c.primary_class())
                };
                let origin = match c.class_origin() {
                    ClassOrigin::Derived(d) => format!(
                        "; classes derived from its law ({})",
                        d.explanation.split(':').next().unwrap_or_default()
                    ),
                    ClassOrigin::Declared => String::new(),
                };
                Suggestion {
                    component: c.name().to_string(),
                    score: TIER_WEIGHT[t]
                        * (1.0 - pos as f64 / 12.0)
                        * (1.0 - 0.02 * law_rank(c) as f64 - 0.01 * (n_params(c) as f64 - 1.0)),
                    reason: format!("{domain}; {role}; {}{origin}", c.energy()),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Descending score (a stable sort keeps equal scores in their order).
    fn by_score(a: &Suggestion, b: &Suggestion) -> std::cmp::Ordering {
        b.score.total_cmp(&a.score)
    }

    fn names(s: &[Suggestion]) -> Vec<&str> {
        s.iter().map(|x| x.component.as_str()).collect()
    }

    #[test]
    fn spiral_on_an_angular_dof_puts_the_torsional_spring_first() {
        let lib = Library::embedded();
        let s = lib.rank(Family::Spiral, true);
        let n = names(&s);
        assert_eq!(n[0], "torsional_spring");
        assert_eq!(n[1], "visco_elastic_rotational");
        assert_eq!(n[2], "duffing_spring_rotational");
        assert_eq!(n[3], "magnetic_torsion_spring");
        assert!(s[0].score > s[1].score && s[1].score > s[2].score && s[2].score > s[3].score);
        assert!(s[3].score > 0.5 && s[4].score <= 0.5);
        // then the translational elements, then the electrical analogues
        let first_translational = n
            .iter()
            .position(|c| lib.get(c).unwrap().domain() == Domain::Translational)
            .unwrap();
        let first_electrical = n
            .iter()
            .position(|c| lib.get(c).unwrap().domain() == Domain::Electrical)
            .unwrap();
        assert!(
            n[..first_translational]
                .iter()
                .all(|c| lib.get(c).unwrap().domain() == Domain::Rotational)
        );
        assert!(
            n[first_electrical..]
                .iter()
                .all(|c| lib.get(c).unwrap().domain() == Domain::Electrical)
        );
        assert!(first_translational < first_electrical);
        assert_eq!(n[first_translational], "linear_spring");
        // every candidate renders the class; nothing that renders it is missing
        assert!(
            s.iter()
                .all(|x| lib.get(&x.component).unwrap().renders(Family::Spiral))
        );
        assert_eq!(
            s.len(),
            lib.components()
                .iter()
                .filter(|c| c.renders(Family::Spiral))
                .count()
        );
        assert!((s[0].score - 1.0).abs() < 1e-15);
        assert!(s[0].reason.contains("primary"), "{}", s[0].reason);
    }

    #[test]
    fn spiral_on_a_translational_dof_puts_the_linear_spring_first() {
        let s = Library::embedded().rank(Family::Spiral, false);
        assert_eq!(
            names(&s)[..2],
            ["linear_spring", "visco_elastic_translational"]
        );
    }

    #[test]
    fn saddle_gives_negative_stiffness_and_the_repelling_magnet() {
        let lib = Library::embedded();
        let t = lib.rank(Family::Saddle, false);
        assert_eq!(
            names(&t),
            [
                "negative_stiffness",
                "magnet_repelling",
                "negative_stiffness_rotational"
            ]
        );
        let r = lib.rank(Family::Saddle, true);
        assert_eq!(
            names(&r),
            [
                "negative_stiffness_rotational",
                "negative_stiffness",
                "magnet_repelling"
            ]
        );
        assert!(r[1].reason.contains("transmission"), "{}", r[1].reason);
    }

    #[test]
    fn dissipative_classes_give_dampers_and_secondary_positions_score_lower() {
        let lib = Library::embedded();
        let node = lib.rank(Family::Node, true);
        assert_eq!(names(&node)[0], "rotary_damper");
        let star = lib.rank(Family::Star, true);
        assert_eq!(names(&star)[0], "rotary_damper");
        // star is the damper's third class
        assert!((star[0].score - (1.0 - 2.0 / 12.0)).abs() < 1e-15);
        assert!(
            star[0].reason.contains("third class after node"),
            "{}",
            star[0].reason
        );
        let improper = lib.rank(Family::Improper, true);
        // visco-elastic (second position) and damper (second position): the damper has one parameter
        assert_eq!(
            names(&improper)[..2],
            ["rotary_damper", "visco_elastic_rotational"]
        );
    }

    #[test]
    fn scores_follow_the_order_and_the_order_is_deterministic() {
        let lib = Library::embedded();
        for class in Family::ALL {
            for angular in [true, false] {
                let s = lib.rank(class, angular);
                assert!(
                    s.windows(2).all(|w| w[0].score >= w[1].score),
                    "{class} {angular}"
                );
                // equal scores only between components of equal rank keys (then by name)
                for w in s.windows(2) {
                    if (w[0].score - w[1].score).abs() < 1e-12 {
                        assert!(w[0].component < w[1].component, "{class} {angular}: {w:?}");
                    }
                }
                let mut sorted = s.clone();
                sorted.sort_by(by_score);
                assert_eq!(sorted, s);
                assert_eq!(lib.rank(class, angular), s);
                assert!(s.iter().all(|x| x.score > 0.0 && x.score <= 1.0));
            }
        }
    }

    #[test]
    fn a_class_nothing_renders_gives_no_suggestions() {
        let text = r#"
[[component]]
name = "spring"
domain = "rotational"
description = "a spring"
law = "linear"
classes = ["spiral"]
energy = "k q^2 / 2"
[[component.parameter]]
name = "k"
unit = "N m/rad"
default = 1.0
bounds = [0.0, 2.0]
"#;
        let lib = Library::from_toml("one.toml", text).unwrap();
        assert!(lib.rank(Family::Saddle, true).is_empty());
        assert_eq!(lib.rank(Family::Spiral, false).len(), 1);
        assert!((lib.rank(Family::Spiral, false)[0].score - 0.5).abs() < 1e-15);
    }
}
