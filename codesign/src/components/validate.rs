//! Validation of one `[[component]]` table into a [`Component`]: texts, the law (built-in,
//! expression or table), fixed fields, parameters, and the classes (declared or derived).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use solvers::expr::Expr;

use super::component::LawDef;
use super::spec::{ComponentSpec, Lines, ParamSpec};
use super::{ClassOrigin, Component, ComponentError, ComponentParam, LawKind};
use crate::component_law::VARIABLES;
use crate::fit::Family;

/// What validation of one component needs to know.
pub(super) struct Ctx<'a> {
    /// The library file's name (as given).
    pub file: &'a str,
    /// The folder table files are relative to.
    pub dir: &'a Path,
    /// The component's index in the file.
    pub index: usize,
    /// The component as written.
    pub spec: &'a ComponentSpec,
    /// Where its `force` and `table` values are.
    pub lines: Lines,
}

impl Ctx<'_> {
    fn err(&self, key: &str, message: impl Into<String>) -> ComponentError {
        ComponentError::Invalid {
            file: self.file.to_string(),
            index: Some(self.index),
            component: Some(self.spec.name.clone()),
            key: key.to_string(),
            message: message.into(),
        }
    }

    fn expr_err(&self, column: Option<usize>, message: impl Into<String>) -> ComponentError {
        ComponentError::Expression {
            file: self.file.to_string(),
            line: self.lines.force,
            index: self.index,
            component: self.spec.name.clone(),
            column,
            message: message.into(),
        }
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
pub(super) fn validate(ctx: &Ctx<'_>) -> Result<Component, ComponentError> {
    let c = ctx.spec;
    check_texts(ctx)?;
    check_declared_classes(ctx)?;
    let law_def = law_def(ctx)?;
    let fields = law_fields(c.law, &law_def);
    let mut set = check_fixed(ctx, &fields)?;
    let params = check_params(ctx, &fields, &mut set)?;
    check_required(ctx, &set)?;
    let fixed: Vec<(String, f64)> = fields
        .iter()
        .filter_map(|f| c.fixed.get(f).map(|v| (f.clone(), *v)))
        .collect();
    let mut comp = Component {
        name: c.name.clone(),
        domain: c.domain,
        description: c.description.trim().to_string(),
        law: c.law,
        law_def,
        energy: String::new(),
        energy_derived: false,
        fixed,
        params,
        classes: Vec::new(),
        class_origin: ClassOrigin::Declared,
        source: ctx.file.to_string(),
    };
    resolve_classes(ctx, &mut comp)?;
    Ok(comp)
}

fn check_texts(ctx: &Ctx<'_>) -> Result<(), ComponentError> {
    let c = ctx.spec;
    if !valid_name(&c.name) {
        return Err(ctx.err(
            "name",
            "expected an ASCII letter followed by letters, digits, '_' or '-'",
        ));
    }
    if c.description.trim().is_empty() {
        return Err(ctx.err("description", "must not be empty"));
    }
    if c.energy.as_ref().is_some_and(|e| e.trim().is_empty()) {
        return Err(ctx.err(
            "energy",
            "must not be empty: give the energy form the component adds (section II-C), or omit it to derive it from the law",
        ));
    }
    Ok(())
}

fn check_declared_classes(ctx: &Ctx<'_>) -> Result<(), ComponentError> {
    let Some(classes) = &ctx.spec.classes else {
        return Ok(());
    };
    if classes.is_empty() {
        return Err(ctx.err(
            "classes",
            "must list at least one portrait class (spiral, centre, star, improper, node, saddle), or be omitted to derive them from the law",
        ));
    }
    for (i, f) in classes.iter().enumerate() {
        if classes[..i].contains(f) {
            return Err(ctx.err("classes", format!("lists {f} twice")));
        }
    }
    Ok(())
}

/// The law's definition: checks that `force`, `table` and `extrapolate` go with their laws,
/// parses the expression or loads the table.
fn law_def(ctx: &Ctx<'_>) -> Result<LawDef, ComponentError> {
    let c = ctx.spec;
    let only = |key: &str, law: &str| {
        ctx.err(
            key,
            format!(
                "applies to law = \"{law}\" only (this component's law is {})",
                c.law
            ),
        )
    };
    if c.force.is_some() && c.law != LawKind::Expression {
        return Err(only("force", "expression"));
    }
    if c.table.is_some() && c.law != LawKind::Table {
        return Err(only("table", "table"));
    }
    if c.extrapolate.is_some() && c.law != LawKind::Table {
        return Err(only("extrapolate", "table"));
    }
    match c.law {
        LawKind::Expression => expression(ctx).map(LawDef::Expression),
        LawKind::Table => table(ctx),
        _ => Ok(LawDef::Builtin),
    }
}

/// The declared names an expression may use: fixed keys and parameter fields.
fn declared_names(c: &ComponentSpec) -> Vec<String> {
    let mut names: Vec<String> = c.fixed.keys().cloned().collect();
    names.extend(
        c.parameters
            .iter()
            .map(|p| p.field.clone().unwrap_or_else(|| p.name.clone())),
    );
    names
}

/// Parses `force` and checks that every symbol is `q`, `qd`, a parameter or a fixed constant.
fn expression(ctx: &Ctx<'_>) -> Result<Arc<Expr>, ComponentError> {
    let c = ctx.spec;
    let Some(src) = &c.force else {
        return Err(ctx.err(
            "force",
            "missing: law = \"expression\" needs force = \"...\", a formula in q, qd, the parameters and the fixed constants",
        ));
    };
    let expr = Expr::parse(src).map_err(|e| ctx.expr_err(Some(e.column), e.message))?;
    let declared = declared_names(c);
    for s in expr.symbols() {
        if VARIABLES.contains(&s.name.as_str()) || declared.contains(&s.name) {
            continue;
        }
        let params: Vec<&str> = c.parameters.iter().map(|p| p.name.as_str()).collect();
        let fixed: Vec<&str> = c.fixed.keys().map(String::as_str).collect();
        return Err(ctx.expr_err(
            Some(s.column),
            format!(
                "unknown variable {:?}: not q, qd, a parameter ({}) or a fixed constant ({})",
                s.name,
                if params.is_empty() {
                    "none".to_string()
                } else {
                    params.join(", ")
                },
                if fixed.is_empty() {
                    "none".to_string()
                } else {
                    fixed.join(", ")
                },
            ),
        ));
    }
    Ok(Arc::new(expr))
}

/// Loads the `table` file (relative to the library file's folder).
fn table(ctx: &Ctx<'_>) -> Result<LawDef, ComponentError> {
    let c = ctx.spec;
    let Some(file) = &c.table else {
        return Err(ctx.err(
            "table",
            "missing: law = \"table\" needs table = \"FILE.csv\" (columns q, force and optionally qd), relative to the library file",
        ));
    };
    let path = ctx.dir.join(file);
    let ext = c.extrapolate.unwrap_or_default();
    let table_err = |line: Option<usize>, message: String| ComponentError::Table {
        file: ctx.file.to_string(),
        table: path.display().to_string(),
        line,
        index: ctx.index,
        component: c.name.clone(),
        message,
    };
    let table = super::table_file::load(&path, ext).map_err(|e| table_err(e.line, e.message))?;
    // the law is linearised at the joint's zero (exact path, stability, classes)
    if let Some(why) = table.out_of_range(0.0, 0.0) {
        return Err(table_err(
            None,
            format!(
                "the table must cover q = 0 and qd = 0, where the law is linearised ({why}); extend it or set extrapolate = \"linear\""
            ),
        ));
    }
    Ok(LawDef::Table {
        table: Arc::new(table),
        file: file.clone(),
        path,
    })
}

/// The law's field names.
fn law_fields(law: LawKind, def: &LawDef) -> Vec<String> {
    match def {
        LawDef::Expression(e) => e
            .symbols()
            .iter()
            .map(|s| s.name.clone())
            .filter(|n| !VARIABLES.contains(&n.as_str()))
            .collect(),
        _ => law.fields().iter().map(|f| f.to_string()).collect(),
    }
}

/// Why `name` is not one of the law's fields (after the key, which names it when `named` is
/// false).
fn not_a_field(ctx: &Ctx<'_>, name: &str, fields: &[String], named: bool) -> String {
    let list = fields.join(", ");
    match (&ctx.spec.force, ctx.spec.law) {
        (Some(src), LawKind::Expression) if VARIABLES.contains(&name) => format!(
            "{name} is a variable of the law (position q, velocity qd), not a constant of {src:?}"
        ),
        (Some(src), LawKind::Expression) => format!(
            "{name:?} is declared but not used by the expression {src:?} (its constants: {})",
            if list.is_empty() { "none" } else { &list }
        ),
        _ => format!(
            "{}is not a field of the {} law (fields: {list})",
            if named {
                format!("{name:?} ")
            } else {
                String::new()
            },
            ctx.spec.law
        ),
    }
}

/// The law's fields that are set, each with the key that sets it.
type SetFields = BTreeMap<String, String>;

/// Checks the fixed fields; returns the set fields, each with the key that sets it.
fn check_fixed(ctx: &Ctx<'_>, fields: &[String]) -> Result<SetFields, ComponentError> {
    let c = ctx.spec;
    let mut set = BTreeMap::new();
    for (f, &v) in &c.fixed {
        let key = format!("fixed.{f}");
        if !fields.contains(f) {
            return Err(ctx.err(&key, not_a_field(ctx, f, fields, false)));
        }
        if !v.is_finite() {
            return Err(ctx.err(&key, format!("value {v} is not finite")));
        }
        if let Some((admits, what)) = field_rule(c.law, f)
            && !admits(v)
        {
            return Err(ctx.err(&key, format!("value {v}: {what}")));
        }
        if c.law == LawKind::Magnet && f == "polarity" && v != 1.0 && v != -1.0 {
            return Err(ctx.err(
                &key,
                format!("value {v}: must be 1 (attracting) or -1 (repelling)"),
            ));
        }
        set.insert(f.clone(), key);
    }
    Ok(set)
}

fn check_params(
    ctx: &Ctx<'_>,
    fields: &[String],
    set: &mut BTreeMap<String, String>,
) -> Result<Vec<ComponentParam>, ComponentError> {
    let c = ctx.spec;
    if c.parameters.is_empty() {
        return Err(ctx.err(
            "parameter",
            "a component needs at least one tunable [[component.parameter]] (step 4 tunes its magnitude)",
        ));
    }
    let mut params: Vec<ComponentParam> = Vec::with_capacity(c.parameters.len());
    for p in &c.parameters {
        if !valid_name(&p.name) {
            return Err(ctx.err(
                &format!("parameter {:?}", p.name),
                "name: expected an ASCII letter followed by letters, digits, '_' or '-'",
            ));
        }
        if params.iter().any(|o| o.name == p.name) {
            return Err(ctx.err(&format!("parameter {}", p.name), "duplicate parameter name"));
        }
        let param = check_param(ctx, p, fields, set)?;
        set.insert(param.field.clone(), format!("parameter {}", p.name));
        params.push(param);
    }
    Ok(params)
}

/// One parameter's unit, field, scale, bounds and default.
fn check_param(
    ctx: &Ctx<'_>,
    p: &ParamSpec,
    fields: &[String],
    set: &BTreeMap<String, String>,
) -> Result<ComponentParam, ComponentError> {
    let c = ctx.spec;
    let pkey = |k: &str| format!("parameter {}: {k}", p.name);
    if p.unit.trim().is_empty() {
        return Err(ctx.err(
            &pkey("unit"),
            "must not be empty (write \"1\" for a dimensionless value)",
        ));
    }
    let field = p.field.clone().unwrap_or_else(|| p.name.clone());
    if !fields.contains(&field) {
        let how = if p.field.is_some() {
            "field"
        } else {
            "field (defaults to the parameter's name)"
        };
        let hint = if c.law == LawKind::Expression {
            ""
        } else {
            "; set field = \"...\""
        };
        return Err(ctx.err(
            &pkey(how),
            format!("{}{hint}", not_a_field(ctx, &field, fields, true)),
        ));
    }
    if let Some(other) = set.get(&field) {
        return Err(ctx.err(
            &pkey("field"),
            format!("sets law field {field}, which {other} also sets"),
        ));
    }
    let scale = p.scale.unwrap_or(1.0);
    if !scale.is_finite() || scale == 0.0 {
        return Err(ctx.err(
            &pkey("scale"),
            format!("value {scale}: expected a finite, non-zero number"),
        ));
    }
    let (lo, hi) = check_bounds(ctx, p)?;
    if c.law == LawKind::Magnet && field == "polarity" {
        return Err(ctx.err(
            &pkey("field"),
            "the magnet's polarity is not tunable: fix it to 1 or -1",
        ));
    }
    if let Some((admits, what)) = field_rule(c.law, &field)
        && let Some(bad) = [scale * lo, scale * hi].into_iter().find(|x| !admits(*x))
    {
        return Err(ctx.err(
            &pkey("bounds"),
            format!(
                "[{lo}, {hi}] give law field {field} = {bad} at an end: {what} over the whole range"
            ),
        ));
    }
    Ok(ComponentParam {
        name: p.name.clone(),
        unit: p.unit.clone(),
        default: p.default,
        bounds: (lo, hi),
        field,
        scale,
    })
}

fn check_bounds(ctx: &Ctx<'_>, p: &ParamSpec) -> Result<(f64, f64), ComponentError> {
    let pkey = |k: &str| format!("parameter {}: {k}", p.name);
    if p.bounds.len() != 2 {
        return Err(ctx.err(
            &pkey("bounds"),
            format!("expected [lo, hi], got {} values", p.bounds.len()),
        ));
    }
    let (lo, hi) = (p.bounds[0], p.bounds[1]);
    if !lo.is_finite() || !hi.is_finite() {
        return Err(ctx.err(&pkey("bounds"), format!("[{lo}, {hi}] must be finite")));
    }
    if lo >= hi {
        return Err(ctx.err(
            &pkey("bounds"),
            format!("[{lo}, {hi}] must satisfy lo < hi"),
        ));
    }
    if !p.default.is_finite() || p.default < lo || p.default > hi {
        return Err(ctx.err(
            &pkey("default"),
            format!("{} must lie inside bounds [{lo}, {hi}]", p.default),
        ));
    }
    Ok((lo, hi))
}

/// Fields that must be set: the magnet's polarity and length scale, a table's scale.
fn check_required(ctx: &Ctx<'_>, set: &BTreeMap<String, String>) -> Result<(), ComponentError> {
    match ctx.spec.law {
        LawKind::Magnet if !set.contains_key("polarity") => Err(ctx.err(
            "fixed.polarity",
            "missing: a magnet must fix polarity = 1 (attracting) or -1 (repelling)",
        )),
        LawKind::Magnet if !set.contains_key("d") => Err(ctx.err(
            "fixed.d",
            "missing: the magnet's length scale d (> 0) must be fixed or tunable",
        )),
        _ => Ok(()),
    }
}

/// Declared classes, or classes derived from the law; the energy text, given or derived.
fn resolve_classes(ctx: &Ctx<'_>, comp: &mut Component) -> Result<(), ComponentError> {
    let c = ctx.spec;
    let derived = comp.derive_classes();
    match (&c.classes, &derived) {
        (Some(list), _) => comp.classes = list.clone(),
        (None, Ok(d)) => {
            comp.classes = d.classes.clone();
            comp.class_origin = ClassOrigin::Derived(d.clone());
        }
        (None, Err(why)) => {
            return Err(ctx.err(
                "classes",
                format!(
                    "omitted, and the law at its default parameters gives none to derive: {why}; list them, e.g. classes = [{}]",
                    Family::ALL.map(|f| format!("\"{f}\"")).join(", ")
                ),
            ));
        }
    }
    match (&c.energy, derived) {
        (Some(e), _) => comp.energy = e.trim().to_string(),
        (None, Ok(d)) => {
            comp.energy = format!("{} (derived from the law)", d.form.describe());
            comp.energy_derived = true;
        }
        (None, Err(why)) => {
            return Err(ctx.err(
                "energy",
                format!(
                    "omitted, and the law's energy form cannot be derived: {why}; give energy = \"...\""
                ),
            ));
        }
    }
    Ok(())
}
