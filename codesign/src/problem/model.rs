//! The validated working model of a problem file.

use std::path::Path;

use nalgebra::DMatrix;

use super::build_plant::{build_controller, build_plant};
use super::error::{ProblemError, Source};
use super::matrix::{Flat, count, matrix, number};
use super::spec::{MatrixSpec, ProblemSpec};
use crate::control::Controller;
use crate::cost::{Cost, SettleRule};
use crate::plant::Plant;
use crate::sim::{Disturbance, LimitKind, NoiseModel, Pulse, SimSettings, StateLimit, StateNoise};

/// How a study changes the system.
#[derive(Debug, Clone)]
pub enum AdaptationDef {
    /// `A + p M` (the paper's eq 2).
    Matrix(DMatrix<f64>),
    /// A component from the library, by name, with parameters held fixed.
    Component {
        /// Library name.
        name: String,
        /// Fixed parameter values.
        fixed: Vec<(String, f64)>,
    },
}

/// A tuned parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDef {
    /// Name.
    pub name: String,
    /// Sweep grid.
    pub grid: Vec<f64>,
    /// Bounds of the continuous search.
    pub bounds: (f64, f64),
}

/// Search settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchDef {
    /// Run the continuous constrained search after the grid.
    pub continuous: bool,
    /// Tolerance on the parameter.
    pub tol: f64,
    /// Evaluation budget.
    pub max_evals: usize,
}

/// One study: one adapted DoF.
#[derive(Debug, Clone)]
pub struct StudyDef {
    /// DoF index.
    pub dof: usize,
    /// DoF name.
    pub dof_name: String,
    /// The adaptation.
    pub adaptation: AdaptationDef,
    /// Tuned parameters (one, or several for a joint search).
    pub params: Vec<ParamDef>,
    /// Search settings.
    pub search: SearchDef,
    /// Co-design mode: re-design the LQR at each candidate too.
    pub codesign: bool,
}

/// A validated problem.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Name.
    pub name: String,
    /// Description.
    pub description: Option<String>,
    /// Seed.
    pub seed: u64,
    /// Plant.
    pub plant: Plant,
    /// Equilibrium.
    pub x_eq: Vec<f64>,
    /// Controller (designed once, held fixed).
    pub controller: Controller,
    /// Simulation settings.
    pub sim: SimSettings,
    /// Feasibility limits.
    pub limits: Vec<StateLimit>,
    /// Disturbances with their trial counts.
    pub disturbances: Vec<(Disturbance, usize)>,
    /// Sensor noise.
    pub noise: NoiseModel,
    /// Cost.
    pub cost: Cost,
    /// Raw `[fit]` table (validated by the fit stage's settings type).
    pub fit: Option<toml::Value>,
    /// Studies.
    pub studies: Vec<StudyDef>,
    /// Write SVG figures.
    pub figures: bool,
    /// Write per-trial CSV.
    pub per_trial_csv: bool,
    /// Extra component library path (resolved against the file's folder).
    pub components: Option<std::path::PathBuf>,
    /// The `[batch]` table, if any.
    pub batch: Option<super::spec::BatchSpec>,
}

