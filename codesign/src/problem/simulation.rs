//! `[simulation]` and `[limits]`.

use std::collections::BTreeMap;

use toml::Spanned;

use super::error::{ProblemError, Source};
use super::matrix::{count, number};
use super::spec::{MatrixSpec, SimulationSpec};
use crate::plant::Plant;
use crate::sim::{LimitKind, SimSettings, StateLimit};

/// `[simulation]` -> validated settings (the limits are [`SimSettings::validate`]'s).
pub fn build_sim(src: &Source<'_>, s: &SimulationSpec) -> Result<SimSettings, ProblemError> {
    let d = SimSettings::default();
    let pos = |v: &Option<Spanned<f64>>, key: &str, def: f64| match v {
        Some(x) => number(src, x, key, |x| x > 0.0, "> 0"),
        None => Ok(def),
    };
    let sim = SimSettings {
        horizon: pos(&s.horizon, "simulation.horizon", d.horizon)?,
        dt: pos(&s.dt, "simulation.dt", d.dt)?,
        method: s.method.unwrap_or(d.method),
        rtol: match &s.rtol {
            Some(x) => number(
                src,
                x,
                "simulation.rtol",
                |x| x > 0.0 && x < 1.0,
                "in (0, 1)",
            )?,
            None => d.rtol,
        },
        atol: pos(&s.atol, "simulation.atol", d.atol)?,
        substeps: match &s.substeps {
            Some(x) => count(
                src,
                x,
                "simulation.substeps",
                1,
                SimSettings::MAX_SUBSTEPS as i64,
            )?,
            None => d.substeps,
        },
        max_steps: d.max_steps,
        divergence: pos(&s.divergence, "simulation.divergence", d.divergence)?,
    };
    if sim.horizon < sim.dt {
        let msg = format!("is shorter than simulation.dt = {}", sim.dt);
        return Err(match &s.horizon {
            Some(h) => src.at(h.span(), "simulation.horizon", msg),
            None => src.key("simulation.horizon", msg),
        });
    }
    if sim.n_samples() > SimSettings::MAX_SAMPLES {
        return Err(src.key(
            "simulation.dt",
            format!(
                "horizon / dt gives over {:e} samples: expected a coarser dt",
                SimSettings::MAX_SAMPLES as f64
            ),
        ));
    }
    Ok(sim)
}

/// `[limits]`: state name -> `L` (meaning `[-L, L]`) or `[lo, hi]`.
pub fn build_limits(
    src: &Source<'_>,
    spec: &BTreeMap<String, Spanned<MatrixSpec>>,
    plant: &Plant,
    x_eq: &[f64],
) -> Result<Vec<StateLimit>, ProblemError> {
    let mut limits = Vec::new();
    for (name, v) in spec {
        let key = format!("limits.{name}");
        let i = state_index(src, plant, name, v.span(), &key)?;
        let (lo, hi) = match v.get_ref() {
            MatrixSpec::Scalar(l) if *l > 0.0 && l.is_finite() => (-l, *l),
            MatrixSpec::Flat(b)
                if b.len() == 2 && b[0] < b[1] && b.iter().all(|x| x.is_finite()) =>
            {
                (b[0], b[1])
            }
            _ => {
                return Err(src.at(
                    v.span(),
                    &key,
                    "expected L > 0 (meaning [-L, L]) or [lo, hi] with lo < hi",
                ));
            }
        };
        if !(x_eq[i] > lo && x_eq[i] < hi) {
            return Err(src.at(v.span(), &key, "the equilibrium lies outside this limit"));
        }
        let kind = match plant.dofs().iter().find(|d| d.position == i) {
            Some(d) if d.angular => LimitKind::Angle,
            Some(_) => LimitKind::Rail,
            None => LimitKind::State,
        };
        limits.push(StateLimit {
            state: i,
            name: name.clone(),
            lo,
            hi,
            kind,
        });
    }
    Ok(limits)
}

/// The index of a named state, or a located error listing the states.
pub(crate) fn state_index(
    src: &Source<'_>,
    plant: &Plant,
    name: &str,
    span: std::ops::Range<usize>,
    key: &str,
) -> Result<usize, ProblemError> {
    plant.state_index(name).ok_or_else(|| {
        src.at(
            span,
            key,
            format!(
                "unknown state {name:?} (states: {})",
                plant.state_names().join(", ")
            ),
        )
    })
}
