//! `[task]` -> [`Task`]: references for joints (URDF, cart-pole) or states (linear plants),
//! validated with located errors naming `task.reference.<joint>...`: unknown joints, waypoint
//! times that do not increase, unknown names in expressions, references that leave a state's
//! limits or are not finite somewhere on the task, a duration longer than the horizon.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use super::error::{ProblemError, Source};
use super::matrix::number;
use crate::data::ColumnRef;
use crate::plant::Plant;
use crate::sim::{SimSettings, StateLimit};
use crate::task::recording::{RecordColumns, load as load_record};
use crate::task::{
    ExpressionProfile, MinimumJerk, Profile, Reference, SplineProfile, Target, Task, TaskError,
    Waypoints,
};

/// `[task]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Length of the task (s); default `simulation.horizon`.
    pub duration: Option<Spanned<f64>>,
    /// Waypoint lists and recordings repeat (the last time is the period).
    pub periodic: Option<bool>,
    /// Joint (or state) -> expression in `t` or `{ waypoints, profile }`; or the recording form
    /// `{ file, time, columns, topic }`.
    pub reference: Option<Spanned<BTreeMap<String, Spanned<toml::Value>>>>,
}

/// What a joint's reference may be.
const EXPECTED_REFERENCE: &str = "expected an expression in t (a string) or { waypoints = [[t, q], ...], profile = \"minimum_jerk\" | \"spline\" }";

/// What the reference table holds.
const EXPECTED_TABLE: &str = "names no joint: expected joint = expression, { waypoints, profile } or the recording form { file, columns }";

/// Where the joints of the recording form go.
const RECORD_JOINTS: &str = "with file = ..., the joints are listed in columns = { joint = \"column\" } (keys: file, time, columns, topic)";

/// The keys of the recording form of `task.reference`.
const RECORD_KEYS: [&str; 4] = ["file", "time", "columns", "topic"];

/// Most referenced joints or states (every DoF of the largest supported plant).
const MAX_REFERENCES: usize = 256;

/// What the checks need besides the spec.
pub struct TaskContext<'a> {
    /// The plant.
    pub plant: &'a Plant,
    /// Its operating point.
    pub x_eq: &'a [f64],
    /// Simulation settings (the horizon; `dt` is the checks' sampling step).
    pub sim: &'a SimSettings,
    /// The feasibility limits (the file's `[limits]` and a URDF robot's position limits).
    pub limits: &'a [StateLimit],
    /// Names of the states `[limits]` bounds (the others come from the URDF).
    pub file_limits: Vec<String>,
    /// Where relative paths resolve.
    pub dir: Option<&'a Path>,
}