fn state_idx(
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

impl Problem {
    /// Validates a parsed file and builds the model. `stem` names the problem when the file
    /// does not; `dir` resolves relative paths.
    pub fn from_source(
        src: &Source<'_>,
        stem: &str,
        dir: Option<&Path>,
    ) -> Result<Problem, ProblemError> {
        let spec = super::parse(src)?;
        Self::from_spec(src, spec, stem, dir)
    }

    /// Builds the model from parsed structs.
    pub fn from_spec(
        src: &Source<'_>,
        spec: ProblemSpec,
        stem: &str,
        dir: Option<&Path>,
    ) -> Result<Problem, ProblemError> {
        let (plant, x_eq) = build_plant(src, &spec.plant)?;
        let controller = build_controller(src, &spec.controller, &plant, &x_eq)?;
        let n = plant.nx();
        let seed = match &spec.seed {
            Some(s) if *s.get_ref() < 0 => {
                return Err(src.at(s.span(), "seed", "expected an integer >= 0"));
            }
            Some(s) => *s.get_ref() as u64,
            None => 1,
        };
        // simulation
        let d = SimSettings::default();
        let s = &spec.simulation;
        let pos =
            |v: &Option<toml::Spanned<f64>>, key: &str, def: f64| -> Result<f64, ProblemError> {
                match v {
                    Some(x) => number(src, x, key, |x| x > 0.0, "> 0"),
                    None => Ok(def),
                }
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
                Some(x) => count(src, x, "simulation.substeps", 1, 1000)?,
                None => d.substeps,
            },
            max_steps: d.max_steps,
            divergence: pos(&s.divergence, "simulation.divergence", d.divergence)?,
        };
        if let (Some(h), Some(dt)) = (&s.horizon, &s.dt)
            && sim.horizon < sim.dt
        {
            return Err(src.at(
                h.span(),
                "simulation.horizon",
                format!("is shorter than simulation.dt = {}", dt.get_ref()),
            ));
        }
        if sim.n_samples() > 10_000_000 {
            return Err(src.key(
                "simulation.dt",
                "horizon / dt gives over 1e7 samples: expected a coarser dt",
            ));
        }
        // limits
        let mut limits = Vec::new();
        for (name, v) in &spec.limits {
            let key = format!("limits.{name}");
            let i = state_idx(src, &plant, name, v.span(), &key)?;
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
        // trials and disturbances
        let default_trials = match &spec.trials.count {
            Some(c) => count(src, c, "trials.count", 1, 1_000_000)?,
            None => 1,
        };
        let mut disturbances = Vec::new();
        for (di, ds) in spec.disturbances.iter().enumerate() {
            let base = format!("disturbance[{di}]");
            let mut offset = vec![0.0; n];
            for (name, v) in &ds.initial {
                let key = format!("{base}.initial.{name}");
                let i = state_idx(src, &plant, name, v.span(), &key)?;
                offset[i] = number(src, v, &key, |_| true, "")?;
            }
            let mut pulses = Vec::new();
            for (pi, p) in ds.pulses.iter().enumerate() {
                let key = format!("{base}.pulse[{pi}]");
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
                pulses.push(Pulse {
                    dof,
                    magnitude: number(
                        src,
                        &p.magnitude,
                        &format!("{key}.magnitude"),
                        |_| true,
                        "",
                    )?,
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
                });
            }
            let trials = match &ds.trials {
                Some(c) => count(src, c, &format!("{base}.trials"), 1, 1_000_000)?,
                None => default_trials,
            };
            let name = ds.name.clone().unwrap_or_else(|| format!("d{}", di + 1));
            disturbances.push((
                Disturbance {
                    name,
                    offset,
                    pulses,
                },
                trials,
            ));
        }
        if disturbances.is_empty() {
            // The paper's default: release from a small offset of the first DoF.
            let mut offset = vec![0.0; n];
            if let Some(dof) = plant.dofs().last() {
                offset[dof.position] = 0.1;
            } else {
                offset[0] = 0.1;
            }
            disturbances.push((
                Disturbance {
                    name: "initial".into(),
                    offset,
                    pulses: vec![],
                },
                default_trials,
            ));
        }
        // noise
        let mut noise = NoiseModel {
            states: vec![StateNoise::default(); n],
        };
        for (name, v) in &spec.noise {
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
                (None, Some(r)) => {
                    number(src, r, &format!("{key}.resolution"), |x| x >= 0.0, ">= 0")?
                }
                (None, None) => 0.0,
            };
            noise.states[i] = StateNoise { std, resolution };
        }
        if !noise.is_noiseless() && controller.sample_period.is_none() {
            return Err(src.key(
                "noise",
                "sensor noise needs a sampled controller: set controller.sample_rate (Hz)",
            ));
        }
        if noise.is_noiseless() {
            noise.states.clear();
        }
        // cost
        let c = &spec.cost;
        let m = plant.nu();
        let gamma_x = match &c.state_weight {
            Some(w) => matrix(
                src,
                w,
                "cost.state_weight",
                (Some(n), Some(n)),
                Flat::Diagonal,
            )?,
            None => DMatrix::identity(n, n),
        };
        let gamma_u = match &c.input_weight {
            Some(w) => matrix(
                src,
                w,
                "cost.input_weight",
                (Some(m), Some(m)),
                Flat::Diagonal,
            )?,
            None => DMatrix::identity(m, m),
        };
        for (w, key, spanned) in [
            (&gamma_x, "cost.state_weight", &c.state_weight),
            (&gamma_u, "cost.input_weight", &c.input_weight),
        ] {
            let asym = (w - w.transpose()).amax();
            let neg = w
                .symmetric_eigenvalues()
                .iter()
                .any(|e| *e < -1e-12 * w.amax().max(1.0));
            if asym > 1e-12 * w.amax().max(1.0) || neg {
                let msg = "expected a symmetric positive semidefinite weight";
                return Err(match spanned {
                    Some(s) => src.at(s.span(), key, msg),
                    None => src.key(key, msg),
                });
            }
        }
        let eta = match &c.settle_weight {
            Some(x) => number(src, x, "cost.settle_weight", |x| x >= 0.0, ">= 0")?,
            None => 0.0,
        };
        let settle = match &c.settle {
            Some(st) => {
                let states = match &st.states {
                    Some(names) => names
                        .get_ref()
                        .iter()
                        .map(|nm| state_idx(src, &plant, nm, names.span(), "cost.settle.states"))
                        .collect::<Result<Vec<_>, _>>()?,
                    None => Vec::new(),
                };
                let band = number(src, &st.band, "cost.settle.band", |x| x > 0.0, "> 0")?;
                Some(SettleRule {
                    states,
                    band,
                    relative: st.relative.unwrap_or(true),
                })
            }
            None => None,
        };
        let reference = match &c.reference {
            Some(r) if r.get_ref().len() != n => {
                return Err(src.at(
                    r.span(),
                    "cost.reference",
                    format!("has {} values, expected {n}", r.get_ref().len()),
                ));
            }
            Some(r) => r.get_ref().clone(),
            None => x_eq.clone(),
        };
        let cost = Cost {
            gamma_x,
            gamma_u,
            eta,
            settle,
            reference,
        };
        // studies
        let mut studies = Vec::new();
        for (si, st) in spec.studies.iter().enumerate() {
            studies.push(super::model_study::build_study(src, &plant, si, st)?);
        }
        let components = spec.components.as_ref().map(|p| match dir {
            Some(d) => d.join(p),
            None => std::path::PathBuf::from(p),
        });
        Ok(Problem {
            name: spec.name.clone().unwrap_or_else(|| stem.to_string()),
            description: spec.description.clone(),
            seed,
            plant,
            x_eq,
            controller,
            sim,
            limits,
            disturbances,
            noise,
            cost,
            fit: spec.fit.clone(),
            studies,
            figures: spec.report.figures.unwrap_or(true),
            per_trial_csv: spec.report.per_trial_csv.unwrap_or(true),
            components,
            batch: spec.batch.clone(),
        })
    }
}
