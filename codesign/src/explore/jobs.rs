//! A pair (or a combination) of an exploration as a `[[study]]` table, for `codesign batch`
//! (one job each): its DoF, component, held values and every tuned parameter with its grid and
//! bounds (a combination: one `components` entry per part), and the exploration's own
//! `search`, `objective` and `constraints` tables as written. Validated back through the
//! loader, the table gives the pair's (the combination's) [`StudyDef`], so the job's result is
//! its study's.

use toml::{Table, Value};

use crate::problem::{AdaptationDef, ParamDef, StudyDef};

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
}

/// A parameter as a `parameters` entry: `name`, `grid`, `bounds`.
fn param_table(name: &str, p: &ParamDef) -> Value {
    let mut pt = Table::new();
    pt.insert("name".into(), Value::String(name.to_string()));
    pt.insert("grid".into(), floats(&p.grid));
    pt.insert("bounds".into(), floats(&[p.bounds.0, p.bounds.1]));
    Value::Table(pt)
}

/// The `fixed` table of held values, if any.
fn fixed_table(t: &mut Table, fixed: &[(String, f64)]) {
    if !fixed.is_empty() {
        let f: Table = fixed
            .iter()
            .map(|(n, v)| (n.clone(), Value::Float(*v)))
            .collect();
        t.insert("fixed".into(), Value::Table(f));
    }
}

/// The `[[study]]` table of a pair's study, or of a combination's (`components = [...]`, each
/// entry its DoF, component, held values and its own parameters); `explore` is the
/// `[explore]` table as written.
pub fn study_table(def: &StudyDef, explore: &Table) -> Table {
    let mut t = Table::new();
    if let AdaptationDef::Components { parts, .. } = &def.adaptation {
        let entries = parts
            .iter()
            .map(|part| {
                let mut e = Table::new();
                e.insert("dof".into(), Value::String(part.dof_name.clone()));
                e.insert(
                    "component".into(),
                    Value::String(part.component.name().to_string()),
                );
                fixed_table(&mut e, &part.fixed);
                let own = &def.params[part.offset..part.offset + part.names.len()];
                let params = part
                    .names
                    .iter()
                    .zip(own)
                    .map(|(n, p)| param_table(n, p))
                    .collect();
                e.insert("parameters".into(), Value::Array(params));
                Value::Table(e)
            })
            .collect();
        t.insert("components".into(), Value::Array(entries));
    } else {
        t.insert("dof".into(), Value::String(def.dof_name.clone()));
        t.insert(
            "component".into(),
            Value::String(def.adaptation.name().to_string()),
        );
        if let AdaptationDef::Component { fixed, .. } = &def.adaptation {
            fixed_table(&mut t, fixed);
        }
        let params = def.params.iter().map(|p| param_table(&p.name, p)).collect();
        t.insert("parameters".into(), Value::Array(params));
    }
    for key in ["search", "objective", "constraints"] {
        if let Some(v) = explore.get(key) {
            t.insert(key.into(), v.clone());
        }
    }
    t
}
