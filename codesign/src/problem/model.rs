//! The validated working model of a problem file.
//!
//! [`Problem::from_spec`] is the one validation phase: every table is checked and resolved
//! here, with `file:line:col: key:` locations, before any work starts (the plant built, the LQR
//! designed, the component library read and each study's component resolved, parameter grids
//! and bounds checked against the component's bounds, `[fit]` settings validated). Everything
//! downstream trusts the model.

use std::path::{Path, PathBuf};

use nalgebra::DMatrix;
use toml::Spanned;

use super::controller::build_controller;
use super::cost::build_cost;
use super::disturbances::{build_disturbances, build_noise};
use super::error::{ProblemError, Source};
use super::plants::PlantSpec;
use super::simulation::{build_limits, build_sim};
use super::spec::ProblemSpec;
use super::study::build_study;
use super::unsimulated::NotSimulated;
use crate::components::{Component, Library};
use crate::control::Controller;
use crate::cost::Cost;
use crate::fit::FitSettings;
use crate::plant::Plant;
use crate::sim::{Disturbance, NoiseModel, SimSettings, StateLimit};

/// How a study changes the system.
#[derive(Debug, Clone)]
pub enum AdaptationDef {
    /// `A + p M` (the paper's eq 2).
    Matrix(DMatrix<f64>),
    /// A component from the library, resolved at load, with parameters held fixed.
    Component {
        /// The component.
        component: Box<Component>,
        /// Fixed parameter values (checked against the component's bounds).
        fixed: Vec<(String, f64)>,
    },
}

impl AdaptationDef {
    /// The name reported for the adaptation: the component's, or `matrix`.
    pub fn name(&self) -> &str {
        match self {
            AdaptationDef::Matrix(_) => "matrix",
            AdaptationDef::Component { component, .. } => component.name(),
        }
    }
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
    /// The global phase over the bounds' box before the local search.
    pub global: bool,
    /// Points of the global phase's Sobol sample.
    pub samples: usize,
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
    /// What the search minimises.
    pub objective: super::spec::Objective,
    /// Admissibility constraints.
    pub constraints: super::constraints::Constraints,
    /// Steps 1-2 from recordings (`baseline = { files = [...] }`): the reference class.
    pub recorded: Option<std::sync::Arc<crate::recorded::RecordedBaseline>>,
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
    /// The DoFs some disturbance's pulse pushes, sorted ([`Disturbance::pushed_dofs`]): the
    /// forcing columns of the exact path's loops ([`crate::sim::LoopSpec::pushed`]).
    pub pushed: Vec<usize>,
    /// Sensor noise.
    pub noise: NoiseModel,
    /// Cost.
    pub cost: Cost,
    /// Template-fit settings (`[fit]`), validated.
    pub fit: FitSettings,
    /// Studies.
    pub studies: Vec<StudyDef>,
    /// Write SVG figures.
    pub figures: bool,
    /// Write per-trial CSV.
    pub per_trial_csv: bool,
    /// The component library: the embedded one, extended by the file's `components`.
    pub library: Library,
    /// Extra component library path (resolved against the file's folder).
    pub components: Option<PathBuf>,
    /// The `[batch]` table, if any.
    pub batch: Option<super::spec::BatchSpec>,
    /// The `[explore]` table, if any.
    pub explore: Option<super::explore::ExploreDef>,
    /// Every file read while validating (recordings, URDF, component libraries and their
    /// tables, a task's recorded reference), with its content hash: batch job hashes and
    /// cache keys cover them.
    pub inputs: Vec<crate::input::InputFile>,
    /// The `[task]` table, if any: references along which the controller tracks.
    pub task: Option<crate::task::Task>,
    /// What `codesign check` accepts but a run cannot simulate yet (a task, a PID's integral,
    /// computed torque): [`Problem::check_simulated`] returns it.
    pub not_simulated: Option<NotSimulated>,
    /// `[[environment]]`: the problem with each environment's keys set, running this
    /// problem's controller (empty: the problem is its only environment).
    pub environments: Vec<super::environment::Environment>,
}