/// Builds and checks the task.
pub fn build_task(
    src: &Source<'_>,
    spec: &TaskSpec,
    cx: &TaskContext<'_>,
) -> Result<Task, ProblemError> {
    let horizon = cx.sim.horizon;
    let duration = match &spec.duration {
        Some(d) => {
            let v = number(src, d, "task.duration", |x| x > 0.0, "> 0 (s)")?;
            if v > horizon * (1.0 + 1e-12) {
                return Err(src.at(
                    d.span(),
                    "task.duration",
                    format!(
                        "{v} s is longer than simulation.horizon = {horizon} s: lengthen the \
                         horizon or shorten the task"
                    ),
                ));
            }
            v
        }
        None => horizon,
    };
    let periodic = spec.periodic.unwrap_or(false);
    let table = spec.reference.as_ref().ok_or_else(|| {
        src.key(
            "task.reference",
            "missing: a task needs a reference, e.g. reference = { joint = \"0.3*sin(2*pi*t)\" }",
        )
    })?;
    if table.get_ref().is_empty() {
        return Err(src.at(table.span(), "task.reference", EXPECTED_TABLE));
    }
    let references = if table.get_ref().contains_key("file") {
        recorded(src, table, cx, periodic, duration)?
    } else {
        let mut out = Vec::new();
        for (name, value) in table.get_ref() {
            let target = target(src, cx.plant, name, value.span(), "task.reference")?;
            let profile = profile(src, name, value, periodic, duration)?;
            out.push((
                value.span(),
                Reference {
                    name: name.clone(),
                    target,
                    profile,
                },
            ));
        }
        out
    };
    if references.len() > MAX_REFERENCES {
        return Err(src.at(
            table.span(),
            "task.reference",
            format!(
                "names {} joints: at most {MAX_REFERENCES}",
                references.len()
            ),
        ));
    }
    for (span, r) in &references {
        check_samples(src, span.clone(), r, cx, duration)?;
    }
    let spans: Vec<_> = references.iter().map(|(s, _)| s.clone()).collect();
    let refs = references.into_iter().map(|(_, r)| r).collect();
    Task::new(duration, periodic, cx.x_eq.to_vec(), refs).map_err(|e| match &e {
        TaskError::SetTwice { name, .. } => {
            let i = table.get_ref().keys().position(|k| k == name).unwrap_or(0);
            let span = spans.get(i).cloned().unwrap_or(table.span());
            src.at(span, format!("task.reference.{name}"), e.to_string())
        }
        _ => src.at(table.span(), "task.reference", e.to_string()),
    })
}

/// The joint (a DoF of any plant) or state (of a linear plant) a name refers to.
fn target(
    src: &Source<'_>,
    plant: &Plant,
    name: &str,
    span: std::ops::Range<usize>,
    base: &str,
) -> Result<Target, ProblemError> {
    if let Some(d) = plant.dof_index(name) {
        let d = &plant.dofs()[d];
        return Ok(Target::Dof {
            position: d.position,
            velocity: d.velocity,
        });
    }
    let dofs: Vec<&str> = plant.dofs().iter().map(|d| d.name.as_str()).collect();
    if plant.is_linear() {
        if let Some(i) = plant.state_index(name) {
            return Ok(Target::State(i));
        }
        return Err(src.at(
            span,
            format!("{base}.{name}"),
            format!(
                "unknown joint or state {name:?} (DoFs: {}; states: {})",
                dofs.join(", "),
                plant.state_names().join(", ")
            ),
        ));
    }
    Err(src.at(
        span,
        format!("{base}.{name}"),
        format!("unknown joint {name:?} (joints: {})", dofs.join(", ")),
    ))
}

/// One joint's profile: an expression, or `{ waypoints, profile }`.
fn profile(
    src: &Source<'_>,
    name: &str,
    value: &Spanned<toml::Value>,
    periodic: bool,
    duration: f64,
) -> Result<Profile, ProblemError> {
    let key = format!("task.reference.{name}");
    let at = |k: String, e: TaskError| src.at(value.span(), k, e.to_string());
    match value.get_ref() {
        toml::Value::String(s) => ExpressionProfile::new(s)
            .map(Profile::Expression)
            .map_err(|e| at(key, e)),
        toml::Value::Table(t) => {
            if let Some(k) = t
                .keys()
                .find(|k| !["waypoints", "profile"].contains(&k.as_str()))
            {
                return Err(src.at(
                    value.span(),
                    format!("{key}.{k}"),
                    "is not a key of a waypoint reference (keys: waypoints, profile)",
                ));
            }
            let points = waypoints(src, &key, value.span(), t.get("waypoints"))?;
            let w = Waypoints::new(points).map_err(|e| match &e {
                TaskError::NonFiniteWaypoint { index }
                | TaskError::NegativeTime { index, .. }
                | TaskError::TimesNotIncreasing { index, .. } => {
                    at(format!("{key}.waypoints[{index}]"), e)
                }
                _ => at(format!("{key}.waypoints"), e),
            })?;
            let kind = match t.get("profile") {
                None => "minimum_jerk",
                Some(toml::Value::String(s)) => s.as_str(),
                Some(_) => "",
            };
            let wkey = format!("{key}.waypoints");
            match kind {
                "minimum_jerk" => MinimumJerk::new(w, periodic)
                    .map(Profile::MinimumJerk)
                    .map_err(|e| at(wkey, e)),
                "spline" => SplineProfile::new(w, periodic, duration)
                    .map(Profile::Spline)
                    .map_err(|e| at(wkey, e)),
                _ => Err(src.at(
                    value.span(),
                    format!("{key}.profile"),
                    "expected \"minimum_jerk\" or \"spline\"",
                )),
            }
        }
        _ => Err(src.at(value.span(), key, EXPECTED_REFERENCE)),
    }
}

