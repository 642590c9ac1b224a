//! What a local search over a box minimises ([`LocalProblem`]): an objective that may refuse a
//! point (inadmissible) and may give its gradient, cheap smooth inequality constraints, and an
//! expensive invariant checked only at points a search is about to accept.

/// The objective at one admissible point.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// `f(x)`.
    pub value: f64,
    /// `grad f(x)` in the problem's coordinates, where the objective knows it (`None`: the
    /// search differentiates numerically, or does without).
    pub gradient: Option<Vec<f64>>,
}

impl Sample {
    /// A value without a gradient.
    pub fn value(value: f64) -> Self {
        Sample {
            value,
            gradient: None,
        }
    }
}

/// A local minimisation problem over a box `lo <= x <= hi`.
pub trait LocalProblem {
    /// The objective at `x`, or `None` where `x` is inadmissible (a constraint the smooth ones
    /// below do not model: a failed trial, a lost class).
    fn evaluate(&mut self, x: &[f64]) -> Option<Sample>;

    /// The gradient at `x`, a point [`LocalProblem::evaluate`] gave a [`Sample`] without one:
    /// for objectives whose gradient costs more than their value, formed only where a search
    /// reads it (the trust region: its start and its accepted points). Default: `None` (the
    /// search differentiates numerically, or does without).
    fn gradient(&mut self, _x: &[f64]) -> Option<Vec<f64>> {
        None
    }

    /// How many smooth constraints `c_j(x) <= 0` there are.
    fn n_constraints(&self) -> usize {
        0
    }

    /// The smooth constraints at `x` (`out.len() == n_constraints()`); cheap to evaluate,
    /// differentiated by forward differences.
    fn constraints(&mut self, _x: &[f64], _out: &mut [f64]) {}

    /// Whether `x`, a point the search is about to accept, keeps the invariant the objective
    /// does not check (expensive: called once per accepted step). A refusal steps back.
    fn accept(&mut self, _x: &[f64]) -> bool {
        true
    }
}

/// A [`LocalProblem`] from closures: an objective without gradients and `n` constraints.
pub struct FnProblem<F, C> {
    /// The objective.
    pub f: F,
    /// The constraints.
    pub cons: C,
    /// Their number.
    pub n: usize,
}

impl<F, C> LocalProblem for FnProblem<F, C>
where
    F: FnMut(&[f64]) -> Option<f64>,
    C: FnMut(&[f64], &mut [f64]),
{
    fn evaluate(&mut self, x: &[f64]) -> Option<Sample> {
        (self.f)(x).map(Sample::value)
    }

    fn n_constraints(&self) -> usize {
        self.n
    }

    fn constraints(&mut self, x: &[f64], out: &mut [f64]) {
        (self.cons)(x, out)
    }
}