impl Problem {
    /// Validates a parsed file and builds the model. `stem` names the problem when the file
    /// does not; `dir` resolves relative paths.
    pub fn from_source(
        src: &Source<'_>,
        stem: &str,
        dir: Option<&Path>,
    ) -> Result<Problem, ProblemError> {
        let (spec, plant) = super::parse(src)?;
        Self::from_spec(src, spec, &plant, stem, dir)
    }

    /// Builds the model from parsed structs: the one validation phase. The files it reads
    /// are listed in [`Problem::inputs`].
    pub fn from_spec(
        src: &Source<'_>,
        mut spec: ProblemSpec,
        plant: &PlantSpec,
        stem: &str,
        dir: Option<&Path>,
    ) -> Result<Problem, ProblemError> {
        let envs = std::mem::take(&mut spec.environments);
        let (built, inputs) = crate::input::recording(|| {
            let p = Self::build(src, spec, plant, stem, dir)?;
            let environments = super::environment::build_environments(src, &envs, &p, stem, dir)?;
            Ok(Problem { environments, ..p })
        });
        built.map(|p| Problem { inputs, ..p })
    }

    fn build(
        src: &Source<'_>,
        spec: ProblemSpec,
        plant: &PlantSpec,
        stem: &str,
        dir: Option<&Path>,
    ) -> Result<Problem, ProblemError> {
        let (plant, x_eq) = plant.build(src, dir)?;
        let controller = build_controller(src, &spec.controller, &plant, &x_eq)?;
        let seed = match &spec.seed {
            Some(s) if *s.get_ref() < 0 => {
                return Err(src.at(s.span(), "seed", "expected an integer >= 0"));
            }
            Some(s) => *s.get_ref() as u64,
            None => 1,
        };
        let sim = build_sim(src, &spec.simulation)?;
        let mut limits = build_limits(src, &spec.limits, &plant, &x_eq)?;
        super::plants::add_position_limits(&plant, &mut limits);
        let disturbances = build_disturbances(src, &spec.disturbances, &spec.trials, &plant)?;
        let sampled = controller.sample_period.is_some();
        let noise = build_noise(src, &spec.noise, &plant, sampled)?;
        let cost = build_cost(src, &spec.cost, &plant, &x_eq)?;
        let fit = fit_settings(src, &spec.fit)?;
        let components = spec.components.as_ref().map(|p| match dir {
            Some(d) => d.join(p.get_ref()),
            None => PathBuf::from(p.get_ref()),
        });
        let library = library(src, spec.components.as_ref(), components.as_deref())?;
        let mut constraints = super::constraints::Constraints::default();
        super::constraints::apply(
            src,
            "constraints",
            &spec.constraints,
            &plant,
            &mut constraints,
        )?;
        let mut studies = spec
            .studies
            .iter()
            .enumerate()
            .map(|(si, st)| build_study(src, &plant, &library, &constraints, &controller, si, st))
            .collect::<Result<Vec<_>, _>>()?;
        for (si, st) in spec.studies.iter().enumerate() {
            if let Some(b) = &st.baseline {
                studies[si].recorded =
                    Some(super::recorded::build_recorded(src, dir, si, b, &fit)?);
            }
        }
        check_infinite_horizon(src, &cost, &sim, &controller, &disturbances)?;
        let explore = match &spec.explore {
            Some(_) if spec.batch.is_some() => {
                return Err(src.key(
                    "explore",
                    "cannot be combined with [batch] in one file: `codesign batch` already runs \
                     an exploration as one job per (DoF, component) pair",
                ));
            }
            Some(ex) => {
                let cx = super::explore::ExploreContext {
                    plant: &plant,
                    x_eq: &x_eq,
                    library: &library,
                    constraints: &constraints,
                    controller: &controller,
                    cost: &cost,
                };
                Some(super::explore::build_explore(src, &cx, ex)?)
            }
            None => None,
        };
        super::budget::check(src, &sim, &disturbances, &plant, &studies)?;
        let task = match &spec.task {
            Some(t) => {
                let cx = super::task::TaskContext {
                    plant: &plant,
                    x_eq: &x_eq,
                    sim: &sim,
                    limits: &limits,
                    file_limits: spec.limits.keys().cloned().collect(),
                    dir,
                };
                Some(super::task::build_task(src, t, &cx)?)
            }
            None => None,
        };
        let not_simulated = super::unsimulated::not_simulated(src, &spec, &controller);
        Ok(Problem {
            name: spec.name.clone().unwrap_or_else(|| stem.to_string()),
            description: spec.description.clone(),
            seed,
            plant,
            x_eq,
            controller,
            sim,
            limits,
            pushed: Disturbance::pushed_dofs(disturbances.iter().map(|(d, _)| d)),
            disturbances,
            noise,
            cost,
            fit,
            studies,
            figures: spec.report.figures.unwrap_or(true),
            per_trial_csv: spec.report.per_trial_csv.unwrap_or(true),
            library,
            components,
            batch: spec.batch.clone(),
            explore,
            inputs: Vec::new(),
            task,
            not_simulated,
            environments: Vec::new(),
        })
    }

