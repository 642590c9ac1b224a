//! `[explore]` -> [`ExploreDef`]: which DoFs, which components (the library's suggestions for
//! each DoF's baseline class, or a list), how many suggestions, the grid and search settings,
//! objective and constraints of every pair, and the per-component bounds and fixed values, all
//! checked against the plant and the library here, with locations. Which pairs run is decided
//! when the baselines are classified ([`crate::explore`]).

use std::collections::BTreeMap;

use toml::Spanned;

use super::constraints::Constraints;
use super::error::{ProblemError, Source};
use super::matrix::count;
use super::params::{
    DEFAULT_GRID, Role, bounds_pair, component_param, fixed_value, inside, outside_message,
};
use super::spec::{ExploreSpec, FixedSpec, Objective, Overrides};
use super::study::{SearchKeys, objective, search_settings};
use crate::components::{Component, Library};
use crate::control::Controller;
use crate::plant::Plant;

/// Suggestions tried per DoF by default.
pub const DEFAULT_TOP: usize = 3;
/// Most grid points per parameter of an exploration's pair.
pub const MAX_EXPLORE_GRID: usize = 50;

/// Which components an exploration tries at each DoF.
#[derive(Debug, Clone, PartialEq)]
pub enum ComponentChoice {
    /// The first `top` of the library's ranking for the DoF's baseline class that act on the
    /// DoF's own domain.
    Suggested {
        /// How many.
        top: usize,
    },
    /// These components, at every DoF (validated names, in the order given).
    Listed(Vec<String>),
}

/// Per component name: `(parameter, (lo, hi))` search bounds.
pub type BoundsOverrides = BTreeMap<String, Vec<(String, (f64, f64))>>;

/// A validated `[explore]` table.
#[derive(Debug, Clone)]
pub struct ExploreDef {
    /// DoF indices, in the plant's order (`"all"`) or the order given.
    pub dofs: Vec<usize>,
    /// The components.
    pub components: ComponentChoice,
    /// Grid points per tuned parameter.
    pub grid: usize,
    /// The search keys of every pair (`tol` and `samples` resolved per pair: see
    /// [`SearchKeys::resolve`]).
    pub search: SearchKeys,
    /// What each pair's search minimises.
    pub objective: Objective,
    /// Constraints of every pair.
    pub constraints: Constraints,
    /// Per component: `(parameter, (lo, hi))` overrides of the library's bounds.
    pub bounds: BoundsOverrides,
    /// Per component: `(parameter, value)` held fixed.
    pub fixed: BTreeMap<String, Vec<(String, Fixed)>>,
}

/// A value `explore.fixed` holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fixed {
    /// This number at every DoF.
    Value(f64),
    /// `"operating_point"`: at each DoF, its operating-point position (a spring preloaded at
    /// the pose each joint holds).
    OperatingPoint,
}

impl Fixed {
    /// The value at a DoF whose operating-point position is `q_eq`.
    pub fn at(self, q_eq: f64) -> f64 {
        match self {
            Fixed::Value(v) => v,
            Fixed::OperatingPoint => q_eq,
        }
    }
}

impl ExploreDef {
    /// The search bounds of `component`'s parameter `name`: the override, or the library's.
    pub fn bounds_of(&self, component: &Component, name: &str) -> Option<(f64, f64)> {
        let over = self
            .bounds
            .get(component.name())
            .and_then(|v| v.iter().find(|(n, _)| n == name).map(|(_, b)| *b));
        over.or_else(|| component.param(name).map(|p| p.bounds))
    }

    /// The fixed values of `component` at a DoF whose operating-point position is `q_eq`
    /// (none unless `explore.fixed` names it).
    pub fn fixed_of(&self, component: &str, q_eq: f64) -> Vec<(String, f64)> {
        self.fixed
            .get(component)
            .map(|v| v.iter().map(|(n, f)| (n.clone(), f.at(q_eq))).collect())
            .unwrap_or_default()
    }

    /// The component's baseline parameter values at a DoF whose operating-point position is
    /// `q_eq`: the fixed ones, and every tuned one at 0 clamped into its search bounds (a
    /// study's baseline rule).
    pub fn baseline_values(&self, component: &Component, q_eq: f64) -> Vec<(String, f64)> {
        let mut v = self.fixed_of(component.name(), q_eq);
        for p in component.params() {
            if v.iter().any(|(n, _)| *n == p.name) {
                continue;
            }
            let (lo, hi) = self.bounds_of(component, &p.name).unwrap_or(p.bounds);
            v.push((p.name.clone(), 0.0f64.clamp(lo, hi)));
        }
        v
    }

