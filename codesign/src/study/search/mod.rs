//! The magnitude-search stage (step 4 under step 5's constraint): from the best admissible
//! sweep point, minimise the objective (mean J) over admissible candidates inside the bounds.
//!
//! A search is a [`MagnitudeSearch`]: it receives a [`SearchCtx`] (the runner, the sweep, the
//! stability boundaries, an evaluation log shared by every stage that evaluates) and returns a
//! [`SearchOutcome`]. With `search.global` (the default): [`Global`], a space-filling sample of
//! the whole box judged as far as needed (`screen`: the linear analysis, then the trials,
//! the class only where it decides), its admissible regions (intervals for one parameter, ends
//! refined on the constraint that ends them; clusters for several) and a local search in each
//! (`local`: Brent or the edge rule; the gradient trust region or the compass search).
//! Without it: one parameter, [`Bracketed`] (bracket the admissible interval around the best
//! grid point, then Brent or the active-constraint edge); several, [`TrustRegion`] (clarabel QP
//! subproblems with the linearised stability margin as a smooth constraint).

mod acceptable;
mod bracketed;
mod clusters;
mod global;
mod intervals;
mod local;
mod method;
mod screen;
mod trust_region;

use std::cell::{Cell, RefCell};

pub use bracketed::Bracketed;
pub use global::Global;
pub use method::{SearchMethod, UnknownMethod};
pub use screen::{Depth, Known};
pub use trust_region::TrustRegion;

use super::evaluate::{EvalPoint, StudyRunner};
use super::outcome::{IntervalLimit, Violation};
use super::result::{Region, SearchPoint};
use super::sweep::Sweep;

/// What a search works with.
pub struct SearchCtx<'r, 'a> {
    /// The runner.
    pub runner: &'r StudyRunner<'a>,
    /// The sweep stage's state.
    pub sweep: &'r Sweep,
    /// Stability boundaries along the first parameter.
    pub boundaries: &'r [f64],
    /// Every candidate evaluated, as (first value, J, admissible), sweep points first.
    log: RefCell<Vec<(f64, Option<f64>, bool)>>,
    /// Why each inadmissible candidate was refused, by first value.
    reasons: RefCell<Vec<(f64, Violation)>>,
    /// The candidates evaluated here, as reported.
    points: RefCell<Vec<SearchPoint>>,
    /// The candidates evaluated here, in order ([`SearchCtx::best_since`]).
    evaluated: RefCell<Vec<EvalPoint>>,
    /// Every candidate judged through [`screen`] (the sweep's first), each once.
    known: RefCell<Vec<Known>>,
    /// Candidates fully evaluated (classified), the sweep's included.
    classified: Cell<usize>,
    /// Candidates simulated through [`screen`] (beyond the log's).
    simulated: Cell<usize>,
}

impl<'r, 'a> SearchCtx<'r, 'a> {
    /// A context whose log starts with the sweep's points.
    pub fn new(runner: &'r StudyRunner<'a>, sweep: &'r Sweep, boundaries: &'r [f64]) -> Self {
        let log = sweep
            .all()
            .map(|p| (p.values[0], p.j_mean, sweep.admissibility.ok(p)))
            .collect();
        let reasons = sweep
            .all()
            .filter_map(|p| Some((p.values[0], sweep.admissibility.violation(p)?)))
            .collect();
        let mut known: Vec<Known> = Vec::new();
        for p in sweep.all() {
            if !known.iter().any(|k| k.values == p.values) {
                known.push(Known {
                    values: p.values.clone(),
                    depth: Depth::Classified,
                    point: Some(std::rc::Rc::new(p.clone())),
                    violation: sweep.admissibility.violation(p),
                    margins: p.margins.clone(),
                });
            }
        }
        SearchCtx {
            runner,
            sweep,
            boundaries,
            log: RefCell::new(log),
            reasons: RefCell::new(reasons),
            points: RefCell::new(Vec::new()),
            evaluated: RefCell::new(Vec::new()),
            known: RefCell::new(known),
            classified: Cell::new(sweep.all().count()),
            simulated: Cell::new(0),
        }
    }