    /// `Ok` when a run can simulate everything the file asks for; otherwise the refusal (exit
    /// 2, located) of the first table it cannot simulate yet: a `[task]`, a PID's integral or
    /// a computed-torque controller (`codesign check` validates them all).
    pub fn check_simulated(&self) -> Result<(), NotSimulated> {
        match &self.not_simulated {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }
}

/// An infinite horizon continues each trial by its free response after the window: no pulse
/// may last past it, and a sampled loop's window must end on a sample.
fn check_infinite_horizon(
    src: &Source<'_>,
    cost: &Cost,
    sim: &SimSettings,
    controller: &Controller,
    disturbances: &[(Disturbance, usize)],
) -> Result<(), ProblemError> {
    if cost.horizon != crate::cost::Horizon::Infinite {
        return Ok(());
    }
    for (d, _) in disturbances {
        if let Some(p) = d.pulses.iter().find(|p| p.start + p.duration > sim.horizon) {
            return Err(src.key(
                "cost.horizon",
                format!(
                    "\"infinite\" continues the loop without forcing after simulation.horizon = {} s, \
                     but a pulse of disturbance {:?} lasts until {} s: lengthen the horizon",
                    sim.horizon,
                    d.name,
                    p.start + p.duration
                ),
            ));
        }
    }
    if let Some(h) = controller.sample_period {
        let r = sim.horizon / h;
        if (r - r.round()).abs() > 1e-6 * r.max(1.0) {
            return Err(src.key(
                "cost.horizon",
                format!(
                    "\"infinite\" with a sampled controller needs simulation.horizon = {} s to be a \
                     whole number of sample periods ({h} s)",
                    sim.horizon
                ),
            ));
        }
    }
    Ok(())
}

/// `[fit]`, validated (the table's own keys and types were checked when parsing).
fn fit_settings(
    src: &Source<'_>,
    spec: &Option<Spanned<FitSettings>>,
) -> Result<FitSettings, ProblemError> {
    match spec {
        None => Ok(FitSettings::default()),
        Some(s) => {
            s.get_ref().validate().map_err(|e| {
                let key = match &e {
                    crate::fit::FitError::Setting { name, .. } => format!("fit.{name}"),
                    _ => "fit".into(),
                };
                src.at(s.span(), key, e.to_string())
            })?;
            Ok(s.get_ref().clone())
        }
    }
}

/// The embedded library, extended by the problem's `components` file if any.
fn library(
    src: &Source<'_>,
    key: Option<&Spanned<String>>,
    path: Option<&Path>,
) -> Result<Library, ProblemError> {
    let mut lib = Library::embedded();
    if let (Some(k), Some(p)) = (key, path) {
        let extra = Library::load(p).map_err(|e| src.at(k.span(), "components", e.to_string()))?;
        lib.extend(extra);
    }
    Ok(lib)
}
