//! [`components`]: the component library (step 3), or the components ranked for a portrait
//! class (`codesign components`, the Python `codesign.components`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::{Value, json};

use super::Error;
use crate::components::{ClassOrigin, Component, Library, Suggestion};
use crate::fit::Family;
use crate::format::compact as num;
use crate::options::{Field, OptionError};

/// Options of [`components`].
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ComponentsOptions {
    /// Extra component library (TOML): its components are added to the embedded library or
    /// replace ones of the same name (default none).
    pub library: Option<PathBuf>,
    /// Rank the components that can render this portrait class (default: list the library).
    pub class: Option<Family>,
    /// With `class`: the DoF is angular (rotational components first; translational
    /// otherwise). Default false.
    pub angular: bool,
}

impl ComponentsOptions {
    /// Checks the options: `angular` needs `class`.
    pub fn validate(&self) -> Result<(), OptionError> {
        if self.angular && self.class.is_none() {
            return Err(OptionError::at(Field::Angular)
                .text(": needs ")
                .field(Field::Class));
        }
        Ok(())
    }
}

/// A class name (`spiral`, ...) for [`ComponentsOptions::class`], listing the valid ones
/// otherwise.
pub fn parse_class(s: &str) -> Result<Family, OptionError> {
    s.parse::<Family>()
        .map_err(|e| OptionError::at(Field::Class).text(format!(": {e}")))
}

/// The components ranked for a class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ranking {
    /// The class.
    pub class: Family,
    /// Whether the DoF is angular.
    pub angular: bool,
    /// The components that can render it, best first.
    pub suggestions: Vec<Suggestion>,
}

/// What [`components`] returns. Its serialisation is the document `codesign components
/// --json` prints: `{"components": [...], "warnings": [...]}`, or with a class `{"class",
/// "angular", "suggestions"}`.
#[derive(Debug, Clone)]
pub struct ComponentsReport {
    /// The library: the embedded one extended by the user's.
    pub library: Library,
    /// Where its components came from (`embedded library + FILE (2 added, 1 replaced)`).
    pub origin: String,
    /// With a class: the ranking.
    pub ranking: Option<Ranking>,
}

impl Serialize for ComponentsReport {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_json().serialize(s)
    }
}

/// The embedded library extended by a user library file, with a description of where its
/// components came from ("embedded library + FILE (2 added, 1 replaced)").
pub fn load_library(path: Option<&Path>) -> Result<(Library, String), Error> {
    let mut lib = Library::embedded();
    let mut origin = "embedded library".to_string();
    if let Some(path) = path {
        let user = Library::load(path)?;
        let replaced = user.names().iter().filter(|n| lib.get(n).is_some()).count();
        origin = format!(
            "embedded library + {} ({} added, {replaced} replaced)",
            path.display(),
            user.len() - replaced
        );
        lib.extend(user);
    }
    Ok((lib, origin))
}

/// Loads the library and, with a class, ranks its components.
pub fn components(options: &ComponentsOptions) -> Result<ComponentsReport, Error> {
    options.validate()?;
    let (library, origin) = load_library(options.library.as_deref())?;
    let ranking = options.class.map(|class| Ranking {
        class,
        angular: options.angular,
        suggestions: library.rank(class, options.angular),
    });
    Ok(ComponentsReport {
        library,
        origin,
        ranking,
    })
}

impl ComponentsReport {
    /// The library's warnings (declared classes the law does not render).
    pub fn warnings(&self) -> Vec<String> {
        self.library
            .warnings()
            .iter()
            .map(|w| w.to_string())
            .collect()
    }

    /// The JSON document.
    pub fn to_json(&self) -> Value {
        match &self.ranking {
            Some(r) => json!({
                "class": r.class,
                "angular": r.angular,
                "suggestions": r.suggestions,
            }),
            None => {
                let comps: Vec<Value> = self
                    .library
                    .components()
                    .iter()
                    .map(component_json)
                    .collect();
                json!({ "components": comps, "warnings": self.library.warnings() })
            }
        }
    }

    /// The readable form: the library as a table, or the ranking.
    pub fn to_text(&self) -> String {
        match &self.ranking {
            Some(r) => ranking_text(&self.library, &self.origin, r),
            None => library_text(&self.library, &self.origin),
        }
    }
}