    /// Evaluates one candidate (through the cache) and logs it.
    pub fn eval(&self, x: &[f64]) -> EvalPoint {
        let p = self.runner.evaluate(x, false);
        self.classified.set(self.classified.get() + 1);
        let why = self.sweep.admissibility.violation(&p);
        self.log
            .borrow_mut()
            .push((p.values[0], p.j_mean, why.is_none()));
        self.points.borrow_mut().push(SearchPoint {
            values: p.values.clone(),
            j: p.j_mean,
            j_window: p.j_window,
            j_infinite: p.j_infinite,
            admissible: why.is_none(),
            violation: why.clone(),
            margins: p.margins.clone(),
            depth: Depth::Classified,
            gradient: super::result::named_gradient(
                &super::assemble::param_names(self.runner),
                &p.gradient,
            ),
            gradient_note: p.gradient_note,
            environments: super::environments::environment_rows(
                &p,
                Some(&self.sweep.admissibility),
            ),
        });
        if let Some(w) = why {
            self.reasons.borrow_mut().push((p.values[0], w));
        }
        self.evaluated.borrow_mut().push(p.clone());
        p
    }

    /// The objective at `x` ([`SearchCtx::eval`], then [`SearchCtx::objective`]).
    pub fn objective_at(&self, x: &[f64]) -> Option<f64> {
        self.objective(&self.eval(x))
    }

    /// How many candidates have been evaluated here (a mark for [`SearchCtx::best_since`]).
    pub fn mark(&self) -> usize {
        self.evaluated.borrow().len()
    }

    /// The best admissible candidate evaluated since `mark`, if it beats `than`.
    pub fn best_since(&self, mark: usize, than: &EvalPoint) -> Option<EvalPoint> {
        let evaluated = self.evaluated.borrow();
        self.best_of(&evaluated[mark.min(evaluated.len())..], than)
            .cloned()
    }

    /// The candidates evaluated here, in order.
    pub fn points(&self) -> Vec<SearchPoint> {
        self.points.borrow().clone()
    }

    /// Why first value `x` is not admissible, as far as known: the linear analysis (no
    /// simulation), then the reason recorded when it was evaluated.
    pub fn reason(&self, x: f64) -> Option<Violation> {
        let sa = self.runner.abscissa_at(&[x]);
        if let Some(v) = self.sweep.admissibility.linear_violation(sa) {
            return Some(v);
        }
        self.reasons
            .borrow()
            .iter()
            .find(|(v, _)| *v == x)
            .map(|(_, w)| w.clone())
    }

    /// Whether `p` is admissible (feasible, class kept).
    pub fn admissible(&self, p: &EvalPoint) -> bool {
        self.sweep.admissibility.ok(p)
    }

    /// The objective of an admissible point (mean J), `None` otherwise.
    pub fn objective(&self, p: &EvalPoint) -> Option<f64> {
        if self.admissible(p) { p.j_mean } else { None }
    }

    /// Whether the linearised loop at first-parameter value `x` is stable with the required
    /// decay rate (no simulation: a necessary condition of admissibility).
    pub fn stable(&self, x: f64) -> bool {
        let sa = self.runner.abscissa_at(&[x]);
        self.sweep.admissibility.decay_ok(sa)
    }

    /// A copy of the log.
    pub fn logged(&self) -> Vec<(f64, Option<f64>, bool)> {
        self.log.borrow().clone()
    }

    /// Candidates simulated so far (sweep included): every evaluation of the log, and each
    /// candidate the global search simulated once.
    pub fn evaluations(&self) -> usize {
        self.log.borrow().len() + self.simulated.get()
    }

    /// The best admissible point of `points` if it beats `than`.
    pub fn best_of<'p>(&self, points: &'p [EvalPoint], than: &EvalPoint) -> Option<&'p EvalPoint> {
        points
            .iter()
            .filter(|p| self.admissible(p))
            .min_by(|x, y| {
                x.j_mean
                    .partial_cmp(&y.j_mean)
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .filter(|c| c.j_mean < than.j_mean)
    }
}

/// What a search found.
#[derive(Debug, Clone, Default)]
pub struct SearchOutcome {
    /// A better admissible point than the sweep's best, if found.
    pub improved: Option<EvalPoint>,
    /// How the search ended.
    pub method: SearchMethod,
    /// The admissible interval bracketed around the start (one parameter).
    pub admissible_interval: Option<[f64; 2]>,
    /// What ends the interval on each side: the bounds or the violation just beyond it.
    pub interval_limits: [Option<IntervalLimit>; 2],
    /// The global phase's admissible regions (empty without it).
    pub regions: Vec<Region>,
    /// How the acceptable range judges its candidates.
    pub judge: Judge,
}

/// A magnitude search.
pub trait MagnitudeSearch {
    /// Searches from `start` (the best admissible sweep point).
    fn search(&self, ctx: &SearchCtx<'_, '_>, start: &EvalPoint) -> SearchOutcome;
}

pub use acceptable::{Judge, acceptable_range};
