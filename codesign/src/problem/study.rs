//! `[[study]]` -> [`StudyDef`]: the DoF, the adaptation (a matrix, or a library component
//! resolved here), the tuned parameters checked against the component's bounds, and the search
//! settings.

use std::collections::BTreeMap;

use toml::Spanned;

use super::constraints::Constraints;
use super::error::{ProblemError, Source};
use super::matrix::{Flat, count, matrix, number};
use super::model::{AdaptationDef, ParamDef, SearchDef, StudyDef};
use super::params::{
    DEFAULT_GRID, Role, bounds_pair, component_param, fixed_value, grid_points, inside,
    outside_message,
};
use super::spec::Objective;
use super::spec::{AdaptationSpec, ParameterSpec, SearchSpec, StudySpec};
use crate::components::{Component, Library};
use crate::control::{Controller, ControllerOrigin};
use crate::plant::Plant;

/// Most values in one parameter's grid, and most points of a study's grid (the Cartesian
/// product of its parameters' grids).
pub const MAX_GRID: usize = 10_000;
/// Most tuned parameters of one study.
pub const MAX_PARAMS: usize = 16;

/// Builds one study, resolving its component(s) in `library`; `constraints` are the problem's.
pub fn build_study(
    src: &Source<'_>,
    plant: &Plant,
    library: &Library,
    constraints: &Constraints,
    controller: &Controller,
    si: usize,
    st: &StudySpec,
) -> Result<StudyDef, ProblemError> {
    let base = format!("study[{si}]");
    let (dof, dof_name, adaptation, params) = match &st.components {
        Some(entries) => super::study_parts::components(src, plant, library, &base, st, entries)?,
        None => one_component(src, plant, library, &base, st)?,
    };
    check_grid_points(src, &base, &params)?;
    let keys = search_settings(src, &base, &st.search)?;
    let mut search = keys.resolve(&params);
    if !adaptation.parts().is_empty() {
        // several components: a budget that grows with the box
        search.max_evals = keys.multi_max_evals(params.len());
    }
    let mut constraints = constraints.clone();
    if let Some(c) = &st.constraints {
        super::constraints::apply(
            src,
            &format!("{base}.constraints"),
            c,
            plant,
            &mut constraints,
        )?;
    }
    let objective = objective(src, &base, st.objective.as_ref(), controller)?;
    Ok(StudyDef {
        dof,
        dof_name,
        adaptation,
        params,
        search,
        codesign: st.codesign.unwrap_or(false) || objective == Objective::Codesign,
        objective,
        constraints,
        recorded: None,
    })
}

/// What a study adapts: the DoF (the first, for several), its name, the adaptation and the
/// tuned parameters.
pub(super) type Adapts = (usize, String, AdaptationDef, Vec<ParamDef>);

/// `dof` + `component` (or `adaptation`) + `parameter(s)`.
fn one_component(
    src: &Source<'_>,
    plant: &Plant,
    library: &Library,
    base: &str,
    st: &StudySpec,
) -> Result<Adapts, ProblemError> {
    let dof_spec = st.dof.as_ref().ok_or_else(|| {
        src.key(
            format!("{base}.dof"),
            "missing: the adapted DoF (or components = [...] for several)",
        )
    })?;
    let dof = dof_index(src, plant, &format!("{base}.dof"), dof_spec)?;
    let adaptation = adaptation(src, plant, library, base, dof, st)?;
    let params = params(src, base, &st.parameter, &st.parameters)?;
    // the size of the grid first (as before several components): a huge grid is named as such
    check_grid_points(src, base, &params)?;
    if let AdaptationDef::Component { component, fixed } = &adaptation {
        let specs = param_specs(base, &st.parameter, &st.parameters);
        check_component_params(src, base, &specs, component, fixed, &params)?;
    }
    if matches!(adaptation, AdaptationDef::Matrix(_)) && params.len() != 1 {
        return Err(src.key(
            format!("{base}.parameters"),
            "a matrix adaptation has exactly one parameter",
        ));
    }
    Ok((dof, dof_spec.get_ref().clone(), adaptation, params))
}

