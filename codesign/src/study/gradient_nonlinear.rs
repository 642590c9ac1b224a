//! The objective's gradient for nonlinear loops: every in-sample trial re-run with its forward
//! sensitivities ([`crate::sim::Prepared::run_sensitivity`]), plus the linearised tail's
//! derivative where the horizon is infinite.
//!
//! This costs a second integration of a larger system per trial, so it is formed only where it
//! is asked for ([`StudyRunner::complete_gradient`]): the reported optimum, and whatever a
//! gradient-based search requests; other points of a nonlinear study say
//! [`GradientNote::NotRequested`].

use nalgebra::DVector;
use rayon::prelude::*;

use super::evaluate::{EvalPoint, Need, StudyRunner};
use super::gradient::{GradientFailure, GradientNote, LoopDirection};
use super::simulate::TrialSet;
use crate::control::Controller;
use crate::cost::Horizon;
use crate::problem::AdaptationDef;
use crate::sim::{ParamDirection, trial_seed};

impl StudyRunner<'_> {
    /// Fills in the gradient of a point whose gradient was not requested: a linear loop's exact
    /// gradient from its (cached) trials, a nonlinear loop's sensitivity runs at its values
    /// under the study's controller. A point with a gradient, or without a J, is left as it is.
    pub fn complete_gradient(&self, pt: &mut EvalPoint) {
        if pt.gradient.is_some()
            || pt.j_mean.is_none()
            || pt.gradient_note != Some(GradientNote::NotRequested)
        {
            return;
        }
        if self.has_environments() {
            for (r, e) in self.environment_runners().iter().zip(&mut pt.environments) {
                r.complete_gradient(e);
            }
            let combined = super::environments::combine(std::mem::take(&mut pt.environments));
            pt.gradient = combined.gradient;
            pt.gradient_note = combined.gradient_note;
            pt.environments = combined.environments;
            return;
        }
        if self.exact_gradient_on_request(pt) {
            return;
        }
        let Some(c) = self.controller_for(&pt.values) else {
            return;
        };
        match self.nonlinear_gradient(&pt.values, &c) {
            Ok(g) => {
                pt.gradient = Some(g);
                pt.gradient_note =
                    (self.problem.cost.eta > 0.0).then_some(GradientNote::WithoutSettlingTerm);
            }
            Err(_) => pt.gradient_note = Some(GradientNote::SensitivityFailed),
        }
    }

    /// Fills in a linear loop's exact gradient at a point evaluated without it (from its cached
    /// trials: the costs and the linear analysis formed again); whether the point now has
    /// what a full evaluation gives it (false: a nonlinear loop's point, left as it is).
    pub fn exact_gradient_on_request(&self, pt: &mut EvalPoint) -> bool {
        if pt.gradient.is_some()
            || pt.j_mean.is_none()
            || pt.gradient_note != Some(GradientNote::NotRequested)
        {
            return true;
        }
        let q = self.costs_only().evaluate_for(&pt.values, false, Need::ALL);
        if q.gradient_note == Some(GradientNote::NotRequested) {
            return false;
        }
        pt.gradient = q.gradient;
        pt.gradient_note = q.gradient_note;
        true
    }

    /// The gradient of mean J (without the settling term) of a nonlinear loop at `p` under
    /// `c`, from forward sensitivities.
    pub fn nonlinear_gradient(
        &self,
        p: &[f64],
        c: &Controller,
    ) -> Result<Vec<f64>, GradientFailure> {
        let prob = self.problem;
        let adapted = self.adapted();
        let lin = adapted
            .linear_parts(p)
            .map_err(|_| GradientFailure::NoLoop)?;
        let ldirs = self.loop_directions(p, &lin, c)?;
        let dirs = self.param_directions(p, c, &ldirs)?;
        let prep = adapted
            .prepare(p, c, &prob.sim)
            .map_err(|_| GradientFailure::NoLoop)?;
        let set = TrialSet::in_sample(&adapted);
        let runs: Vec<_> = set
            .jobs
            .par_iter()
            .map(|&(d, t)| {
                prep.run_sensitivity(
                    &prob.disturbances[d].0,
                    &prob.noise,
                    trial_seed(prob.seed, d, t),
                    &dirs,
                )
            })
            .collect();
        let tail = match prob.cost.horizon {
            Horizon::Infinite => {
                let an = adapted.analysis(p, c);
                let op = an.lyapunov.as_ref();
                let t = an.tail.map_err(|_| GradientFailure::NoLoop)?;
                let td = super::gradient::tail_directions(prob, &lin, c, &t, op, &ldirs)?;
                Some((t, td))
            }
            Horizon::Simulation => None,
        };
        let mut sum = vec![0.0; p.len()];
        for r in &runs {
            let r = r.as_ref().ok_or(GradientFailure::NoLoop)?;
            for (si, gi) in sum.iter_mut().zip(&r.dj) {
                *si += gi;
            }
            if let Some((t, td)) = &tail {
                let n = r.x_end.len();
                let z = DVector::from_iterator(n, (0..n).map(|j| r.x_end[j] - t.x_ss[j]));
                let pz = &t.p * &z;
                for i in 0..p.len() {
                    let dz = DVector::from_column_slice(&r.dx_end[i]) - &td[i].1;
                    sum[i] += 2.0 * pz.dot(&dz) + z.dot(&(&td[i].0 * &z));
                }
            }
        }
        let count = runs.len().max(1) as f64;
        Ok(sum.into_iter().map(|s| s / count).collect())
    }

    /// The nonlinear loop's parameter directions: the matrix adaptation's `M`, the component's
    /// law on its [`StudyRunner::stencil`], `dK` from `ldirs`, and the feed-forward's
    /// derivative on the same stencil.
    fn param_directions(
        &self,
        p: &[f64],
        c: &Controller,
        ldirs: &[LoopDirection],
    ) -> Result<Vec<ParamDirection>, GradientFailure> {
        let adapted = self.adapted();
        let n = self.problem.plant.nx();
        let m = self.problem.plant.nu();
        let mut out = Vec::with_capacity(p.len());
        for (i, ld) in ldirs.iter().enumerate() {
            let mut d_forces = Vec::new();
            let mut du_ref = vec![0.0; m];
            let d_delta = match &self.study.adaptation {
                AdaptationDef::Matrix(mm) => Some((0..n * n).map(|k| mm[(k / n, k % n)]).collect()),
                AdaptationDef::Component { .. } | AdaptationDef::Components { .. } => None,
            };
            for (q, w) in self.stencil(p, i) {
                // every part's force on the stencil (the parts that do not hold parameter i
                // give the same force at every stencil point: their weights sum to zero)
                let a = adapted.at(&q).map_err(|_| GradientFailure::NoLoop)?;
                d_forces.extend(a.forces.iter().map(|f| (f.clone(), w)));
                let ff = adapted.loop_spec(&a, c, false).feedforward();
                for j in 0..m {
                    du_ref[j] += w * ff[j];
                }
            }
            out.push(ParamDirection {
                d_delta,
                d_forces,
                dk: (0..m * n).map(|k| ld.dk[(k / n, k % n)]).collect(),
                du_ref,
            });
        }
        Ok(out)
    }
}