/// `waypoints = [[t, q], ...]` as numbers.
fn waypoints(
    src: &Source<'_>,
    key: &str,
    span: std::ops::Range<usize>,
    v: Option<&toml::Value>,
) -> Result<Vec<(f64, f64)>, ProblemError> {
    let bad = |k: String| {
        src.at(
            span.clone(),
            k,
            "expected a list of [t, q] pairs of numbers, e.g. [[0.0, 0.0], [1.0, 0.5]]",
        )
    };
    let num = |v: &toml::Value| match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let Some(toml::Value::Array(list)) = v else {
        return Err(match v {
            None => src.at(
                span.clone(),
                format!("{key}.waypoints"),
                "missing: a waypoint reference needs waypoints = [[t, q], ...]",
            ),
            Some(_) => bad(format!("{key}.waypoints")),
        });
    };
    list.iter()
        .enumerate()
        .map(|(i, p)| match p {
            toml::Value::Array(pair) if pair.len() == 2 => match (num(&pair[0]), num(&pair[1])) {
                (Some(t), Some(q)) => Ok((t, q)),
                _ => Err(bad(format!("{key}.waypoints[{i}]"))),
            },
            _ => Err(bad(format!("{key}.waypoints[{i}]"))),
        })
        .collect()
}

/// The recording form `{ file, time, columns, topic }`.
fn recorded(
    src: &Source<'_>,
    table: &Spanned<BTreeMap<String, Spanned<toml::Value>>>,
    cx: &TaskContext<'_>,
    periodic: bool,
    duration: f64,
) -> Result<Vec<(std::ops::Range<usize>, Reference)>, ProblemError> {
    let t = table.get_ref();
    if let Some((k, v)) = t.iter().find(|(k, _)| !RECORD_KEYS.contains(&k.as_str())) {
        return Err(src.at(v.span(), format!("task.reference.{k}"), RECORD_JOINTS));
    }
    let string = |k: &str| -> Result<Option<(String, std::ops::Range<usize>)>, ProblemError> {
        match t.get(k) {
            None => Ok(None),
            Some(v) => match v.get_ref() {
                toml::Value::String(s) => Ok(Some((s.clone(), v.span()))),
                toml::Value::Integer(i) if k != "file" && k != "topic" => {
                    Ok(Some((i.to_string(), v.span())))
                }
                _ => Err(src.at(v.span(), format!("task.reference.{k}"), "expected a string")),
            },
        }
    };
    let (file, file_span) = string("file")?.expect("the recording form has a file");
    let time = string("time")?.map(|(s, _)| column_ref(&s));
    let topic = string("topic")?.map(|(s, _)| s);
    let cols = t.get("columns").ok_or_else(|| {
        src.at(
            table.span(),
            "task.reference.columns",
            "missing: name the joints' columns, e.g. columns = { joint = \"q2\" }",
        )
    })?;
    let toml::Value::Table(cols_t) = cols.get_ref() else {
        return Err(src.at(
            cols.span(),
            "task.reference.columns",
            "expected a table: joint -> column name (or 1-based index)",
        ));
    };
    if cols_t.is_empty() {
        return Err(src.at(cols.span(), "task.reference.columns", "names no joint"));
    }
    let mut targets = Vec::new();
    let mut columns = Vec::new();
    for (name, c) in cols_t {
        let key = format!("task.reference.columns.{name}");
        let col = match c {
            toml::Value::String(s) => column_ref(s),
            toml::Value::Integer(i) if *i >= 1 => ColumnRef::Index(*i as usize),
            _ => {
                return Err(src.at(
                    cols.span(),
                    key,
                    "expected a column name or a 1-based index",
                ));
            }
        };
        let target = target(src, cx.plant, name, cols.span(), "task.reference.columns")?;
        columns.push((col, angular(cx.plant, target)));
        targets.push((name.clone(), target));
    }
    let path = match cx.dir {
        Some(d) => d.join(&file),
        None => Path::new(&file).to_path_buf(),
    };
    let what = RecordColumns {
        time,
        topic,
        columns,
    };
    let profiles = load_record(&path, &what, periodic, duration).map_err(|(i, e)| {
        let (span, key) = match i {
            Some(i) => (
                cols.span(),
                format!("task.reference.columns.{}", targets[i].0),
            ),
            None => (file_span.clone(), "task.reference.file".to_string()),
        };
        src.at(span, key, format!("{}: {e}", path.display()))
    })?;
    Ok(targets
        .into_iter()
        .zip(profiles)
        .map(|((name, target), p)| {
            (
                cols.span(),
                Reference {
                    name,
                    target,
                    profile: Profile::Spline(p),
                },
            )
        })
        .collect())
}