/// The index of DoF `dof` (an error at `key` listing the plant's DoFs).
pub(super) fn dof_index(
    src: &Source<'_>,
    plant: &Plant,
    key: &str,
    dof: &Spanned<String>,
) -> Result<usize, ProblemError> {
    let name = dof.get_ref();
    plant.dof_index(name).ok_or_else(|| {
        let names: Vec<&str> = plant.dofs().iter().map(|d| d.name.as_str()).collect();
        src.at(
            dof.span(),
            key,
            if names.is_empty() {
                format!("unknown DoF {name:?}: the plant declares no DoFs (plant.dofs)")
            } else {
                format!("unknown DoF {name:?} (DoFs: {})", names.join(", "))
            },
        )
    })
}

fn adaptation(
    src: &Source<'_>,
    plant: &Plant,
    library: &Library,
    base: &str,
    dof: usize,
    st: &StudySpec,
) -> Result<AdaptationDef, ProblemError> {
    match (&st.component, &st.adaptation) {
        (Some(_), Some(_)) => Err(src.key(
            format!("{base}.adaptation"),
            "give either component or adaptation, not both",
        )),
        (None, None) => Err(src.key(
            format!("{base}.component"),
            "missing: give a component name or a matrix adaptation",
        )),
        (None, Some(a)) => matrix_adaptation(src, plant, base, st, a),
        (Some(c), None) => {
            let (component, fixed) =
                resolve_component(src, plant, library, base, dof, c, &st.fixed)?;
            Ok(AdaptationDef::Component { component, fixed })
        }
    }
}

fn matrix_adaptation(
    src: &Source<'_>,
    plant: &Plant,
    base: &str,
    st: &StudySpec,
    a: &AdaptationSpec,
) -> Result<AdaptationDef, ProblemError> {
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
    let n = plant.nx();
    Ok(AdaptationDef::Matrix(matrix(
        src,
        &a.m,
        &format!("{base}.adaptation.m"),
        (Some(n), Some(n)),
        Flat::Diagonal,
    )?))
}

/// A component resolved in the library, with the values held fixed.
pub(super) type Resolved = (Box<Component>, Vec<(String, f64)>);

/// The component `c` of the library acting at DoF `dof`, with the values `fixed` holds
/// (keys under `base`: `component`, `fixed.<name>`).
pub(super) fn resolve_component(
    src: &Source<'_>,
    plant: &Plant,
    library: &Library,
    base: &str,
    dof: usize,
    c: &Spanned<String>,
    fixed_spec: &BTreeMap<String, Spanned<f64>>,
) -> Result<Resolved, ProblemError> {
    let key = format!("{base}.component");
    let name = c.get_ref();
    let dof_name = &plant.dofs()[dof].name;
    if !plant.dofs()[dof].accepts_force {
        return Err(src.at(
            c.span(),
            &key,
            format!(
                "a component cannot act at DoF {dof_name:?} of a state_space plant without plant.force_input.{dof_name}"
            ),
        ));
    }
    let component = library.get(name).ok_or_else(|| {
        src.at(
            c.span(),
            &key,
            format!(
                "unknown component {name:?} (known: {})",
                library.names().join(", ")
            ),
        )
    })?;
    let mut fixed = Vec::new();
    for (k, v) in fixed_spec {
        let fkey = format!("{base}.fixed.{k}");
        let p = component_param(src, v.span(), &fkey, component, k, Role::Fixed)?;
        fixed.push((k.clone(), fixed_value(src, v, fkey, p)?));
    }
    Ok((Box::new(component.clone()), fixed))
}

/// The parameter specs of `parameter` / `parameters` with their keys under `base`.
pub(super) fn param_specs<'s>(
    base: &str,
    parameter: &'s Option<ParameterSpec>,
    parameters: &'s Option<Vec<ParameterSpec>>,
) -> Vec<(&'s ParameterSpec, String)> {
    match (parameter, parameters) {
        (Some(p), _) => vec![(p, format!("{base}.parameter"))],
        (None, Some(ps)) => ps
            .iter()
            .enumerate()
            .map(|(i, p)| (p, format!("{base}.parameters[{i}]")))
            .collect(),
        (None, None) => Vec::new(),
    }
}

