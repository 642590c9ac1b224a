//! `[[disturbance]]`, `[trials]` and `[noise]`.

use std::collections::BTreeMap;

use super::error::{ProblemError, Source};
use super::matrix::{count, number};
use super::simulation::state_index;
use super::spec::{DisturbanceSpec, NoiseSpec, PulseSpec, TrialsSpec};
use crate::plant::Plant;
use crate::sim::{Disturbance, NoiseModel, Pulse, StateNoise};

/// Most trials per disturbance.
pub const MAX_TRIALS: i64 = 1_000_000;

/// Name of the undisturbed trial of a problem with a `[task]`.
pub const TASK_TRIAL: &str = "task";

/// The disturbance set with each disturbance's trial count. Without any `[[disturbance]]`,
/// the paper's default: a release from 0.1 at the last DoF's position. With a `[task]`
/// (`task`), the disturbances act on top of the task and the undisturbed task is one more
/// trial, the first (named [`TASK_TRIAL`]); there is then no default disturbance.
pub fn build_disturbances(
    src: &Source<'_>,
    spec: &[DisturbanceSpec],
    trials: &TrialsSpec,
    plant: &Plant,
    task: bool,
) -> Result<Vec<(Disturbance, usize)>, ProblemError> {
    let n = plant.nx();
    let default_trials = match &trials.count {
        Some(c) => count(src, c, "trials.count", 1, MAX_TRIALS)?,
        None => 1,
    };
    let mut out = Vec::new();
    for (di, ds) in spec.iter().enumerate() {
        let base = format!("disturbance[{di}]");
        let mut offset = vec![0.0; n];
        for (name, v) in &ds.initial {
            let key = format!("{base}.initial.{name}");
            let i = state_index(src, plant, name, v.span(), &key)?;
            offset[i] = number(src, v, &key, |_| true, "")?;
        }
        let pulses = ds
            .pulses
            .iter()
            .enumerate()
            .map(|(pi, p)| pulse(src, plant, &format!("{base}.pulse[{pi}]"), p))
            .collect::<Result<Vec<_>, _>>()?;
        let trials = match &ds.trials {
            Some(c) => count(src, c, &format!("{base}.trials"), 1, MAX_TRIALS)?,
            None => default_trials,
        };
        let name = ds.name.clone().unwrap_or_else(|| format!("d{}", di + 1));
        out.push((
            Disturbance {
                name,
                offset,
                pulses,
            },
            trials,
        ));
    }
    if task {
        if let Some((d, _)) = out.iter().find(|(d, _)| d.name == TASK_TRIAL) {
            return Err(src.key(
                "disturbance",
                format!(
                    "a disturbance is named {:?}, the name of the undisturbed task's trial: \
                     rename it",
                    d.name
                ),
            ));
        }
        out.insert(
            0,
            (
                Disturbance {
                    name: TASK_TRIAL.into(),
                    offset: vec![0.0; n],
                    pulses: vec![],
                },
                1,
            ),
        );
    } else if out.is_empty() {
        let mut offset = vec![0.0; n];
        match plant.dofs().last() {
            Some(dof) => offset[dof.position] = 0.1,
            None => offset[0] = 0.1,
        }
        out.push((
            Disturbance {
                name: "initial".into(),
                offset,
                pulses: vec![],
            },
            default_trials,
        ));
    }
    Ok(out)
}

fn pulse(src: &Source<'_>, plant: &Plant, key: &str, p: &PulseSpec) -> Result<Pulse, ProblemError> {
    let dof = plant.dof_index(p.dof.get_ref()).ok_or_else(|| {
        let names: Vec<&str> = plant.dofs().iter().map(|d| d.name.as_str()).collect();
        src.at(
            p.dof.span(),
            format!("{key}.dof"),
            format!(
                "unknown DoF {:?} (DoFs: {})",
                p.dof.get_ref(),
                names.join(", ")
            ),
        )
    })?;
    if !plant.dofs()[dof].accepts_force {
        return Err(src.at(
            p.dof.span(),
            format!("{key}.dof"),
            "a force cannot act at this DoF of a state_space plant: give plant.force_input for it",
        ));
    }
    Ok(Pulse {
        dof,
        magnitude: number(src, &p.magnitude, &format!("{key}.magnitude"), |_| true, "")?,
        start: number(
            src,
            &p.start,
            &format!("{key}.start"),
            |x| x >= 0.0,
            ">= 0 (s)",
        )?,
        duration: number(
            src,
            &p.duration,
            &format!("{key}.duration"),
            |x| x > 0.0,
            "> 0 (s)",
        )?,
    })
}

/// `[noise]`: state name -> `{ std, counts_per_rev | resolution }`.
pub fn build_noise(
    src: &Source<'_>,
    spec: &BTreeMap<String, NoiseSpec>,
    plant: &Plant,
    sampled: bool,
) -> Result<NoiseModel, ProblemError> {
    let mut noise = NoiseModel {
        states: vec![StateNoise::default(); plant.nx()],
    };
    for (name, v) in spec {
        let key = format!("noise.{name}");
        let i = plant.state_index(name).ok_or_else(|| {
            src.key(
                &key,
                format!(
                    "unknown state {name:?} (states: {})",
                    plant.state_names().join(", ")
                ),
            )
        })?;
        noise.states[i] = state_noise(src, &key, v)?;
    }
    if !noise.is_noiseless() && !sampled {
        return Err(src.key(
            "noise",
            "sensor noise needs a sampled controller: set controller.sample_rate (Hz)",
        ));
    }
    if noise.is_noiseless() {
        noise.states.clear();
    }
    Ok(noise)
}

fn state_noise(src: &Source<'_>, key: &str, v: &NoiseSpec) -> Result<StateNoise, ProblemError> {
    let std = match &v.std {
        Some(x) => number(src, x, &format!("{key}.std"), |x| x >= 0.0, ">= 0")?,
        None => 0.0,
    };
    let resolution = match (&v.counts_per_rev, &v.resolution) {
        (Some(_), Some(r)) => {
            return Err(src.at(
                r.span(),
                format!("{key}.resolution"),
                "give counts_per_rev or resolution, not both",
            ));
        }
        (Some(c), None) => {
            2.0 * std::f64::consts::PI
                / count(src, c, &format!("{key}.counts_per_rev"), 1, 1 << 40)? as f64
        }
        (None, Some(r)) => number(src, r, &format!("{key}.resolution"), |x| x >= 0.0, ">= 0")?,
        (None, None) => 0.0,
    };
    Ok(StateNoise { std, resolution })
}
