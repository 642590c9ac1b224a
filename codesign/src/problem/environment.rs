//! `[[environment]]`: the conditions a robot meets (a payload, a heavier pole, another
//! friction), each the problem with some keys set.
//!
//! ```toml,ignore
//! [[environment]]
//! name = "3 kg"
//! set = { "plant.payload" = { link = "tool0", mass = 3.0, com = [0.0, 0.0, 0.05] } }
//! ```
//!
//! `set` takes the dotted key paths of `[batch] vary` ([`super::keypath`]: one home for both);
//! each environment's document is validated as a whole problem, so a key the file format does
//! not know, a value of the wrong type or out of range fails with the environment's key
//! (`environment[1].set."plant.pole_mass"`). The controller is designed once, on the nominal
//! problem (the file without any environment), and runs unchanged in every environment: the
//! robot does not know its payload. See `docs/environments.md`.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use serde::Deserialize;
use toml::{Spanned, Table, Value};

use super::error::{ProblemError, Source};
use super::keypath::{parse_path, set_path};
use super::model::Problem;

/// Most environments one problem may declare (every trial runs in each).
pub const MAX_ENVIRONMENTS: usize = 64;

/// The top-level tables an environment may set: what the robot meets, not what it is asked
/// to do (`[task]`, `[cost]`), how it is controlled (`[controller]`) or studied (`[[study]]`).
pub const SETTABLE: [&str; 4] = ["plant", "disturbance", "noise", "limits"];

/// `[[environment]]` as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSpec {
    /// Unique name, for reports.
    pub name: Spanned<String>,
    /// Dotted key path -> value (empty: the nominal problem itself).
    #[serde(default)]
    pub set: Option<Spanned<BTreeMap<String, Spanned<Value>>>>,
}

/// One validated environment.
#[derive(Debug, Clone)]
pub struct Environment {
    /// Name.
    pub name: String,
    /// The keys it sets, in key order.
    pub set: Vec<(String, Value)>,
    /// The problem with the keys set, validated, running the nominal controller.
    pub problem: Arc<Problem>,
}

/// Builds the environments of `nominal` (validated from `src` without them).
pub fn build_environments(
    src: &Source<'_>,
    specs: &[EnvironmentSpec],
    nominal: &Problem,
    stem: &str,
    dir: Option<&Path>,
) -> Result<Vec<Environment>, ProblemError> {
    if specs.is_empty() {
        return Ok(Vec::new());
    }
    if specs.len() > MAX_ENVIRONMENTS {
        return Err(src.at(
            specs[MAX_ENVIRONMENTS].name.span(),
            "environment",
            format!("{} environments, at most {MAX_ENVIRONMENTS}", specs.len()),
        ));
    }
    check_names(src, specs)?;
    let mut doc: Table = src
        .text
        .parse()
        .map_err(|e: toml::de::Error| src.file(e.message().to_string()))?;
    for k in ["environment", "batch", "explore"] {
        doc.remove(k);
    }
    specs
        .iter()
        .enumerate()
        .map(|(i, e)| build_one(src, &doc, i, e, nominal, stem, dir))
        .collect()
}

/// Names must be non-empty and unique.
fn check_names(src: &Source<'_>, specs: &[EnvironmentSpec]) -> Result<(), ProblemError> {
    for (i, e) in specs.iter().enumerate() {
        let name = e.name.get_ref();
        let at = format!("environment[{i}].name");
        if name.trim().is_empty() {
            return Err(src.at(e.name.span(), at, "expected a non-empty name"));
        }
        if let Some(j) = specs[..i].iter().position(|o| o.name.get_ref() == name) {
            return Err(src.at(
                e.name.span(),
                at,
                format!("{name:?} is already the name of environment[{j}]: names must be unique"),
            ));
        }
    }
    Ok(())
}

/// `environment[i].set."key"`.
fn set_key(i: usize, key: &str) -> String {
    format!("environment[{i}].set.\"{key}\"")
}