    /// Why `component` at its baseline values at a DoF whose operating-point position is
    /// `q_eq` is not "no component" (`None`: its law there is identically zero, so every
    /// design is compared with the unadapted loop).
    pub fn baseline_problem(&self, component: &Component, q_eq: f64) -> Option<BaselineProblem> {
        let values = self.baseline_values(component, q_eq);
        match component.force_law(&values) {
            Err(e) => Some(BaselineProblem::Refused {
                values,
                source: Box::new(e),
            }),
            Ok(l) if !l.is_null() => Some(BaselineProblem::StillActs { values }),
            Ok(_) => None,
        }
    }
}

/// Why a component at its baseline values (each tuned parameter at 0 clamped into its bounds,
/// the fixed ones as fixed) is not "no component", which an exploration's baseline needs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BaselineProblem {
    /// Its law refuses the values.
    #[error("its law refuses the baseline values ({}): {source}", shown(values))]
    Refused {
        /// The baseline values, by parameter.
        values: Vec<(String, f64)>,
        /// The library's reason.
        #[source]
        source: Box<crate::components::ComponentError>,
    },
    /// Its law still applies a force there.
    #[error(
        "at its baseline values ({}) it still applies a force: the exploration \
         compares every design with the unadapted loop, so each tuned parameter's bounds \
         must admit a value that removes the component",
        shown(values)
    )]
    StillActs {
        /// The baseline values, by parameter.
        values: Vec<(String, f64)>,
    },
}

