//! Combinations of an exploration (`explore.combine = N`, 2 or 3): after the singles (one
//! component at one DoF each) are ranked, the first `top` of them that improve on the
//! unadapted loop enter ([`ExploreDef::combine_singles`]); every set of 2 to `N` of them at
//! distinct DoFs is designed together, as the multi-component `[[study]]` of their components
//! ([`combination_study`]): each tuned parameter over its single's bounds, its grid the
//! baseline value and the single's optimum (so the sweep holds every part alone at its single's
//! optimum, and all of them together), the global sample of the whole box and the search of
//! any multi-component study from there.

use serde::{Deserialize, Serialize};

use super::design::Design;
use super::plan::SkipReason;
use crate::problem::{AdaptationDef, ExploreDef, MAX_PARAMS, ParamDef, PartDef, StudyDef};

/// One part of a combination's design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignPart {
    /// The DoF.
    pub dof: String,
    /// The component.
    pub component: String,
    /// Its tuned parameters (the component's names).
    pub parameters: Vec<String>,
    /// Their values at the combination's optimum (`null` without one).
    pub values: Option<Vec<f64>>,
    /// Their values at the single's optimum, where the combination's search started.
    pub single_values: Vec<f64>,
}

/// What a combination adds over its best part: the single with the lowest J among its parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OverBestPart {
    /// The best part's DoF.
    pub dof: String,
    /// Its component.
    pub component: String,
    /// Its single's J.
    #[serde(rename = "J")]
    pub j: f64,
    /// How much lower the combination's J is (% of the best part's J; negative: higher).
    pub further_reduction_pct: f64,
}

/// A single that enters the combinations: its design and its study.
#[derive(Clone, Copy)]
pub struct Single<'a> {
    /// The single's design (admissible, improving).
    pub design: &'a Design,
    /// Its study.
    pub study: &'a StudyDef,
}

/// The sets of 2 to `n` of `dofs` (indices, ascending) whose DoFs differ, smaller sets first,
/// each size in lexicographic order.
pub fn subsets(dofs: &[&str], n: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    for size in 2..=n.min(dofs.len()) {
        let mut pick: Vec<usize> = (0..size).collect();
        loop {
            let distinct = pick
                .iter()
                .enumerate()
                .all(|(a, &i)| pick[..a].iter().all(|&j| dofs[j] != dofs[i]));
            if distinct {
                out.push(pick.clone());
            }
            // the next combination in lexicographic order
            let Some(k) = (0..size).rev().find(|&k| pick[k] < dofs.len() - size + k) else {
                break;
            };
            pick[k] += 1;
            for m in k + 1..size {
                pick[m] = pick[m - 1] + 1;
            }
        }
    }
    out
}

/// A tuned parameter's grid in a combination: its baseline value (0 clamped into its bounds)
/// and the single's optimum `v`, ascending (one value where they coincide).
fn start_grid(bounds: (f64, f64), v: f64) -> Vec<f64> {
    let b = 0.0f64.clamp(bounds.0, bounds.1);
    match v.total_cmp(&b) {
        std::cmp::Ordering::Greater => vec![b, v],
        std::cmp::Ordering::Less => vec![v, b],
        std::cmp::Ordering::Equal => vec![b],
    }
}

