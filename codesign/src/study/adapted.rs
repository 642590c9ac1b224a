//! A study's system at a candidate parameter value `p`: the adaptation (the matrix `p M` of
//! eq 2, or the component's force law at the DoF), the loop it makes with a controller, its
//! linearised closed loop and stability, and the co-design controller re-designed on it.

use nalgebra::DMatrix;

use super::StudyError;
use crate::component_law::{AppliedForce, ForceLaw};
use crate::control::{Controller, ControllerOrigin, design_lqr};
use crate::problem::{AdaptationDef, PartDef, Problem, StudyDef};
use crate::sim::{LoopSpec, Method, Prepared, SimSettings};

/// The adapted system of one study.
#[derive(Debug, Clone, Copy)]
pub struct Adapted<'a> {
    /// The problem.
    pub problem: &'a Problem,
    /// The study.
    pub study: &'a StudyDef,
    /// Index of the study.
    pub index: usize,
}

/// `(A, B, c0)` of `x' = A x + B u + c0`.
pub type Affine = (DMatrix<f64>, DMatrix<f64>, Vec<f64>);

/// The adaptation at one candidate: a matrix delta `p M` and/or forces at DoFs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Adaptation {
    /// `A + delta` (matrix adaptations).
    pub delta: Option<DMatrix<f64>>,
    /// Component forces.
    pub forces: Vec<AppliedForce>,
}

impl<'a> Adapted<'a> {
    /// The adapted system of study `index` of `problem`.
    pub fn new(problem: &'a Problem, index: usize) -> Self {
        Adapted {
            problem,
            study: &problem.studies[index],
            index,
        }
    }

    /// The component's force law at parameter values `p` (`None` for a matrix adaptation and
    /// for several components: [`Adapted::at`] gives each part's force).
    /// The loader checked every grid value and bound against the component's bounds, so this
    /// fails only for a value outside them (an error, never "no force").
    pub fn law(&self, p: &[f64]) -> Result<Option<ForceLaw>, StudyError> {
        let AdaptationDef::Component { component, fixed } = &self.study.adaptation else {
            return Ok(None);
        };
        let mut values = fixed.clone();
        for (d, v) in self.study.params.iter().zip(p) {
            values.push((d.name.clone(), *v));
        }
        component
            .force_law(&values)
            .map(Some)
            .map_err(|e| StudyError::Law {
                study: self.index,
                source: Box::new(e),
            })
    }

    /// The adaptation at `p`. A zero matrix delta and a law that is identically zero
    /// ([`ForceLaw::is_null`]) are left out: the loop is then the unadapted one, with one cache
    /// key whatever the study, DoF or component (the baseline of every study and of every pair
    /// of an exploration is simulated once).
    pub fn at(&self, p: &[f64]) -> Result<Adaptation, StudyError> {
        match &self.study.adaptation {
            AdaptationDef::Matrix(m) => Ok(Adaptation {
                delta: Some(m * p[0]).filter(|d| d.iter().any(|&x| x != 0.0)),
                forces: Vec::new(),
            }),
            AdaptationDef::Component { .. } => {
                let dof = &self.problem.plant.dofs()[self.study.dof];
                let law = self.law(p)?.into_iter().filter(|l| !l.is_null());
                Ok(Adaptation {
                    delta: None,
                    forces: law
                        .map(|law| AppliedForce {
                            dof: self.study.dof,
                            position: dof.position,
                            velocity: dof.velocity,
                            law,
                        })
                        .collect(),
                })
            }
            AdaptationDef::Components { parts, .. } => Ok(Adaptation {
                delta: None,
                forces: self.part_forces(parts, p)?,
            }),
        }
    }

    /// Every part's force at `p` (each from its own slice of the parameters), identically zero
    /// laws left out as in [`Adapted::at`].
    fn part_forces(&self, parts: &[PartDef], p: &[f64]) -> Result<Vec<AppliedForce>, StudyError> {
        let mut forces = Vec::with_capacity(parts.len());
        for part in parts {
            let mut values = part.fixed.clone();
            for (name, v) in part.names.iter().zip(&p[part.range()]) {
                values.push((name.clone(), *v));
            }
            let law = part
                .component
                .force_law(&values)
                .map_err(|e| StudyError::Law {
                    study: self.index,
                    source: Box::new(e),
                })?;
            if law.is_null() {
                continue;
            }
            let dof = &self.problem.plant.dofs()[part.dof];
            forces.push(AppliedForce {
                dof: part.dof,
                position: dof.position,
                velocity: dof.velocity,
                law,
            });
        }
        Ok(forces)
    }

