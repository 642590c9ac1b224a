//! `[[study]]` -> [`StudyDef`].

use super::error::{ProblemError, Source};
use super::matrix::{Flat, count, matrix, number};
use super::model::{AdaptationDef, ParamDef, SearchDef, StudyDef};
use super::spec::{ParameterSpec, StudySpec};
use crate::plant::Plant;

fn param(src: &Source<'_>, base: &str, p: &ParameterSpec) -> Result<ParamDef, ProblemError> {
    let name = p.name.get_ref().clone();
    let key = format!("{base}.parameter");
    let bounds = match &p.bounds {
        Some(b) => {
            let v = b.get_ref();
            if v.len() != 2 || !v.iter().all(|x| x.is_finite()) || v[0] >= v[1] {
                return Err(src.at(
                    b.span(),
                    format!("{key}.bounds"),
                    "expected [lo, hi] with finite lo < hi",
                ));
            }
            Some((v[0], v[1]))
        }
        None => None,
    };
    let grid = match &p.grid {
        Some(g) => {
            let v = g.get_ref();
            if v.is_empty() || v.len() > 10_000 {
                return Err(src.at(
                    g.span(),
                    format!("{key}.grid"),
                    "expected 1 to 10000 values",
                ));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(src.at(g.span(), format!("{key}.grid"), "expected finite values"));
            }
            if v.windows(2).any(|w| w[0] >= w[1]) {
                return Err(src.at(
                    g.span(),
                    format!("{key}.grid"),
                    "expected strictly increasing values",
                ));
            }
            if let Some((lo, hi)) = bounds
                && (v[0] < lo || v[v.len() - 1] > hi)
            {
                return Err(src.at(
                    g.span(),
                    format!("{key}.grid"),
                    format!("values must lie inside bounds [{lo}, {hi}]"),
                ));
            }
            v.clone()
        }
        None => match bounds {
            Some((lo, hi)) => (0..7).map(|i| lo + (hi - lo) * i as f64 / 6.0).collect(),
            None => {
                return Err(src.key(
                    format!("{key}.grid"),
                    "missing: give a grid, bounds, or both",
                ));
            }
        },
    };
    let bounds = bounds.unwrap_or((grid[0], grid[grid.len() - 1]));
    Ok(ParamDef { name, grid, bounds })
}

/// Builds one study.
pub fn build_study(
    src: &Source<'_>,
    plant: &Plant,
    si: usize,
    st: &StudySpec,
) -> Result<StudyDef, ProblemError> {
    let base = format!("study[{si}]");
    let dof_name = st.dof.get_ref().clone();
    let dof = plant.dof_index(&dof_name).ok_or_else(|| {
        let names: Vec<&str> = plant.dofs().iter().map(|d| d.name.as_str()).collect();
        src.at(
            st.dof.span(),
            format!("{base}.dof"),
            if names.is_empty() {
                format!("unknown DoF {dof_name:?}: the plant declares no DoFs (plant.dofs)")
            } else {
                format!("unknown DoF {dof_name:?} (DoFs: {})", names.join(", "))
            },
        )
    })?;
    let n = plant.nx();
    let adaptation = match (&st.component, &st.adaptation) {
        (Some(_), Some(_)) => {
            return Err(src.key(
                format!("{base}.adaptation"),
                "give either component or adaptation, not both",
            ));
        }
        (None, None) => {
            return Err(src.key(
                format!("{base}.component"),
                "missing: give a component name or a matrix adaptation",
            ));
        }
        (None, Some(a)) => {
            if a.kind.get_ref() != "matrix" {
                return Err(src.at(
                    a.kind.span(),
                    format!("{base}.adaptation.kind"),
                    "expected \"matrix\"",
                ));
            }
            if !st.fixed.is_empty() {
                return Err(src.key(format!("{base}.fixed"), "applies to components only"));
            }
            AdaptationDef::Matrix(matrix(
                src,
                &a.m,
                &format!("{base}.adaptation.m"),
                (Some(n), Some(n)),
                Flat::Diagonal,
            )?)
        }
        (Some(c), None) => {
            if !plant.dofs()[dof].accepts_force {
                return Err(src.at(
                    c.span(),
                    format!("{base}.component"),
                    format!("a component cannot act at DoF {dof_name:?} of a state_space plant without plant.force_input.{dof_name}"),
                ));
            }
            let mut fixed = Vec::new();
            for (k, v) in &st.fixed {
                fixed.push((
                    k.clone(),
                    number(src, v, &format!("{base}.fixed.{k}"), |_| true, "")?,
                ));
            }
            AdaptationDef::Component {
                name: c.get_ref().clone(),
                fixed,
            }
        }
    };
    let params = match (&st.parameter, &st.parameters) {
        (Some(_), Some(_)) => {
            return Err(src.key(
                format!("{base}.parameters"),
                "give parameter or parameters, not both",
            ));
        }
        (Some(p), None) => vec![param(src, &base, p)?],
        (None, Some(ps)) if !ps.is_empty() && ps.len() <= 4 => ps
            .iter()
            .map(|p| param(src, &base, p))
            .collect::<Result<Vec<_>, _>>()?,
        (None, Some(_)) => {
            return Err(src.key(format!("{base}.parameters"), "expected 1 to 4 parameters"));
        }
        (None, None) => {
            return Err(src.key(
                format!("{base}.parameter"),
                "missing: the tuned parameter (name, grid, bounds)",
            ));
        }
    };
    if matches!(adaptation, AdaptationDef::Matrix(_)) && params.len() != 1 {
        return Err(src.key(
            format!("{base}.parameters"),
            "a matrix adaptation has exactly one parameter",
        ));
    }
    let continuous = match &st.search.method {
        None => true,
        Some(m) if m.get_ref() == "continuous" => true,
        Some(m) if m.get_ref() == "grid" => false,
        Some(m) => {
            return Err(src.at(
                m.span(),
                format!("{base}.search.method"),
                "expected \"grid\" or \"continuous\"",
            ));
        }
    };
    let width = params[0].bounds.1 - params[0].bounds.0;
    let tol = match &st.search.tol {
        Some(t) => number(src, t, &format!("{base}.search.tol"), |x| x > 0.0, "> 0")?,
        None => 1e-3 * width,
    };
    let max_evals = match &st.search.max_evals {
        Some(m) => count(src, m, &format!("{base}.search.max_evals"), 1, 100_000)?,
        None => 40,
    };
    Ok(StudyDef {
        dof,
        dof_name,
        adaptation,
        params,
        search: SearchDef {
            continuous,
            tol,
            max_evals,
        },
        codesign: st.codesign.unwrap_or(false),
    })
}
