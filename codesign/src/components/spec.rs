//! The library file format: serde structs mirroring the TOML, located syntax errors, and the
//! way back from a [`Component`] to its table.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::component::LawDef;
use super::{ClassOrigin, Component, ComponentError, Domain, LawKind};
use crate::component_law::TableExtrapolation;
use crate::fit::Family;

/// A library file: `[[component]]` tables.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LibrarySpec {
    #[serde(default)]
    pub component: Vec<ComponentSpec>,
}

/// One `[[component]]` table, as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ComponentSpec {
    pub name: String,
    pub domain: Domain,
    pub description: String,
    pub law: LawKind,
    /// The formula of `law = "expression"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<String>,
    /// The CSV file of `law = "table"`, relative to the library file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<String>,
    /// Outside a table: `"error"` (default) or `"linear"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extrapolate: Option<TableExtrapolation>,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub fixed: BTreeMap<String, f64>,
    /// Omitted: derived from the law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub classes: Option<Vec<Family>>,
    /// Omitted: derived from the law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy: Option<String>,
    #[serde(default, rename = "parameter")]
    pub parameters: Vec<ParamSpec>,
}

/// One `[[component.parameter]]` table, as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ParamSpec {
    pub name: String,
    pub unit: String,
    pub default: f64,
    pub bounds: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
}

/// Where the `force` string of each component is in the file (a second, lenient read of the
/// same text).
#[derive(Debug, Default, Deserialize)]
struct LocationSpec {
    #[serde(default)]
    component: Vec<ComponentLocations>,
}

#[derive(Debug, Default, Deserialize)]
struct ComponentLocations {
    force: Option<toml::Spanned<String>>,
}

/// 1-based line of each component's `force` value.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Lines {
    pub force: Option<usize>,
}

/// The lines of every component's `force` value, in file order.
pub(super) fn law_lines(text: &str) -> Vec<Lines> {
    let spec: LocationSpec = toml::from_str(text).unwrap_or_default();
    let line =
        |s: &Option<toml::Spanned<String>>| s.as_ref().map(|v| line_col(text, v.span().start).0);
    spec.component
        .iter()
        .map(|c| Lines {
            force: line(&c.force),
        })
        .collect()
}

/// A located syntax or type error.
pub(super) fn syntax_error(file: &str, text: &str, e: &toml::de::Error) -> ComponentError {
    let message = e.message().trim().replace('\n', " ");
    let (location, key) = match e.span() {
        Some(span) => (
            Some(line_col(text, span.start)),
            key_path_at(text, span.start),
        ),
        None => (None, None),
    };
    ComponentError::Syntax {
        file: file.to_string(),
        location,
        key,
        message,
    }
}

/// 1-based (line, column) of a byte offset.
pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
    (line, col)
}

/// The key path at a byte offset in a library file: `component[i]`, `component[i].parameter[j]`
/// (indices within the file, parameters counted per component) and the key on that line.
fn key_path_at(text: &str, offset: usize) -> Option<String> {
    let mut table: Option<String> = None;
    let (mut ci, mut pi): (Option<usize>, Option<usize>) = (None, None);
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        let end = start + line.len();
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[").and_then(|s| s.split("]]").next()) {
            match h.trim() {
                "component" => {
                    ci = Some(ci.map_or(0, |i| i + 1));
                    pi = None;
                    table = ci.map(|i| format!("component[{i}]"));
                }
                "component.parameter" => {
                    pi = Some(pi.map_or(0, |j| j + 1));
                    table = Some(format!(
                        "component[{}].parameter[{}]",
                        ci.unwrap_or(0),
                        pi.unwrap_or(0)
                    ));
                }
                other => table = Some(other.to_string()),
            }
        } else if let Some(h) = t.strip_prefix('[').and_then(|s| s.split(']').next()) {
            table = Some(h.trim().to_string());
        }
        if offset < end || end == text.len() {
            let key = t
                .split_once('=')
                .map(|(k, _)| k.trim().trim_matches('"').to_string())
                .filter(|k| !k.is_empty() && !k.starts_with('['));
            return match (table, key) {
                (Some(t), Some(k)) => Some(format!("{t}.{k}")),
                (Some(t), None) => Some(t),
                (None, k) => k,
            };
        }
        start = end;
    }
    None
}

/// A component back in the file format.
pub(super) fn to_spec(c: &Component) -> ComponentSpec {
    let (force, table, extrapolate) = match &c.law_def {
        LawDef::Builtin => (None, None, None),
        LawDef::Expression(e) => (Some(e.source().to_string()), None, None),
        LawDef::Table { table, file, .. } => (None, Some(file.clone()), Some(table.extrapolate())),
    };
    ComponentSpec {
        name: c.name.clone(),
        domain: c.domain,
        description: c.description.clone(),
        law: c.law,
        force,
        table,
        extrapolate,
        fixed: c.fixed.iter().cloned().collect(),
        classes: match c.class_origin {
            ClassOrigin::Declared => Some(c.classes.clone()),
            ClassOrigin::Derived(_) => None,
        },
        energy: (!c.energy_derived).then(|| c.energy.clone()),
        parameters: c
            .params
            .iter()
            .map(|p| ParamSpec {
                name: p.name.clone(),
                unit: p.unit.clone(),
                default: p.default,
                bounds: vec![p.bounds.0, p.bounds.1],
                field: (p.field != p.name).then(|| p.field.clone()),
                // Exact: 1 is the documented default and round-trips through TOML unchanged.
                scale: (p.scale != 1.0).then_some(p.scale),
            })
            .collect(),
    }
}
