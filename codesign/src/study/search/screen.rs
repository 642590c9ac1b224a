//! Judging candidates only as far as needed ([`Depth`]), each candidate once: the linear
//! analysis first (stability, decay rate, margins: no simulation), then the trials and their
//! costs (the other constraints, no fits), and the class (the template fits, step 5) only for
//! candidates that decide something. The global search works through these; every candidate
//! judged is remembered ([`Known`]) and reported once in `search_points`, at its deepest depth.

use std::rc::Rc;

use serde::{Deserialize, Serialize};

use super::SearchCtx;
use crate::control::Margins;
use crate::study::evaluate::{EvalPoint, Need};
use crate::study::gradient::GradientNote;
use crate::study::outcome::Violation;
use crate::study::result::SearchPoint;

/// How far a candidate was judged (`search_points[].depth`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Depth {
    /// The linear analysis only: stability, decay rate and margins (no simulation).
    Linear,
    /// Its trials simulated and their costs formed (every constraint but the class).
    Simulated,
    /// Its portraits fitted and classified too (fully judged).
    Classified,
}

/// A candidate as far as it was judged.
#[derive(Debug, Clone)]
pub struct Known {
    /// Its parameter values.
    pub values: Vec<f64>,
    /// How far it was judged.
    pub depth: Depth,
    /// Its evaluation (`None` at [`Depth::Linear`]).
    pub point: Option<Rc<EvalPoint>>,
    /// The first rule it breaks as far as judged (`None`: admissible so far).
    pub violation: Option<Violation>,
    /// Its loop's margins.
    pub margins: Margins,
}

impl Known {
    /// Admissible as far as judged.
    pub fn ok(&self) -> bool {
        self.violation.is_none()
    }

    /// Its mean J, where its trials were simulated and all completed.
    pub fn j(&self) -> Option<f64> {
        self.point.as_ref().and_then(|p| p.j_mean)
    }

    /// Its objective: J where admissible as far as judged.
    pub fn objective(&self) -> Option<f64> {
        self.j().filter(|_| self.ok())
    }

    /// Fully judged and admissible.
    pub fn admissible(&self) -> bool {
        self.depth == Depth::Classified && self.ok()
    }

    /// As a row of `search_points` (`names`: the study's parameters, for the gradient).
    fn as_search_point(&self, names: &[String]) -> SearchPoint {
        let p = self.point.as_deref();
        SearchPoint {
            gradient: p.and_then(|p| crate::study::result::named_gradient(names, &p.gradient)),
            gradient_note: p.and_then(|p| p.gradient_note),
            values: self.values.clone(),
            j: p.and_then(|p| p.j_mean),
            j_window: p.and_then(|p| p.j_window),
            j_infinite: p.and_then(|p| p.j_infinite),
            admissible: self.ok(),
            violation: self.violation.clone(),
            margins: self.margins.clone(),
            depth: self.depth,
            environments: p.map_or_else(Vec::new, |p| {
                crate::study::environments::environment_rows(p, None)
            }),
            inputs: p.and_then(|p| p.inputs.clone()),
        }
    }
}

impl SearchCtx<'_, '_> {
    /// What is known about `x`, if it was judged.
    pub fn known_at(&self, x: &[f64]) -> Option<Known> {
        self.known.borrow().iter().find(|k| k.values == x).cloned()
    }

    /// Every candidate judged so far, sweep first, in the order first judged.
    pub fn known(&self) -> Vec<Known> {
        self.known.borrow().clone()
    }

    /// Records `k` (replacing what was known about its values) and its `search_points` row.
    fn remember(&self, k: Known) {
        self.record(k, true);
    }

    /// Records `k`; its `search_points` row is added (`add`) or, where it has one, replaced.
    fn record(&self, k: Known, add: bool) {
        let row = k.as_search_point(&crate::study::assemble::param_names(self.runner));
        let mut known = self.known.borrow_mut();
        match known.iter().position(|o| o.values == k.values) {
            Some(i) => known[i] = k,
            None => known.push(k),
        }
        drop(known);
        let mut points = self.points.borrow_mut();
        match points.iter().position(|p| p.values == row.values) {
            Some(i) => points[i] = row,
            None if add => points.push(row),
            None => {}
        }
    }

