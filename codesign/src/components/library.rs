//! The library file format (serde structs mirroring the TOML), its validation into
//! [`Component`]s, and the [`Library`] collection.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::{Component, ComponentError, ComponentParam, Domain, LawKind};
use crate::fit::Family;

/// The default library, embedded in the binary.
const EMBEDDED_TOML: &str = include_str!("../../components.toml");

/// Name the embedded library's components report as their source.
pub(super) const EMBEDDED_NAME: &str = "<embedded>";

/// A library file: `[[component]]` tables.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct LibrarySpec {
    #[serde(default)]
    component: Vec<ComponentSpec>,
}

/// One `[[component]]` table, as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct ComponentSpec {
    name: String,
    domain: Domain,
    description: String,
    law: LawKind,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    fixed: BTreeMap<String, f64>,
    classes: Vec<Family>,
    energy: String,
    #[serde(default, rename = "parameter")]
    parameters: Vec<ParamSpec>,
}

/// One `[[component.parameter]]` table, as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct ParamSpec {
    name: String,
    unit: String,
    default: f64,
    bounds: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    field: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scale: Option<f64>,
}

/// A collection of components with unique names.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Library {
    components: Vec<Component>,
}

impl Library {
    /// The default library (`codesign/components.toml`, embedded at build time, parsed once).
    pub fn embedded() -> Library {
        static EMBEDDED: OnceLock<Library> = OnceLock::new();
        EMBEDDED
            .get_or_init(|| {
                // The embedded file is part of the program; its validity is a unit test.
                Library::from_toml(EMBEDDED_NAME, EMBEDDED_TOML)
                    .unwrap_or_else(|e| panic!("embedded component library: {e}"))
            })
            .clone()
    }

    /// Parses and validates a library file's text; `name` names the file in errors.
    pub fn from_toml(name: &str, text: &str) -> Result<Library, ComponentError> {
        let spec: LibrarySpec = toml::from_str(text).map_err(|e| syntax_error(name, text, &e))?;
        if spec.component.is_empty() {
            return Err(ComponentError::Invalid {
                file: name.to_string(),
                index: None,
                component: None,
                key: "component".into(),
                message: "the library has no [[component]] tables".into(),
            });
        }
        let mut components: Vec<Component> = Vec::with_capacity(spec.component.len());
        for (i, c) in spec.component.iter().enumerate() {
            let comp = validate(name, i, c)?;
            if let Some(j) = components.iter().position(|o| o.name == comp.name) {
                return Err(invalid(
                    name,
                    i,
                    &c.name,
                    "name",
                    format!("duplicate component name (also component[{j}])"),
                ));
            }
            components.push(comp);
        }
        Ok(Library { components })
    }

