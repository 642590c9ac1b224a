//! `[[study]] components = [...]`: several components at several DoFs designed together. Each
//! entry takes the keys of a one-component study (`dof`, `component`, `parameter(s)`, `fixed`),
//! checked the same way at `study[i].components[j]...`; a DoF appears at most once, the study
//! tunes at most [`MAX_PARAMS`] parameters in all, named `dof.name`.

use toml::Spanned;

use super::error::{ProblemError, Source};
use super::model::{AdaptationDef, ParamDef, PartDef};
use super::spec::{ComponentEntrySpec, StudySpec};
use super::study::{
    Adapts, MAX_PARAMS, check_component_params, dof_index, param_specs, params, resolve_component,
};
use crate::components::Library;
use crate::plant::Plant;

/// The parts of `base.components`, their joint parameter list and the adaptation.
pub(super) fn components(
    src: &Source<'_>,
    plant: &Plant,
    library: &Library,
    base: &str,
    st: &StudySpec,
    entries: &Spanned<Vec<ComponentEntrySpec>>,
) -> Result<Adapts, ProblemError> {
    refuse_single_keys(src, base, st)?;
    let list = entries.get_ref();
    if list.is_empty() {
        return Err(src.at(
            entries.span(),
            format!("{base}.components"),
            "expected at least one component",
        ));
    }
    let mut parts: Vec<PartDef> = Vec::with_capacity(list.len());
    let mut all: Vec<ParamDef> = Vec::new();
    for (j, e) in list.iter().enumerate() {
        let key = format!("{base}.components[{j}]");
        let part = entry(src, plant, library, &key, e, all.len())?;
        if let Some(first) = parts.iter().position(|p| p.dof == part.dof) {
            return Err(src.at(
                e.dof.span(),
                format!("{key}.dof"),
                format!(
                    "DoF {:?} is already adapted by {base}.components[{first}]: a DoF at most once per study",
                    part.dof_name
                ),
            ));
        }
        let mut own = params(src, &key, &e.parameter, &e.parameters)?;
        let specs = param_specs(&key, &e.parameter, &e.parameters);
        for (p, (spec, _)) in own.iter_mut().zip(&specs) {
            if spec.grid.is_none() {
                // no grid: the sweep is the global sample (or, beside other grids, the
                // parameter's baseline value)
                p.grid.clear();
            }
        }
        if all.len() + own.len() > MAX_PARAMS {
            return Err(src.key(
                format!("{key}.parameters"),
                format!(
                    "the study would tune {} parameters: at most {MAX_PARAMS} in all",
                    all.len() + own.len()
                ),
            ));
        }
        check_component_params(src, &key, &specs, &part.component, &part.fixed, &own)?;
        let names = own.iter().map(|p| p.name.clone()).collect();
        all.extend(own.into_iter().map(|p| ParamDef {
            name: format!("{}.{}", part.dof_name, p.name),
            ..p
        }));
        parts.push(PartDef { names, ..part });
    }
    let label = parts
        .iter()
        .map(|p| p.component.name())
        .collect::<Vec<_>>()
        .join("+");
    let dof_name = parts
        .iter()
        .map(|p| p.dof_name.as_str())
        .collect::<Vec<_>>()
        .join("+");
    Ok((
        parts[0].dof,
        dof_name,
        AdaptationDef::Components { parts, label },
        all,
    ))
}

/// One entry's DoF and component (its parameters are read by the caller).
fn entry(
    src: &Source<'_>,
    plant: &Plant,
    library: &Library,
    key: &str,
    e: &ComponentEntrySpec,
    offset: usize,
) -> Result<PartDef, ProblemError> {
    let dof = dof_index(src, plant, &format!("{key}.dof"), &e.dof)?;
    let (component, fixed) =
        resolve_component(src, plant, library, key, dof, &e.component, &e.fixed)?;
    Ok(PartDef {
        dof,
        dof_name: e.dof.get_ref().clone(),
        component,
        fixed,
        names: Vec::new(),
        offset,
    })
}

/// The one-component keys have no meaning beside `components`.
fn refuse_single_keys(src: &Source<'_>, base: &str, st: &StudySpec) -> Result<(), ProblemError> {
    let given = [
        ("dof", st.dof.is_some()),
        ("component", st.component.is_some()),
        ("adaptation", st.adaptation.is_some()),
        ("parameter", st.parameter.is_some()),
        ("parameters", st.parameters.is_some()),
        ("fixed", !st.fixed.is_empty()),
        ("baseline", st.baseline.is_some()),
    ];
    match given.iter().find(|(_, g)| *g) {
        Some((k, _)) => Err(src.key(
            format!("{base}.{k}"),
            format!(
                "not with components = [...]: each entry names its own dof, component, parameters and fixed values{}",
                if *k == "baseline" {
                    " (a recorded baseline is one DoF's)"
                } else {
                    ""
                }
            ),
        )),
        None => Ok(()),
    }
}