/// Each tuned parameter must be one of the component's, not also fixed, with its grid and
/// bounds inside the component's bounds (a value outside them has no physical meaning: the
/// component's law would refuse it).
pub(super) fn check_component_params(
    src: &Source<'_>,
    base: &str,
    specs: &[(&ParameterSpec, String)],
    component: &Component,
    fixed: &[(String, f64)],
    params: &[ParamDef],
) -> Result<(), ProblemError> {
    for ((spec, key), def) in specs.iter().zip(params) {
        let cp = component_param(
            src,
            spec.name.span(),
            format!("{key}.name"),
            component,
            &def.name,
            Role::Tuned,
        )?;
        if fixed.iter().any(|(n, _)| *n == def.name) {
            return Err(src.at(
                spec.name.span(),
                format!("{key}.name"),
                format!("{:?} is also held fixed in {base}.fixed", def.name),
            ));
        }
        let msg = |what: &str| outside_message(component, cp, what);
        if let Some(g) = &spec.grid
            && !inside(cp, g.get_ref())
        {
            return Err(src.at(g.span(), format!("{key}.grid"), msg("grid values")));
        }
        if !inside(cp, &[def.bounds.0, def.bounds.1]) {
            return Err(match &spec.bounds {
                Some(b) => src.at(b.span(), format!("{key}.bounds"), msg("the bounds")),
                None => src.key(format!("{key}.bounds"), msg("the bounds")),
            });
        }
    }
    Ok(())
}

/// The tuned parameters of `parameter` / `parameters` (keys under `base`).
pub(super) fn params(
    src: &Source<'_>,
    base: &str,
    parameter: &Option<ParameterSpec>,
    parameters: &Option<Vec<ParameterSpec>>,
) -> Result<Vec<ParamDef>, ProblemError> {
    match (parameter, parameters) {
        (Some(_), Some(_)) => Err(src.key(
            format!("{base}.parameters"),
            "give parameter or parameters, not both",
        )),
        (Some(p), None) => Ok(vec![param(src, &format!("{base}.parameter"), p)?]),
        (None, Some(ps)) if !ps.is_empty() && ps.len() <= MAX_PARAMS => ps
            .iter()
            .enumerate()
            .map(|(i, p)| param(src, &format!("{base}.parameters[{i}]"), p))
            .collect(),
        (None, Some(_)) => Err(src.key(
            format!("{base}.parameters"),
            format!("expected 1 to {MAX_PARAMS} parameters"),
        )),
        (None, None) => Err(src.key(
            format!("{base}.parameter"),
            "missing: the tuned parameter (name, grid, bounds)",
        )),
    }
}

/// Checks that the study's grid (the product of its parameters' grids) has at most
/// [`MAX_GRID`] points; returns their number.
fn check_grid_points(
    src: &Source<'_>,
    base: &str,
    params: &[ParamDef],
) -> Result<usize, ProblemError> {
    let points = grid_points(params);
    if points > MAX_GRID {
        let sizes: Vec<String> = params.iter().map(|p| p.grid.len().to_string()).collect();
        return Err(src.key(
            format!("{base}.parameters"),
            format!(
                "the grids give {} = {points} points: at most {MAX_GRID} are supported",
                sizes.join(" x ")
            ),
        ));
    }
    Ok(points)
}

fn param(src: &Source<'_>, key: &str, p: &ParameterSpec) -> Result<ParamDef, ProblemError> {
    let bounds = match &p.bounds {
        Some(b) => Some(bounds_pair(src, b, format!("{key}.bounds"))?),
        None => None,
    };
    let name = p.name.get_ref().clone();
    match (&p.grid, bounds) {
        (Some(g), _) => {
            let grid = grid(src, key, g, bounds)?;
            let bounds = bounds.unwrap_or((grid[0], grid[grid.len() - 1]));
            Ok(ParamDef { name, grid, bounds })
        }
        (None, Some(b)) => Ok(ParamDef::over_bounds(name, b, DEFAULT_GRID)),
        (None, None) => Err(src.key(
            format!("{key}.grid"),
            "missing: give a grid, bounds, or both",
        )),
    }
}

fn grid(
    src: &Source<'_>,
    key: &str,
    g: &Spanned<Vec<f64>>,
    bounds: Option<(f64, f64)>,
) -> Result<Vec<f64>, ProblemError> {
    let v = g.get_ref();
    let gkey = format!("{key}.grid");
    if v.is_empty() || v.len() > MAX_GRID {
        return Err(src.at(g.span(), gkey, format!("expected 1 to {MAX_GRID} values")));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(src.at(g.span(), gkey, "expected finite values"));
    }
    if v.windows(2).any(|w| w[0] >= w[1]) {
        return Err(src.at(g.span(), gkey, "expected strictly increasing values"));
    }
    if let Some((lo, hi)) = bounds
        && (v[0] < lo || v[v.len() - 1] > hi)
    {
        return Err(src.at(
            g.span(),
            gkey,
            format!("values must lie inside bounds [{lo}, {hi}]"),
        ));
    }
    Ok(v.clone())
}