    /// The linear analysis of `x`: what it refuses (stability, decay rate, margins), without
    /// simulating. Judged once; a candidate judged deeper keeps its deeper verdict.
    pub fn linear_at(&self, x: &[f64]) -> Option<Violation> {
        if let Some(k) = self.known_at(x) {
            return match k.depth {
                Depth::Linear => k.violation,
                _ => self.sweep.admissibility.linear_margin_violation(&k.margins),
            };
        }
        let r = self.runner;
        let margins = match r.controller_for(x) {
            Some(c) => r.margins_at(x, &c),
            None => crate::study::analysis::Analysis::unavailable().margins,
        };
        let violation = self.sweep.admissibility.linear_margin_violation(&margins);
        self.remember(Known {
            values: x.to_vec(),
            depth: Depth::Linear,
            point: None,
            violation: violation.clone(),
            margins,
        });
        violation
    }

    /// Judges every candidate of `xs` at least to [`Depth::Simulated`] where the linear
    /// analysis admits it (those it refuses stay at [`Depth::Linear`]); the trials of the new
    /// ones run at once, in parallel. Returns what is known about each, in order.
    pub fn simulate(&self, xs: &[Vec<f64>]) -> Vec<Known> {
        let mut todo: Vec<Vec<f64>> = Vec::new();
        for x in xs {
            let deeper = self.known_at(x).is_some_and(|k| k.depth > Depth::Linear);
            if !deeper && self.linear_at(x).is_none() && !todo.contains(x) {
                todo.push(x.clone());
            }
        }
        if !todo.is_empty() {
            let cheap = self.runner.costs_only();
            self.simulated.set(self.simulated.get() + todo.len());
            for p in cheap.evaluate_many_for(&todo, false, Need::NO_GRADIENT) {
                let violation = self.sweep.admissibility.violation_but_class(&p);
                self.remember(Known {
                    values: p.values.clone(),
                    depth: Depth::Simulated,
                    margins: p.margins.clone(),
                    point: Some(Rc::new(p)),
                    violation,
                });
            }
        }
        xs.iter()
            .map(|x| self.known_at(x).expect("judged above"))
            .collect()
    }

    /// The objective at `x` judged without its class ([`SearchCtx::simulate`]): J where every
    /// other rule holds.
    pub fn cheap_objective(&self, x: &[f64]) -> Option<f64> {
        self.simulate(&[x.to_vec()]).pop()?.objective()
    }

    /// Judges `x` fully (its trials come from the cache where it was simulated before; its
    /// classes only until one refuses it, [`Need::judge`]; a gradient formed before is kept).
    /// A candidate refused already stays refused: its class cannot make it admissible.
    pub fn classify(&self, x: &[f64]) -> Known {
        let before = self.known_at(x);
        if let Some(k) = before
            .as_ref()
            .filter(|k| k.depth == Depth::Classified || !k.ok())
        {
            return k.clone();
        }
        if before.is_none() && self.linear_at(x).is_some() {
            return self.known_at(x).expect("judged above");
        }
        if before.as_ref().is_none_or(|k| k.depth < Depth::Simulated) {
            self.simulated.set(self.simulated.get() + 1);
        }
        let mut p = self
            .runner
            .evaluate_for(x, false, Need::judge(&self.sweep.admissibility));
        if let Some(q) = before
            .as_ref()
            .and_then(|k| k.point.as_deref())
            .filter(|q| q.gradient.is_some())
        {
            p.gradient = q.gradient.clone();
            p.gradient_note = q.gradient_note;
        }
        let violation = self.sweep.admissibility.violation(&p);
        self.classified.set(self.classified.get() + 1);
        let k = Known {
            values: x.to_vec(),
            depth: Depth::Classified,
            margins: p.margins.clone(),
            point: Some(Rc::new(p)),
            violation,
        };
        self.remember(k.clone());
        k
    }

    /// The objective's gradient at `x`, a judged candidate, formed on request (once: it is kept
    /// with what is known about `x` and reported in its row); `None` where it cannot be formed
    /// (a failed trial, a nonlinear loop or a tracking law: the search then differentiates
    /// numerically) or `x` was not simulated.
    pub fn gradient_at(&self, x: &[f64]) -> Option<Vec<f64>> {
        let k = self.known_at(x)?;
        let pt = k.point.as_deref()?;
        if pt.gradient.is_some() || pt.gradient_note != Some(GradientNote::NotRequested) {
            return pt.gradient.clone();
        }
        // its trials come from the cache; the costs and the linear analysis are formed again
        let g = self.runner.costs_only().evaluate_for(x, false, Need::ALL);
        let mut q = pt.clone();
        q.gradient = g.gradient;
        q.gradient_note = g.gradient_note;
        let gradient = q.gradient.clone();
        // a sweep point (the search's start) keeps its row in the sweep table only
        self.record(
            Known {
                point: Some(Rc::new(q)),
                ..k
            },
            false,
        );
        gradient
    }

    /// Candidates fully judged so far (the sweep's included).
    pub fn classifications(&self) -> usize {
        self.classified.get()
    }
}