/// `k = 0, c = 0`.
fn shown(values: &[(String, f64)]) -> String {
    values
        .iter()
        .map(|(n, v)| format!("{n} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What `[explore]` is checked against: the rest of the validated problem.
pub(super) struct ExploreContext<'a> {
    /// The plant.
    pub plant: &'a Plant,
    /// Its operating point.
    pub x_eq: &'a [f64],
    /// The component library.
    pub library: &'a Library,
    /// The problem's constraints.
    pub constraints: &'a Constraints,
    /// The controller.
    pub controller: &'a Controller,
    /// The cost.
    pub cost: &'a crate::cost::Cost,
}

/// Builds `[explore]`.
pub(super) fn build_explore(
    src: &Source<'_>,
    cx: &ExploreContext<'_>,
    ex: &ExploreSpec,
) -> Result<ExploreDef, ProblemError> {
    let ExploreContext {
        plant,
        x_eq,
        library,
        constraints,
        controller,
        cost,
    } = *cx;
    let dofs = dofs(src, plant, ex.dofs.as_ref())?;
    if dofs.len() > 1 && cost.eta > 0.0 && cost.settle.as_ref().is_none_or(|s| s.states.is_empty())
    {
        return Err(src.key(
            "explore.dofs",
            "the designs at different DoFs are ranked by one J, but with cost.settle_weight > 0 \
             the settling time is by default the studied DoF's: give cost.settle.states",
        ));
    }
    let components = components(src, library, ex)?;
    let grid = match &ex.grid {
        Some(g) => count(src, g, "explore.grid", 2, MAX_EXPLORE_GRID as i64)?,
        None => DEFAULT_GRID,
    };
    let search = search_settings(src, "explore", &ex.search)?;
    let objective = objective(src, "explore", ex.objective.as_ref(), controller)?;
    let mut constraints = constraints.clone();
    if let Some(c) = &ex.constraints {
        super::constraints::apply(src, "explore.constraints", c, plant, &mut constraints)?;
    }
    let listed = match &components {
        ComponentChoice::Listed(v) => Some(v.as_slice()),
        ComponentChoice::Suggested { .. } => None,
    };
    let mut def = ExploreDef {
        dofs,
        components: components.clone(),
        grid,
        search,
        objective,
        constraints,
        bounds: bounds(src, library, listed, &ex.bounds)?,
        fixed: fixed(src, library, listed, &ex.fixed)?,
    };
    let poses = explored_poses(plant, x_eq, &def.dofs);
    check_overrides(src, library, ex, &mut def, &poses)?;
    Ok(def)
}

/// Why a value is neither the word nor a list of names (see [`names`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum NamesError {
    /// Another string.
    #[error("is {found:?}: {expected}")]
    OtherWord { found: String, expected: String },
    /// A list entry that is not a string.
    #[error("holds {found}: {expected}")]
    NotAString { found: String, expected: String },
    /// A name listed twice.
    #[error("names {0:?} twice")]
    Twice(String),
    /// An empty list.
    #[error("is empty: {expected}")]
    Empty { expected: String },
    /// Neither a string nor a list.
    #[error("is {found}: {expected}")]
    OtherType { found: String, expected: String },
}

/// A word (`None`) or a list of names.
fn names(v: &toml::Value, word: &str, what: &str) -> Result<Option<Vec<String>>, NamesError> {
    let expected = format!("expected \"{word}\" or a list of {what}");
    match v {
        toml::Value::String(s) if s == word => Ok(None),
        toml::Value::String(s) => Err(NamesError::OtherWord {
            found: s.clone(),
            expected,
        }),
        toml::Value::Array(a) => {
            let mut out: Vec<String> = Vec::with_capacity(a.len());
            for x in a {
                let Some(s) = x.as_str() else {
                    return Err(NamesError::NotAString {
                        found: x.to_string(),
                        expected,
                    });
                };
                if out.iter().any(|o| o == s) {
                    return Err(NamesError::Twice(s.to_string()));
                }
                out.push(s.to_string());
            }
            if out.is_empty() {
                return Err(NamesError::Empty { expected });
            }
            Ok(Some(out))
        }
        other => Err(NamesError::OtherType {
            found: other.to_string(),
            expected,
        }),
    }
}

fn dofs(
    src: &Source<'_>,
    plant: &Plant,
    v: Option<&Spanned<toml::Value>>,
) -> Result<Vec<usize>, ProblemError> {
    let all: Vec<&str> = plant.dofs().iter().map(|d| d.name.as_str()).collect();
    let Some(v) = v else {
        return if all.is_empty() {
            Err(src.key(
                "explore.dofs",
                "the plant declares no DoFs (plant.dofs): nothing to explore",
            ))
        } else {
            Ok((0..all.len()).collect())
        };
    };
    let at = |m: String| src.at(v.span(), "explore.dofs", m);
    match names(v.get_ref(), "all", "DoF names").map_err(|e| at(e.to_string()))? {
        None if all.is_empty() => Err(src.at(
            v.span(),
            "explore.dofs",
            "the plant declares no DoFs (plant.dofs): nothing to explore",
        )),
        None => Ok((0..all.len()).collect()),
        Some(list) => list
            .iter()
            .map(|n| {
                plant
                    .dof_index(n)
                    .ok_or_else(|| at(format!("unknown DoF {n:?} (DoFs: {})", all.join(", "))))
            })
            .collect(),
    }
}

fn components(
    src: &Source<'_>,
    library: &Library,
    ex: &ExploreSpec,
) -> Result<ComponentChoice, ProblemError> {
    let list = match &ex.components {
        None => None,
        Some(v) => {
            let at = |m: String| src.at(v.span(), "explore.components", m);
            let list = names(v.get_ref(), "suggested", "component names")
                .map_err(|e| at(e.to_string()))?;
            if let Some(l) = &list
                && let Some(bad) = l.iter().find(|n| library.get(n).is_none())
            {
                return Err(at(format!(
                    "unknown component {bad:?} (known: {})",
                    library.names().join(", ")
                )));
            }
            list
        }
    };
    match (list, &ex.top) {
        (Some(_), Some(t)) => Err(src.at(
            t.span(),
            "explore.top",
            "applies to components = \"suggested\" only: a list names its components",
        )),
        (Some(l), None) => Ok(ComponentChoice::Listed(l)),
        (None, Some(t)) => Ok(ComponentChoice::Suggested {
            top: count(src, t, "explore.top", 1, 100)?,
        }),
        (None, None) => Ok(ComponentChoice::Suggested { top: DEFAULT_TOP }),
    }
}

/// The component an override table names: in the library and, with a list, in the list.
fn override_component<'l, T>(
    src: &Source<'_>,
    library: &'l Library,
    listed: Option<&[String]>,
    key: &str,
    name: &str,
    v: &Spanned<T>,
) -> Result<&'l Component, ProblemError> {
    let c = library.get(name).ok_or_else(|| {
        src.at(
            v.span(),
            key,
            format!(
                "unknown component {name:?} (known: {})",
                library.names().join(", ")
            ),
        )
    })?;
    if let Some(l) = listed
        && !l.iter().any(|n| n == name)
    {
        return Err(src.at(
            v.span(),
            key,
            format!("component {name:?} is not among explore.components"),
        ));
    }
    Ok(c)
}

fn bounds(
    src: &Source<'_>,
    library: &Library,
    listed: Option<&[String]>,
    spec: &Overrides<Vec<f64>>,
) -> Result<BoundsOverrides, ProblemError> {
    let mut out = BTreeMap::new();
    for (cname, table) in spec {
        let ckey = format!("explore.bounds.{cname}");
        let c = override_component(src, library, listed, &ckey, cname, table)?;
        let mut v = Vec::new();
        for (pname, b) in table.get_ref() {
            let key = format!("{ckey}.{pname}");
            let p = component_param(src, b.span(), &key, c, pname, Role::Tuned)?;
            let (lo, hi) = bounds_pair(src, b, &key)?;
            if !inside(p, &[lo, hi]) {
                return Err(src.at(b.span(), key, outside_message(c, p, "")));
            }
            v.push((pname.clone(), (lo, hi)));
        }
        out.insert(cname.clone(), v);
    }
    Ok(out)
}