/// A study's (or the exploration's) `objective`: `"codesign"` needs an LQR to re-design.
pub(super) fn objective(
    src: &Source<'_>,
    base: &str,
    o: Option<&Spanned<Objective>>,
    controller: &Controller,
) -> Result<Objective, ProblemError> {
    match o {
        Some(o) => {
            if *o.get_ref() == Objective::Codesign
                && !matches!(controller.origin, ControllerOrigin::Lqr(_))
            {
                return Err(src.at(
                    o.span(),
                    format!("{base}.objective"),
                    "\"codesign\" re-designs the LQR at every candidate: it needs controller.kind = \"lqr\"",
                ));
            }
            Ok(*o.get_ref())
        }
        None => Ok(Objective::Fixed),
    }
}

/// The search keys of `base.search`, validated (the defaults that depend on the tuned
/// parameters are resolved by [`SearchKeys::resolve`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SearchKeys {
    /// The continuous search after the grid (`method = "continuous"`).
    pub continuous: bool,
    /// The tolerance, if given.
    pub tol: Option<f64>,
    /// The evaluation budget.
    pub max_evals: usize,
    /// The global phase over the bounds.
    pub global: bool,
    /// The global sample's size, if given.
    pub samples: Option<usize>,
    /// Whether `max_evals` was given (else it is the default, which a multi-component study
    /// raises with its number of parameters: [`SearchKeys::multi_max_evals`]).
    pub max_evals_given: bool,
}

impl SearchKeys {
    /// The budget of a multi-component study tuning `n` parameters: the one given, else
    /// `MULTI_EVALS_PER_PARAM` (20) per parameter (at least [`DEFAULT_MAX_EVALS`]).
    pub fn multi_max_evals(&self, n: usize) -> usize {
        if self.max_evals_given {
            self.max_evals
        } else {
            DEFAULT_MAX_EVALS.max(MULTI_EVALS_PER_PARAM * n)
        }
    }

    /// The search of a study whose tuned parameters are `params` (at least one).
    pub fn resolve(&self, params: &[ParamDef]) -> SearchDef {
        SearchDef {
            continuous: self.continuous,
            tol: self.tol.unwrap_or_else(|| default_tol(params[0].bounds)),
            max_evals: self.max_evals,
            global: self.global,
            samples: self
                .samples
                .unwrap_or_else(|| default_samples(params.len())),
        }
    }
}

/// Most points of a global sample.
pub const MAX_SAMPLES: usize = 4096;

/// The default size of the global sample for `n` tuned parameters: 16 per parameter, rounded
/// up to a power of two (a Sobol prefix of `2^m` points is a net: evenly spread).
pub fn default_samples(n: usize) -> usize {
    (16 * n.max(1)).next_power_of_two().min(MAX_SAMPLES)
}

/// The search settings of `base.search`.
pub(super) fn search_settings(
    src: &Source<'_>,
    base: &str,
    spec: &SearchSpec,
) -> Result<SearchKeys, ProblemError> {
    let continuous = match &spec.method {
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
    let tol = match &spec.tol {
        Some(t) => Some(number(
            src,
            t,
            &format!("{base}.search.tol"),
            |x| x > 0.0,
            "> 0",
        )?),
        None => None,
    };
    let max_evals = match &spec.max_evals {
        Some(m) => count(src, m, &format!("{base}.search.max_evals"), 1, 100_000)?,
        None => DEFAULT_MAX_EVALS,
    };
    let samples = match &spec.samples {
        Some(m) => Some(count(
            src,
            m,
            &format!("{base}.search.samples"),
            1,
            MAX_SAMPLES as i64,
        )?),
        None => None,
    };
    Ok(SearchKeys {
        continuous,
        tol,
        max_evals,
        global: spec.global.as_ref().is_none_or(|g| *g.get_ref()),
        samples,
        max_evals_given: spec.max_evals.is_some(),
    })
}

/// Default evaluation budget of the continuous search.
pub const DEFAULT_MAX_EVALS: usize = 40;

/// A multi-component study's default budget per tuned parameter (at least
/// [`DEFAULT_MAX_EVALS`] in all).
pub const MULTI_EVALS_PER_PARAM: usize = 20;

/// The default tolerance on the parameter: 1e-3 of the first parameter's bounds' width.
pub fn default_tol(first_bounds: (f64, f64)) -> f64 {
    1e-3 * (first_bounds.1 - first_bounds.0)
}