fn build_one(
    src: &Source<'_>,
    doc: &Table,
    i: usize,
    spec: &EnvironmentSpec,
    nominal: &Problem,
    stem: &str,
    dir: Option<&Path>,
) -> Result<Environment, ProblemError> {
    let name = spec.name.get_ref().clone();
    let empty = BTreeMap::new();
    let set = spec.set.as_ref().map_or(&empty, |s| s.get_ref());
    let mut d = doc.clone();
    for (key, value) in set {
        let at = set_key(i, key);
        let segs = parse_path(key).map_err(|e| src.at(value.span(), &at, e.to_string()))?;
        if !SETTABLE.contains(&segs[0].key.as_str()) {
            return Err(src.at(
                value.span(),
                &at,
                format!(
                    "an environment sets keys under {} (what the robot meets); {:?} is not one \
                     (the controller is designed once on the nominal problem)",
                    SETTABLE.join(", "),
                    segs[0].key
                ),
            ));
        }
        set_path(&mut d, key, value.get_ref().clone())
            .map_err(|e| src.at(value.span(), &at, e.to_string()))?;
    }
    let text = toml::to_string(&d).map_err(|e| {
        src.at(
            spec.name.span(),
            format!("environment[{i}]"),
            format!("cannot write the environment's document: {e}"),
        )
    })?;
    let label = format!("{} environment[{i}] ({name})", src.name);
    let esrc = Source {
        name: &label,
        text: &text,
    };
    let mut problem = Problem::from_source(&esrc, stem, dir)
        .map_err(|e| located(src, i, spec, set, &name, &e))?;
    check_compatible(src, i, spec, nominal, &problem)?;
    // the robot does not know the environment: the nominal design runs in it
    problem.controller = nominal.controller.clone();
    Ok(Environment {
        name,
        set: set
            .iter()
            .map(|(k, v)| (k.clone(), v.get_ref().clone()))
            .collect(),
        problem: Arc::new(problem),
    })
}

/// An environment's document that fails validation: located at the `set` key it most likely
/// comes from (else at the environment's name), naming the environment and what is wrong.
fn located(
    src: &Source<'_>,
    i: usize,
    spec: &EnvironmentSpec,
    set: &BTreeMap<String, Spanned<Value>>,
    name: &str,
    e: &ProblemError,
) -> ProblemError {
    let inner = match &e.key {
        Some(k) => format!("{k}: {}", e.message),
        None => e.message.clone(),
    };
    let ekey = e.key.clone().unwrap_or_default();
    let hit = set.iter().find(|(k, _)| {
        !ekey.is_empty() && (k.starts_with(ekey.as_str()) || ekey.starts_with(k.as_str()))
    });
    let msg = format!("environment {name:?} is not a valid problem: {inner}");
    match hit.or_else(|| (set.len() == 1).then(|| set.iter().next()).flatten()) {
        Some((k, v)) => src.at(v.span(), set_key(i, k), msg),
        None => src.at(spec.name.span(), format!("environment[{i}]"), msg),
    }
}

/// An environment changes conditions, not the problem's shape: the same states, inputs and
/// trials as the nominal problem.
fn check_compatible(
    src: &Source<'_>,
    i: usize,
    spec: &EnvironmentSpec,
    nominal: &Problem,
    env: &Problem,
) -> Result<(), ProblemError> {
    let at = || format!("environment[{i}]");
    if env.plant.state_names() != nominal.plant.state_names()
        || env.plant.nu() != nominal.plant.nu()
    {
        return Err(src.at(
            spec.name.span(),
            at(),
            format!(
                "changes the plant's states or inputs ({:?} with {} input(s), nominal {:?} with \
                 {}): an environment must keep them",
                env.plant.state_names(),
                env.plant.nu(),
                nominal.plant.state_names(),
                nominal.plant.nu()
            ),
        ));
    }
    let trials = |p: &Problem| p.disturbances.iter().map(|d| d.1).collect::<Vec<_>>();
    if trials(env) != trials(nominal) {
        return Err(src.at(
            spec.name.span(),
            at(),
            format!(
                "changes the disturbances or their trial counts ({:?}, nominal {:?}): every trial \
                 runs in every environment",
                trials(env),
                trials(nominal)
            ),
        ));
    }
    Ok(())
}