fn ranking_text(lib: &Library, origin: &str, r: &Ranking) -> String {
    let class = r.class;
    let dof = if r.angular {
        "an angular"
    } else {
        "a translational"
    };
    if r.suggestions.is_empty() {
        return format!("no component in the {origin} renders the {class} class\n");
    }
    let mut out =
        format!("Components for the {class} class at {dof} DoF, best first ({origin}):\n");
    let rows: Vec<Vec<Vec<String>>> = r
        .suggestions
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let c = lib
                .get(&s.component)
                .map(|c| (0..c.params().len()).map(|j| param_text(c, j)).collect());
            vec![
                vec![format!("{}", i + 1)],
                vec![s.component.clone()],
                vec![format!("{:.3}", s.score)],
                c.unwrap_or_default(),
                s.reason.split("; ").map(str::to_string).collect(),
            ]
        })
        .collect();
    out.push_str(&table(
        &["#", "component", "score", "parameters", "reason"],
        &rows,
    ));
    out
}

fn library_text(lib: &Library, origin: &str) -> String {
    let rows: Vec<Vec<Vec<String>>> = lib
        .components()
        .iter()
        .map(|c| {
            vec![
                vec![c.name().to_string()],
                vec![c.domain().to_string()],
                law_cell(c),
                classes_cell(c),
                (0..c.params().len()).map(|j| param_text(c, j)).collect(),
            ]
        })
        .collect();
    let mut out = table(&["name", "domain", "law", "classes", "parameters"], &rows);
    out.push_str(&derivations_text(lib));
    let _ = writeln!(
        out,
        "\n{} components ({origin}); classes are listed primary first.",
        lib.len()
    );
    out
}

/// One parameter as `k = 1 N m/rad in [0, 100]`, with the law mapping when it is not the
/// identity.
fn param_text(c: &Component, i: usize) -> String {
    let p = &c.params()[i];
    let mut s = format!(
        "{} = {} {} in [{}, {}]",
        p.name,
        num(p.default),
        p.unit,
        num(p.bounds.0),
        num(p.bounds.1)
    );
    if p.scale != 1.0 {
        s.push_str(&format!(" (law {} = {} {})", p.field, num(p.scale), p.name));
    } else if p.field != p.name {
        s.push_str(&format!(" (law {})", p.field));
    }
    s
}

fn component_json(c: &Component) -> Value {
    let fixed: serde_json::Map<String, Value> = c
        .fixed()
        .iter()
        .map(|(k, v)| (k.clone(), json!(v)))
        .collect();
    let params: Vec<Value> = c
        .params()
        .iter()
        .map(|p| {
            json!({
                "name": p.name,
                "unit": p.unit,
                "default": p.default,
                "bounds": [p.bounds.0, p.bounds.1],
                "field": p.field,
                "scale": p.scale,
            })
        })
        .collect();
    let derivation = match c.class_origin() {
        ClassOrigin::Derived(d) => json!(d),
        ClassOrigin::Declared => Value::Null,
    };
    let mut v = json!({
        "name": c.name(),
        "domain": c.domain(),
        "law": c.law(),
        "description": c.description(),
        "energy": c.energy(),
        "fixed": fixed,
        "parameters": params,
        "classes": c.classes(),
        "classes_derived": !derivation.is_null(),
        "class_derivation": derivation,
        "default_law": c.default_law(),
        "source": c.source(),
    });
    if let Some(f) = c.force_expression() {
        v["force"] = json!(f);
    }
    if let (Some((file, path)), Some(t)) = (c.table_file(), c.table()) {
        v["table"] = json!(file);
        v["table_path"] = json!(path.display().to_string());
        v["extrapolate"] = json!(t.extrapolate());
    }
    v
}

/// The law column: its kind, then the formula or the table file.
fn law_cell(c: &Component) -> Vec<String> {
    let mut cell = vec![c.law().to_string()];
    if let Some(f) = c.force_expression() {
        cell.push(format!("F = {f}"));
    }
    if let (Some((file, _)), Some(t)) = (c.table_file(), c.table()) {
        let size = match t.qd().len() {
            0 => format!("{} points", t.q().len()),
            n => format!("{} x {n} points", t.q().len()),
        };
        cell.push(format!("{file} ({size})"));
    }
    cell
}