    /// The loop of the adapted plant with controller `c` (`with_limits`: the problem's
    /// feasibility limits, which the linear analysis does not need).
    pub fn loop_spec<'s>(
        &'s self,
        a: &'s Adaptation,
        c: &'s Controller,
        with_limits: bool,
    ) -> LoopSpec<'s> {
        LoopSpec {
            plant: &self.problem.plant,
            controller: c,
            delta_a: a.delta.as_ref(),
            forces: &a.forces,
            limits: if with_limits {
                &self.problem.limits
            } else {
                &[]
            },
            x_eq: &self.problem.x_eq,
            task: self.problem.task.as_ref(),
            pushed: &self.problem.pushed,
        }
    }

    /// `(A, B)` of the adapted plant's linearisation (components folded into `A`).
    pub fn linear(&self, p: &[f64]) -> Result<(DMatrix<f64>, DMatrix<f64>), StudyError> {
        let (a, b, _) = self.linear_affine(p)?;
        Ok((a, b))
    }

    /// `(A, B, c0)`: the linearisation `x' = A x + B u + c0` (the constant from components).
    pub fn linear_affine(&self, p: &[f64]) -> Result<Affine, StudyError> {
        let l = self.linear_parts(p)?;
        Ok((l.a, l.b, l.c0))
    }

    /// The whole linearisation `x' = A x + B u + c0 + E tau` at `p`.
    pub fn linear_parts(&self, p: &[f64]) -> Result<super::analysis::LinearParts, StudyError> {
        let a = self.at(p)?;
        let c = &self.problem.controller;
        let (am, bm, e, c0) = crate::sim::effective_linear(&self.loop_spec(&a, c, false));
        Ok(super::analysis::LinearParts {
            a: am,
            b: bm,
            e,
            c0,
        })
    }

    /// Whether the adapted loop is linear (plant and component laws): its tail is then exact.
    pub fn is_linear(&self, p: &[f64]) -> bool {
        self.problem.plant.is_linear()
            && self
                .at(p)
                .is_ok_and(|a| a.forces.iter().all(|f| f.law.is_linear()))
    }

    /// The linear analysis of the loop at `p` with controller `c`: stability, margins and the
    /// infinite-horizon tail ([`super::analysis`]).
    pub fn analysis(&self, p: &[f64], c: &Controller) -> super::analysis::Analysis {
        match self.linear_parts(p) {
            Ok(lin) => super::analysis::analyse(self.problem, &lin, c, self.is_linear(p)),
            Err(_) => super::analysis::Analysis::unavailable(),
        }
    }

    /// Spectral abscissa of the linearised closed loop at `p` with controller `c` (for a
    /// sampled controller, `ln(max |eig(Ad - Bd K)|) / T`: [`crate::control::loop_stability`]); `+inf` where
    /// it cannot be formed.
    pub fn spectral_abscissa(&self, p: &[f64], c: &Controller) -> f64 {
        self.linear(p).map_or(f64::INFINITY, |(a, b)| {
            super::analysis::spectral_abscissa(&a, &b, c)
        })
    }

    /// The margins of the linearised closed loop at `p` with controller `c`: those of
    /// [`Adapted::analysis`], without its tail and window model (memoised with the loop's
    /// stability: [`super::analysis::loop_verdict`]).
    pub fn margins(&self, p: &[f64], c: &Controller) -> crate::control::Margins {
        self.linear(p)
            .ok()
            .and_then(|(a, b)| super::analysis::loop_verdict(&a, &b, c))
            .map_or_else(
                || super::analysis::Analysis::unavailable().margins,
                |v| v.margins.clone(),
            )
    }

    /// The co-design controller at `p`: an LQR with the problem's weights re-designed on the
    /// adapted linearisation (`None` for given gains, or where the design fails).
    pub fn redesigned(&self, p: &[f64]) -> Option<Controller> {
        let ControllerOrigin::Lqr(d) = &self.problem.controller.origin else {
            return None;
        };
        let (a, b) = self.linear(p).ok()?;
        let design = design_lqr(&a, &b, &d.spec).ok()?;
        let c0 = &self.problem.controller;
        Controller::new(
            design.k.clone(),
            c0.x_ref.clone(),
            c0.u_ref.clone(),
            c0.saturation.clone(),
            c0.sample_period,
            ControllerOrigin::Lqr(Box::new(design)),
        )
        .ok()
        // the same feed-forward along a task
        .map(|c| c.with_law(c0.law().clone()))
    }

    /// Whether the loop at `p` under `c` integrates its cost with its state (a nonlinear loop:
    /// its trials then depend on the cost's weights, which go into their cache key).
    pub fn integrates_cost(&self, p: &[f64], c: &Controller, settings: &SimSettings) -> bool {
        match self.at(p) {
            Ok(a) => !crate::sim::runs_exact(&self.loop_spec(&a, c, true), settings),
            Err(_) => true,
        }
    }

    /// The simulation settings, with the integration method overridden where asked.
    pub fn sim_settings(&self, method: Option<(Method, f64)>) -> SimSettings {
        let mut s = self.problem.sim.clone();
        if let Some((m, tighten)) = method {
            s.method = m;
            s.rtol = (s.rtol * tighten).max(1e-13);
            s.atol = (s.atol * tighten).max(1e-15);
            if m == Method::Rk4 {
                s.substeps = (s.substeps * 2).min(SimSettings::MAX_SUBSTEPS);
            }
        }
        s
    }

    /// The loop at `p` with controller `c`, prepared to run trials.
    pub fn prepare(
        &self,
        p: &[f64],
        c: &Controller,
        settings: &SimSettings,
    ) -> Result<Prepared, StudyError> {
        let a = self.at(p)?;
        Prepared::new(&self.loop_spec(&a, c, true), settings)
            .map(|prep| prep.integrating_cost(&self.problem.cost.running()))
            .map_err(|e| StudyError::Simulation {
                study: self.index,
                source: e,
            })
    }
}