fn column_ref(s: &str) -> ColumnRef {
    s.parse::<ColumnRef>().unwrap_or_else(|e| match e {})
}

/// Whether a target's position is an angle (a recorded column in degrees is then converted).
fn angular(plant: &Plant, target: Target) -> bool {
    let pos = match target {
        Target::Dof { position, .. } => position,
        Target::State(i) => i,
    };
    plant.dofs().iter().any(|d| d.position == pos && d.angular)
}

/// The reference sampled over the task (every `simulation.dt` and at its knots): finite, and
/// inside the limits of every state it sets.
fn check_samples(
    src: &Source<'_>,
    span: std::ops::Range<usize>,
    r: &Reference,
    cx: &TaskContext<'_>,
    duration: f64,
) -> Result<(), ProblemError> {
    let key = format!("task.reference.{}", r.name);
    let steps = (duration / cx.sim.dt).ceil().min(1e7) as usize;
    let times = (0..=steps)
        .map(|k| (k as f64 * cx.sim.dt).min(duration))
        .chain(r.profile.knots().iter().copied().filter(|&t| t <= duration));
    let states: Vec<(usize, usize)> = match r.target {
        // (state, which of [q, qd, qdd] it holds)
        Target::Dof { position, velocity } => vec![(position, 0), (velocity, 1)],
        Target::State(i) => vec![(i, 0)],
    };
    for t in times {
        let v = r.profile.eval(t);
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            let what = ["value", "velocity", "acceleration"][k];
            return Err(src.at(span, key, TaskError::NotFinite { what, t }.to_string()));
        }
        for &(s, k) in &states {
            let Some(l) = cx.limits.iter().find(|l| l.state == s) else {
                continue;
            };
            if !(v[k] > l.lo && v[k] < l.hi) {
                let origin = if cx.file_limits.contains(&l.name) {
                    format!("limits.{}", l.name)
                } else {
                    "the URDF's <limit lower upper>".to_string()
                };
                let what = if k == 0 { "" } else { "'s velocity" };
                return Err(src.at(
                    span,
                    key,
                    format!(
                        "the reference{what} reaches {:.6} at t = {t} s, outside the limits ({}, {}) \
                         of state {:?} ({origin})",
                        v[k], l.lo, l.hi, l.name
                    ),
                ));
            }
        }
    }
    Ok(())
}
