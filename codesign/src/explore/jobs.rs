//! A pair of an exploration as a `[[study]]` table, for `codesign batch` (one job per pair): its
//! DoF, component, held values and every tuned parameter with its grid and bounds, and the
//! exploration's own `search`, `objective` and `constraints` tables as written. Validated back
//! through the loader, the table gives the pair's [`StudyDef`], so the job's result is the
//! pair's.

use toml::{Table, Value};

use crate::problem::{AdaptationDef, StudyDef};

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
}

/// The `[[study]]` table of a pair's study; `explore` is the `[explore]` table as written.
pub fn study_table(def: &StudyDef, explore: &Table) -> Table {
    let mut t = Table::new();
    t.insert("dof".into(), Value::String(def.dof_name.clone()));
    t.insert(
        "component".into(),
        Value::String(def.adaptation.name().to_string()),
    );
    if let AdaptationDef::Component { fixed, .. } = &def.adaptation
        && !fixed.is_empty()
    {
        let f: Table = fixed
            .iter()
            .map(|(n, v)| (n.clone(), Value::Float(*v)))
            .collect();
        t.insert("fixed".into(), Value::Table(f));
    }
    let params = def
        .params
        .iter()
        .map(|p| {
            let mut pt = Table::new();
            pt.insert("name".into(), Value::String(p.name.clone()));
            pt.insert("grid".into(), floats(&p.grid));
            pt.insert("bounds".into(), floats(&[p.bounds.0, p.bounds.1]));
            Value::Table(pt)
        })
        .collect();
    t.insert("parameters".into(), Value::Array(params));
    for key in ["search", "objective", "constraints"] {
        if let Some(v) = explore.get(key) {
            t.insert(key.into(), v.clone());
        }
    }
    t
}
