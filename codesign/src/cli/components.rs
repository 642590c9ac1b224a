//! `codesign components [--library FILE] [--class CLASS [--angular]] [--json]`: the component
//! library (step 3), or the components ranked for a portrait class.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::{CliError, CliResult};
use crate::components::{ClassOrigin, Component, Library};
use crate::fit::Family;

/// Arguments of `codesign components`.
#[derive(Debug, clap::Args)]
pub struct ComponentsArgs {
    /// Extra component library (TOML): its components are added to the embedded library or
    /// replace ones of the same name.
    #[arg(long, value_name = "FILE")]
    pub library: Option<PathBuf>,
    /// Rank the components that can render this portrait class (spiral, centre, star, improper,
    /// node, saddle).
    #[arg(long, value_name = "CLASS", value_parser = parse_class)]
    pub class: Option<Family>,
    /// With --class: the DoF is angular (rank rotational components first; translational
    /// otherwise).
    #[arg(long, requires = "class")]
    pub angular: bool,
    /// Print JSON: {"components": [...]} or, with --class, {"class", "angular", "suggestions"}.
    #[arg(long)]
    pub json: bool,
}

/// Parses a class name (`spiral`, ...), listing the valid ones otherwise.
pub fn parse_class(s: &str) -> Result<Family, crate::fit::family::UnknownFamily> {
    s.parse()
}

/// A number in short form: plain for ordinary magnitudes, scientific for very large or small.
fn num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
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

/// Prints the library's warnings on stderr.
fn warn(lib: &Library) {
    for w in lib.warnings() {
        eprintln!("warning: {w}");
    }
}

/// Writes the output in one piece; a closed pipe (`codesign components | head`) is not an error.
fn emit(text: &str) -> CliResult {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

fn emit_json(v: &Value) -> CliResult {
    let mut s = serde_json::to_string_pretty(v).map_err(|e| CliError::Internal(e.into()))?;
    s.push('\n');
    emit(&s)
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

/// The embedded library extended by a user library file, with a description of where its
/// components came from ("embedded library + FILE (2 added, 1 replaced)").
pub fn load_library(path: Option<&Path>) -> Result<(Library, String), CliError> {
    let mut lib = Library::embedded();
    let mut origin = "embedded library".to_string();
    if let Some(path) = path {
        let user = Library::load(path).map_err(|e| CliError::input(e.to_string()))?;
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

/// The `--json` document of the whole library: `{"components": [...], "warnings": [...]}`.
pub fn library_json(lib: &Library) -> Value {
    let comps: Vec<Value> = lib.components().iter().map(component_json).collect();
    json!({ "components": comps, "warnings": lib.warnings() })
}

/// The `--class C --json` document: `{"class", "angular", "suggestions"}`.
pub fn ranking_json(lib: &Library, class: Family, angular: bool) -> Value {
    json!({
        "class": class,
        "angular": angular,
        "suggestions": lib.rank(class, angular),
    })
}

/// Runs `codesign components`.
pub fn run(args: &ComponentsArgs) -> CliResult {
    let (lib, origin) = load_library(args.library.as_deref())?;

    warn(&lib);
    if let Some(class) = args.class {
        if args.json {
            return emit_json(&ranking_json(&lib, class, args.angular));
        }
        let suggestions = lib.rank(class, args.angular);
        let dof = if args.angular {
            "an angular"
        } else {
            "a translational"
        };
        if suggestions.is_empty() {
            return emit(&format!(
                "no component in the {origin} renders the {class} class\n"
            ));
        }
        let mut out =
            format!("Components for the {class} class at {dof} DoF, best first ({origin}):\n");
        let rows: Vec<Vec<Vec<String>>> = suggestions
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
        return emit(&out);
    }

    if args.json {
        return emit_json(&library_json(&lib));
    }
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
    out.push_str(&derivations_text(&lib));
    let _ = writeln!(
        out,
        "\n{} components ({origin}); classes are listed primary first.",
        lib.len()
    );
    emit(&out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_names_parse_and_unknown_ones_list_the_valid_names() {
        assert_eq!(parse_class("spiral"), Ok(Family::Spiral));
        assert_eq!(parse_class(" Saddle"), Ok(Family::Saddle));
        let e = parse_class("center").unwrap_err().to_string();
        assert!(
            e.contains("center") && e.contains("centre") && e.contains("improper"),
            "{e}"
        );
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