    /// Reads and validates a library file.
    pub fn load(path: &Path) -> Result<Library, ComponentError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ComponentError::Read {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ComponentError::Read {
            file: file.clone(),
            message: format!(
                "not a UTF-8 text file (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        })?;
        Library::from_toml(&file, &text)
    }

    /// The embedded library, extended by a user file when one is given.
    pub fn embedded_with(user: Option<&Path>) -> Result<Library, ComponentError> {
        let mut lib = Library::embedded();
        if let Some(p) = user {
            lib.extend(Library::load(p)?);
        }
        Ok(lib)
    }

    /// Adds `other`'s components: a component with a name already present replaces it in place,
    /// a new name is appended.
    pub fn extend(&mut self, other: Library) {
        for c in other.components {
            match self.components.iter_mut().find(|o| o.name == c.name) {
                Some(slot) => *slot = c,
                None => self.components.push(c),
            }
        }
    }

    /// A component by name.
    pub fn get(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    /// All components, in file order (extensions appended).
    pub fn components(&self) -> &[Component] {
        &self.components
    }

    /// Component names, in order.
    pub fn names(&self) -> Vec<&str> {
        self.components.iter().map(|c| c.name.as_str()).collect()
    }

    /// Number of components.
    pub fn len(&self) -> usize {
        self.components.len()
    }

    /// Whether the library has no components.
    pub fn is_empty(&self) -> bool {
        self.components.is_empty()
    }

    /// The library in the file format (TOML); [`Library::from_toml`] reads it back.
    pub fn to_toml(&self) -> String {
        let spec = LibrarySpec {
            component: self.components.iter().map(to_spec).collect(),
        };
        // Every field is a string, a float, a list or a table of those: serialisation cannot fail.
        toml::to_string(&spec).unwrap_or_else(|e| panic!("serialising a component library: {e}"))
    }
}

/// A located syntax or type error.
fn syntax_error(file: &str, text: &str, e: &toml::de::Error) -> ComponentError {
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
fn line_col(text: &str, offset: usize) -> (usize, usize) {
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

fn invalid(
    file: &str,
    index: usize,
    component: &str,
    key: &str,
    message: impl Into<String>,
) -> ComponentError {
    ComponentError::Invalid {
        file: file.to_string(),
        index: Some(index),
        component: Some(component.to_string()),
        key: key.to_string(),
        message: message.into(),
    }
}

/// Names of components and parameters: an ASCII letter, then letters, digits, `_` or `-`.
fn valid_name(s: &str) -> bool {
    let mut ch = s.chars();
    ch.next().is_some_and(|c| c.is_ascii_alphabetic())
        && ch.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// A predicate on a law field's value and its statement in words.
type FieldRule = (fn(f64) -> bool, &'static str);

/// A rule on a law field beyond finiteness: whether a value is admissible, and the rule in words.
/// Each rule is a lower bound, so a parameter's whole range is admissible when its two ends are.
fn field_rule(law: LawKind, field: &str) -> Option<FieldRule> {
    match (law, field) {
        (LawKind::Magnet, "d") => Some((|x| x > 0.0, "the field's length scale d must be > 0")),
        (LawKind::Magnet, "f_max") => Some((|x| x >= 0.0, "the peak force f_max must be >= 0")),
        _ => None,
    }
}

/// Validates one component table.
fn validate(file: &str, index: usize, c: &ComponentSpec) -> Result<Component, ComponentError> {
    let err = |key: &str, message: String| invalid(file, index, &c.name, key, message);
    if !valid_name(&c.name) {
        return Err(err(
            "name",
            "expected an ASCII letter followed by letters, digits, '_' or '-'".into(),
        ));
    }
    if c.description.trim().is_empty() {
        return Err(err("description", "must not be empty".into()));
    }
    if c.energy.trim().is_empty() {
        return Err(err(
            "energy",
            "must not be empty: give the energy form the component adds (section II-C)".into(),
        ));
    }
    if c.classes.is_empty() {
        return Err(err(
            "classes",
            "must list at least one portrait class (spiral, centre, star, improper, node, saddle)"
                .into(),
        ));
    }
    for (i, f) in c.classes.iter().enumerate() {
        if c.classes[..i].contains(f) {
            return Err(err("classes", format!("lists {f} twice")));
        }
    }
    let law_fields = c.law.fields();
    let fields_list = law_fields.join(", ");

    // Fixed fields.
    let mut set: BTreeMap<&str, String> = BTreeMap::new();
    for (f, &v) in &c.fixed {
        let key = format!("fixed.{f}");
        if !law_fields.contains(&f.as_str()) {
            return Err(err(
                &key,
                format!(
                    "is not a field of the {} law (fields: {fields_list})",
                    c.law
                ),
            ));
        }
        if !v.is_finite() {
            return Err(err(&key, format!("value {v} is not finite")));
        }
        if let Some((admits, what)) = field_rule(c.law, f)
            && !admits(v)
        {
            return Err(err(&key, format!("value {v}: {what}")));
        }
        if c.law == LawKind::Magnet && f == "polarity" && v != 1.0 && v != -1.0 {
            return Err(err(
                &key,
                format!("value {v}: must be 1 (attracting) or -1 (repelling)"),
            ));
        }
        set.insert(f.as_str(), key);
    }

    // Tunable parameters.
    if c.parameters.is_empty() {
        return Err(err(
            "parameter",
            "a component needs at least one tunable [[component.parameter]] (step 4 tunes its magnitude)".into(),
        ));
    }
    let mut params: Vec<ComponentParam> = Vec::with_capacity(c.parameters.len());
    for p in &c.parameters {
        let pkey = |k: &str| format!("parameter {}: {k}", p.name);
        if !valid_name(&p.name) {
            return Err(err(
                &format!("parameter {:?}", p.name),
                "name: expected an ASCII letter followed by letters, digits, '_' or '-'".into(),
            ));
        }
        if params.iter().any(|o| o.name == p.name) {
            return Err(err(
                &format!("parameter {}", p.name),
                "duplicate parameter name".into(),
            ));
        }
        if p.unit.trim().is_empty() {
            return Err(err(
                &pkey("unit"),
                "must not be empty (write \"1\" for a dimensionless value)".into(),
            ));
        }
        let field = p.field.clone().unwrap_or_else(|| p.name.clone());
        if !law_fields.contains(&field.as_str()) {
            let how = if p.field.is_some() {
                "field"
            } else {
                "field (defaults to the parameter's name)"
            };
            return Err(err(
                &pkey(how),
                format!(
                    "{field:?} is not a field of the {} law (fields: {fields_list}); set field = \"...\"",
                    c.law
                ),
            ));
        }
        if let Some(other) = set.get(field.as_str()) {
            return Err(err(
                &pkey("field"),
                format!("sets law field {field}, which {other} also sets"),
            ));
        }
        let scale = p.scale.unwrap_or(1.0);
        if !scale.is_finite() || scale == 0.0 {
            return Err(err(
                &pkey("scale"),
                format!("value {scale}: expected a finite, non-zero number"),
            ));
        }
        if p.bounds.len() != 2 {
            return Err(err(
                &pkey("bounds"),
                format!("expected [lo, hi], got {} values", p.bounds.len()),
            ));
        }
        let (lo, hi) = (p.bounds[0], p.bounds[1]);
        if !lo.is_finite() || !hi.is_finite() {
            return Err(err(&pkey("bounds"), format!("[{lo}, {hi}] must be finite")));
        }
        if lo >= hi {
            return Err(err(
                &pkey("bounds"),
                format!("[{lo}, {hi}] must satisfy lo < hi"),
            ));
        }
        if !p.default.is_finite() || p.default < lo || p.default > hi {
            return Err(err(
                &pkey("default"),
                format!("{} must lie inside bounds [{lo}, {hi}]", p.default),
            ));
        }
        if c.law == LawKind::Magnet && field == "polarity" {
            return Err(err(
                &pkey("field"),
                "the magnet's polarity is not tunable: fix it to 1 or -1".into(),
            ));
        }
        if let Some((admits, what)) = field_rule(c.law, &field)
            && let Some(bad) = [scale * lo, scale * hi].into_iter().find(|x| !admits(*x))
        {
            return Err(err(
                &pkey("bounds"),
                format!(
                    "[{lo}, {hi}] give law field {field} = {bad} at an end: {what} over the whole range"
                ),
            ));
        }
        set.insert(
            law_fields
                .iter()
                .find(|f| **f == field)
                .copied()
                .unwrap_or_default(),
            format!("parameter {}", p.name),
        );
        params.push(ComponentParam {
            name: p.name.clone(),
            unit: p.unit.clone(),
            default: p.default,
            bounds: (lo, hi),
            field,
            scale,
        });
    }

    // Fields that must not default to 0.
    if c.law == LawKind::Magnet {
        if !set.contains_key("polarity") {
            return Err(err(
                "fixed.polarity",
                "missing: a magnet must fix polarity = 1 (attracting) or -1 (repelling)".into(),
            ));
        }
        if !set.contains_key("d") {
            return Err(err(
                "fixed.d",
                "missing: the magnet's length scale d (> 0) must be fixed or tunable".into(),
            ));
        }
    }

    let fixed: Vec<(String, f64)> = law_fields
        .iter()
        .filter_map(|f| c.fixed.get(*f).map(|v| (f.to_string(), *v)))
        .collect();
    Ok(Component {
        name: c.name.clone(),
        domain: c.domain,
        description: c.description.trim().to_string(),
        law: c.law,
        energy: c.energy.trim().to_string(),
        fixed,
        params,
        classes: c.classes.clone(),
        source: file.to_string(),
    })
}

/// A component back in the file format.
fn to_spec(c: &Component) -> ComponentSpec {
    ComponentSpec {
        name: c.name.clone(),
        domain: c.domain,
        description: c.description.clone(),
        law: c.law,
        fixed: c.fixed.iter().cloned().collect(),
        classes: c.classes.clone(),
        energy: c.energy.clone(),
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