/// The multi-component study of `singles` designed together (as a `[[study]]` with
/// `components = [...]` would be), or why not.
pub fn combination_study(ex: &ExploreDef, singles: &[Single<'_>]) -> Result<StudyDef, SkipReason> {
    let mut parts: Vec<PartDef> = Vec::with_capacity(singles.len());
    let mut params: Vec<ParamDef> = Vec::new();
    for s in singles {
        let AdaptationDef::Component { component, fixed } = &s.study.adaptation else {
            unreachable!("an exploration's singles are library components")
        };
        let values = s.design.values.as_deref().unwrap_or_default();
        let names: Vec<String> = s.study.params.iter().map(|p| p.name.clone()).collect();
        parts.push(PartDef {
            dof: s.study.dof,
            dof_name: s.study.dof_name.clone(),
            component: component.clone(),
            fixed: fixed.clone(),
            names,
            offset: params.len(),
        });
        params.extend(s.study.params.iter().zip(values).map(|(p, &v)| ParamDef {
            name: format!("{}.{}", s.study.dof_name, p.name),
            grid: start_grid(p.bounds, v),
            bounds: p.bounds,
        }));
    }
    if params.len() > MAX_PARAMS {
        return Err(SkipReason::TooManyParameters {
            count: params.len(),
        });
    }
    let join = |f: &dyn Fn(&PartDef) -> &str| parts.iter().map(f).collect::<Vec<_>>().join("+");
    let label = join(&|p| p.component.name());
    let dof_name = join(&|p| p.dof_name.as_str());
    let mut search = ex.search.resolve(&params);
    search.max_evals = ex.search.multi_max_evals(params.len());
    let first = singles[0].study;
    Ok(StudyDef {
        dof: first.dof,
        dof_name,
        adaptation: AdaptationDef::Components { parts, label },
        params,
        search,
        codesign: first.codesign,
        objective: first.objective,
        constraints: first.constraints.clone(),
        recorded: None,
    })
}

/// The singles that enter the combinations, from the singles ranked best first
/// ([`super::design::rank`]) with their studies (none for a skipped pair): the first
/// [`ExploreDef::combine_singles`] that improve on the unadapted loop.
pub fn entrants<'a>(
    ex: &ExploreDef,
    ranked: impl IntoIterator<Item = (&'a Design, Option<&'a StudyDef>)>,
) -> Vec<Single<'a>> {
    ranked
        .into_iter()
        .filter(|(d, _)| d.improves())
        .filter_map(|(design, study)| {
            Some(Single {
                design,
                study: study?,
            })
        })
        .take(ex.combine_singles())
        .collect()
}

/// The combinations of `entering` ([`entrants`]): each set of their indices ([`subsets`]) with
/// its study ([`combination_study`]) or why it is skipped.
pub fn planned(
    ex: &ExploreDef,
    entering: &[Single<'_>],
) -> Vec<(Vec<usize>, Result<StudyDef, SkipReason>)> {
    let dofs: Vec<&str> = entering.iter().map(|s| s.design.dof.as_str()).collect();
    subsets(&dofs, ex.combine)
        .into_iter()
        .map(|set| {
            let singles: Vec<Single<'_>> = set.iter().map(|&k| entering[k]).collect();
            let study = combination_study(ex, &singles);
            (set, study)
        })
        .collect()
}

/// A combination's parts as its design lists them, from its singles' designs (in its study's
/// order).
pub fn design_parts(singles: &[&Design], combined: &Design) -> Vec<DesignPart> {
    let mut offset = 0;
    singles
        .iter()
        .map(|s| {
            let n = s.parameters.len();
            let part = DesignPart {
                dof: s.dof.clone(),
                component: s.component.clone(),
                parameters: s.parameters.clone(),
                values: combined
                    .values
                    .as_ref()
                    .map(|v| v[offset..offset + n].to_vec()),
                single_values: s.values.clone().unwrap_or_default(),
            };
            offset += n;
            part
        })
        .collect()
}

/// What the combination (with J `j`) adds over its best part (of its singles' designs).
pub fn over_best_part(singles: &[&Design], j: Option<f64>) -> Option<OverBestPart> {
    let j = j?;
    let best = singles
        .iter()
        .filter_map(|s| Some((s, s.j?)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let (s, jb) = best;
    Some(OverBestPart {
        dof: s.dof.clone(),
        component: s.component.clone(),
        j: jb,
        further_reduction_pct: if jb != 0.0 {
            100.0 * (jb - j) / jb
        } else {
            0.0
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_keep_distinct_dofs_smaller_sets_first() {
        let dofs = ["m2", "m3", "m2", "m1"];
        assert_eq!(
            subsets(&dofs, 2),
            vec![vec![0, 1], vec![0, 3], vec![1, 2], vec![1, 3], vec![2, 3]]
        );
        let three = subsets(&dofs, 3);
        assert_eq!(three.len(), 5 + 2);
        assert_eq!(&three[5..], &[vec![0, 1, 3], vec![1, 2, 3]]);
        assert!(subsets(&dofs[..1], 3).is_empty());
        assert!(subsets(&["a", "a"], 2).is_empty());
    }

    #[test]
    fn start_grids_hold_the_baseline_and_the_single_optimum() {
        assert_eq!(start_grid((0.0, 30.0), 12.5), [0.0, 12.5]);
        assert_eq!(start_grid((0.0, 30.0), 0.0), [0.0]);
        assert_eq!(start_grid((-2.0, 3.0), -1.0), [-1.0, 0.0]);
        assert_eq!(start_grid((1.0, 3.0), 2.0), [1.0, 2.0]);
    }
}