/// The word of `explore.fixed` for each DoF's operating-point position.
const OPERATING_POINT: &str = "operating_point";

fn fixed(
    src: &Source<'_>,
    library: &Library,
    listed: Option<&[String]>,
    spec: &Overrides<FixedSpec>,
) -> Result<BTreeMap<String, Vec<(String, Fixed)>>, ProblemError> {
    let mut out = BTreeMap::new();
    for (cname, table) in spec {
        let ckey = format!("explore.fixed.{cname}");
        let c = override_component(src, library, listed, &ckey, cname, table)?;
        let mut v = Vec::new();
        for (pname, x) in table.get_ref() {
            let key = format!("{ckey}.{pname}");
            let p = component_param(src, x.span(), &key, c, pname, Role::Tuned)?;
            let f = match x.get_ref() {
                FixedSpec::Value(value) => {
                    let located = Spanned::new(x.span(), *value);
                    Fixed::Value(fixed_value(src, &located, key, p)?)
                }
                FixedSpec::Word(w) if w == OPERATING_POINT => Fixed::OperatingPoint,
                FixedSpec::Word(w) => {
                    return Err(src.at(
                        x.span(),
                        key,
                        format!(
                            "is {w:?}: expected a number or {OPERATING_POINT:?} (each DoF's \
                             operating-point position)"
                        ),
                    ));
                }
            };
            v.push((pname.clone(), f));
        }
        out.insert(cname.clone(), v);
    }
    Ok(out)
}

/// `(DoF name, angular, operating-point position)` of each explored DoF.
fn explored_poses(plant: &Plant, x_eq: &[f64], dofs: &[usize]) -> Vec<(String, bool, f64)> {
    dofs.iter()
        .map(|&i| {
            let d = &plant.dofs()[i];
            (d.name.clone(), d.angular, x_eq[d.position])
        })
        .collect()
}

/// Every `"operating_point"` value lies inside its parameter's bounds at each explored DoF in
/// the component's domain (where the component can be tried).
fn check_operating_points(
    src: &Source<'_>,
    library: &Library,
    ex: &ExploreSpec,
    def: &ExploreDef,
    poses: &[(String, bool, f64)],
) -> Result<(), ProblemError> {
    for (cname, params) in &def.fixed {
        let Some(c) = library.get(cname) else {
            continue;
        };
        for (pname, f) in params {
            if *f != Fixed::OperatingPoint {
                continue;
            }
            let Some(p) = c.param(pname) else { continue };
            let outside = poses.iter().find(|(_, angular, q)| {
                crate::components::Domain::of_dof(*angular) == c.domain() && !p.admits(*q)
            });
            if let Some((dof, _, q)) = outside {
                return Err(src.at(
                    ex.fixed[cname.as_str()].get_ref()[pname].span(),
                    format!("explore.fixed.{cname}.{pname}"),
                    format!(
                        "is {OPERATING_POINT:?}: at {dof} that is {q}, outside the component's \
                         bounds [{}, {}] {}",
                        p.bounds.0, p.bounds.1, p.unit
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A parameter both bounded and fixed is an error; so is an override that keeps the component
/// acting at its baseline values (the exploration's baseline is the unadapted loop).
fn check_overrides(
    src: &Source<'_>,
    library: &Library,
    ex: &ExploreSpec,
    def: &mut ExploreDef,
    poses: &[(String, bool, f64)],
) -> Result<(), ProblemError> {
    check_operating_points(src, library, ex, def, poses)?;
    for (cname, params) in &def.fixed {
        for (pname, _) in params {
            if def
                .bounds
                .get(cname)
                .is_some_and(|b| b.iter().any(|(n, _)| n == pname))
            {
                let span = ex.bounds[cname].get_ref()[pname].span();
                return Err(src.at(
                    span,
                    format!("explore.bounds.{cname}.{pname}"),
                    format!("{pname:?} is also held fixed in explore.fixed.{cname}"),
                ));
            }
        }
    }
    let named: Vec<&String> = def.bounds.keys().chain(def.fixed.keys()).collect();
    for cname in named {
        let Some(c) = library.get(cname) else {
            continue;
        };
        let at = |(_, angular, _): &&(String, bool, f64)| {
            crate::components::Domain::of_dof(*angular) == c.domain()
        };
        let q_eq = poses.iter().find(at).map_or(0.0, |p| p.2);
        if let Some(why) = def.baseline_problem(c, q_eq) {
            let (table, span) = match ex.bounds.get(cname.as_str()) {
                Some(t) => ("bounds", t.span()),
                None => ("fixed", ex.fixed[cname.as_str()].span()),
            };
            return Err(src.at(
                span,
                format!("explore.{table}.{cname}"),
                format!("component {cname:?}: {why}"),
            ));
        }
    }
    Ok(())
}
