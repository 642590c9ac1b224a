//! Tuned parameters and component values, checked one way for `[[study]]` and `[explore]`: a
//! `[lo, hi]` pair, a component's parameter by name, a value held fixed inside its bounds, a
//! grid or bounds inside the component's, an even grid over bounds and the number of grid
//! points. Each check reports at the key and span its caller gives.

use std::ops::Range;

use toml::Spanned;

use super::error::{ProblemError, Source};
use super::model::ParamDef;
use crate::components::{Component, ComponentParam};

/// `[lo, hi]` with finite `lo < hi`.
pub(super) fn bounds_pair(
    src: &Source<'_>,
    b: &Spanned<Vec<f64>>,
    key: impl Into<String>,
) -> Result<(f64, f64), ProblemError> {
    let v = b.get_ref();
    if v.len() != 2 || !v.iter().all(|x| x.is_finite()) || v[0] >= v[1] {
        return Err(src.at(b.span(), key, "expected [lo, hi] with finite lo < hi"));
    }
    Ok((v[0], v[1]))
}

/// How a key names a component's parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
    /// Held at a value (`fixed.<name>`): "has no parameter".
    Fixed,
    /// Searched (`parameter.name`, `explore.bounds.<component>.<name>`): "has no tunable
    /// parameter".
    Tuned,
}

/// The names of a component's parameters, comma-separated.
fn names(c: &Component) -> String {
    c.params()
        .iter()
        .map(|p| p.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// `component`'s parameter `name`, or an error at `span` listing its parameters.
pub(super) fn component_param<'c>(
    src: &Source<'_>,
    span: Range<usize>,
    key: impl Into<String>,
    component: &'c Component,
    name: &str,
    role: Role,
) -> Result<&'c ComponentParam, ProblemError> {
    component.param(name).ok_or_else(|| {
        let what = match role {
            Role::Fixed => "parameter",
            Role::Tuned => "tunable parameter",
        };
        src.at(
            span,
            key,
            format!(
                "component {:?} has no {what} {name:?} (its parameters: {})",
                component.name(),
                names(component)
            ),
        )
    })
}

/// A value held fixed: finite and inside the parameter's bounds.
pub(super) fn fixed_value(
    src: &Source<'_>,
    v: &Spanned<f64>,
    key: impl Into<String>,
    p: &ComponentParam,
) -> Result<f64, ProblemError> {
    let value = *v.get_ref();
    if !p.admits(value) {
        return Err(src.at(
            v.span(),
            key,
            format!(
                "is {value}, outside the component's bounds [{}, {}] {}",
                p.bounds.0, p.bounds.1, p.unit
            ),
        ));
    }
    Ok(value)
}

/// Whether every value lies inside the parameter's bounds.
pub(super) fn inside(p: &ComponentParam, values: &[f64]) -> bool {
    values.iter().all(|&x| x >= p.bounds.0 && x <= p.bounds.1)
}

/// "`what` must lie inside the bounds of component C's parameter p: [lo, hi] unit" (`what`
/// left out where the key says it).
pub(super) fn outside_message(component: &Component, p: &ComponentParam, what: &str) -> String {
    let (lo, hi) = p.bounds;
    let what = if what.is_empty() {
        String::new()
    } else {
        format!("{what} ")
    };
    format!(
        "{what}must lie inside the bounds of component {:?}'s parameter {:?}: [{lo}, {hi}] {}",
        component.name(),
        p.name,
        p.unit
    )
}

/// Grid points of a parameter given by its bounds alone.
pub const DEFAULT_GRID: usize = 7;

/// `n >= 2` evenly spaced values from `lo` to `hi`, both included: the grid of a parameter
/// given by its bounds alone (a study's, and every pair's of an exploration).
pub fn even_grid((lo, hi): (f64, f64), n: usize) -> Vec<f64> {
    let last = (n.max(2) - 1) as f64;
    (0..n.max(2))
        .map(|i| lo + (hi - lo) * i as f64 / last)
        .collect()
}

impl ParamDef {
    /// A parameter searched over `bounds` on an even grid of `n` points.
    pub fn over_bounds(name: impl Into<String>, bounds: (f64, f64), n: usize) -> Self {
        ParamDef {
            name: name.into(),
            grid: even_grid(bounds, n),
            bounds,
        }
    }
}

/// The number of points of the parameters' grid (the Cartesian product; saturating).
pub fn grid_points(params: &[ParamDef]) -> usize {
    params
        .iter()
        .fold(1usize, |n, p| n.saturating_mul(p.grid.len().max(1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_grids_and_their_products() {
        assert_eq!(even_grid((0.0, 1.0), 3), [0.0, 0.5, 1.0]);
        assert_eq!(even_grid((0.0, 1.0), 1), [0.0, 1.0]);
        let p = ParamDef::over_bounds("k", (0.0, 30.0), 7);
        assert_eq!(p.grid.len(), 7);
        assert_eq!(p.grid[6], 30.0);
        let q = ParamDef::over_bounds("c", (0.0, 1.0), 5);
        assert_eq!(grid_points(&[p, q]), 35);
        assert_eq!(grid_points(&[]), 1);
    }
}