/// The classes column, marked when derived from the law.
fn classes_cell(c: &Component) -> Vec<String> {
    let classes: Vec<&str> = c.classes().iter().map(|f| f.name()).collect();
    let mut cell = vec![classes.join(", ")];
    if matches!(c.class_origin(), ClassOrigin::Derived(_)) {
        cell.push("(derived from the law)".into());
    }
    cell
}

/// The explanation of every derived class list, one paragraph each.
fn derivations_text(lib: &Library) -> String {
    let mut out = String::new();
    for c in lib.components() {
        if let ClassOrigin::Derived(d) = c.class_origin() {
            if out.is_empty() {
                out.push_str(
                    "\nClasses derived from the law (linearised at the DoF's zero with default parameters;\n\
                     dF/dq < 0 elastic: spiral, centre; dF/dqd < 0 dissipative: node, improper, star;\n\
                     both: spiral, improper, node; dF/dq > 0 negative stiffness: saddle):\n",
                );
            }
            let _ = writeln!(out, "  {}: {}", c.name(), d.explanation);
        }
    }
    out
}

/// Rows as left-aligned columns; a cell may hold several lines (continuation rows).
fn table(header: &[&str], rows: &[Vec<Vec<String>>]) -> String {
    let n = header.len();
    let mut width: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (j, cell) in r.iter().enumerate() {
            for line in cell {
                width[j] = width[j].max(line.chars().count());
            }
        }
    }
    let mut out = String::new();
    let mut line = |cells: &[&str]| {
        let mut s = String::new();
        for (j, c) in cells.iter().enumerate() {
            if j + 1 == n {
                s.push_str(c);
            } else {
                s.push_str(&format!("{c:<w$}  ", w = width[j]));
            }
        }
        out.push_str(s.trim_end());
        out.push('\n');
    };
    line(header);
    for r in rows {
        let height = r.iter().map(Vec::len).max().unwrap_or(1).max(1);
        for k in 0..height {
            let cells: Vec<&str> = r
                .iter()
                .map(|c| c.get(k).map_or("", String::as_str))
                .collect();
            line(&cells);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_names_parse_and_unknown_ones_list_the_valid_names() {
        assert_eq!(parse_class("spiral"), Ok(Family::Spiral));
        assert_eq!(parse_class(" Saddle"), Ok(Family::Saddle));
        let e = parse_class("center").unwrap_err();
        assert_eq!(e.field, Field::Class);
        let e = e.to_string();
        assert!(
            e.starts_with("class: ")
                && e.contains("center")
                && e.contains("centre")
                && e.contains("improper"),
            "{e}"
        );
    }

    #[test]
    fn angular_needs_a_class() {
        let o = ComponentsOptions {
            angular: true,
            ..ComponentsOptions::default()
        };
        assert_eq!(
            o.validate().unwrap_err().to_string(),
            "angular: needs class"
        );
        let r = components(&ComponentsOptions {
            class: Some(Family::Saddle),
            ..ComponentsOptions::default()
        })
        .unwrap();
        assert_eq!(r.to_json()["class"], "saddle");
        assert!(r.to_text().contains("Components for the saddle class"));
    }

    #[test]
    fn parameters_print_with_units_bounds_and_their_law_mapping() {
        let lib = Library::embedded();
        assert_eq!(
            param_text(lib.get("torsional_spring").unwrap(), 0),
            "k = 1 N m/rad in [0, 100]"
        );
        assert_eq!(
            param_text(lib.get("negative_stiffness").unwrap(), 0),
            "k = 5 N/m in [0, 5000] (law k = -1 k)"
        );
        assert_eq!(
            param_text(lib.get("capacitor").unwrap(), 0),
            "elastance = 1000 1/F (V/C) in [0, 1e9] (law k)"
        );
    }

    #[test]
    fn json_of_a_component_carries_the_whole_definition() {
        let lib = Library::embedded();
        let v = component_json(lib.get("magnet_repelling").unwrap());
        assert_eq!(v["domain"], "translational");
        assert_eq!(v["law"], "magnet");
        assert_eq!(v["fixed"]["polarity"], -1.0);
        assert_eq!(v["classes"][0], "saddle");
        assert_eq!(v["parameters"][1]["name"], "d");
        assert_eq!(v["default_law"]["law"], "magnet");
        assert_eq!(v["source"], "<embedded>");
    }
}
