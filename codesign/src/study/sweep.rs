//! The sweep stage: the baseline and every grid point (the Cartesian product of the parameters'
//! grids) evaluated at once, and the admissibility rule the later stages judge candidates by.

use super::evaluate::{EvalPoint, StudyRunner};
use crate::fit::Family;

/// Admissible means: every trial of every disturbance succeeded, the linearised closed loop is
/// stable, and each disturbance's trial-averaged portrait has the baseline's class (step 5).
#[derive(Debug, Clone, PartialEq)]
pub struct Admissibility {
    /// The baseline's class per disturbance.
    pub classes: Vec<Option<Family>>,
}

impl Admissibility {
    /// Whether `p` is admissible.
    pub fn ok(&self, p: &EvalPoint) -> bool {
        p.feasible
            && p.j_mean.is_some()
            && self.class_kept(p)
            && p.per_disturbance.iter().all(|d| d.class.is_some())
    }

    /// Whether every disturbance's class equals the baseline's.
    pub fn class_kept(&self, p: &EvalPoint) -> bool {
        p.per_disturbance
            .iter()
            .zip(&self.classes)
            .all(|(d, c)| d.class == *c)
    }
}

/// The sweep stage's state.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The baseline (each parameter at 0, clamped into its bounds).
    pub baseline: EvalPoint,
    /// The grid points, in grid order.
    pub points: Vec<EvalPoint>,
    /// The rule, from the baseline's classes.
    pub admissibility: Admissibility,
}

impl Sweep {
    /// Runs the sweep.
    pub fn run(r: &StudyRunner<'_>) -> Sweep {
        let mut cands = vec![baseline_value(r)];
        cands.extend(grid(r));
        let mut evals = r.evaluate_many(&cands, true);
        let points = evals.split_off(1);
        let baseline = evals.pop().expect("baseline evaluated");
        let admissibility = Admissibility {
            classes: baseline.per_disturbance.iter().map(|d| d.class).collect(),
        };
        Sweep {
            baseline,
            points,
            admissibility,
        }
    }

    /// The baseline's mean J.
    pub fn j0(&self) -> Option<f64> {
        self.baseline.j_mean
    }

    /// The baseline and the grid points.
    pub fn all(&self) -> impl Iterator<Item = &EvalPoint> {
        std::iter::once(&self.baseline).chain(self.points.iter())
    }

    /// The best admissible point of the sweep (baseline included), by mean J.
    pub fn best(&self) -> Option<&EvalPoint> {
        let mut best: Option<&EvalPoint> = None;
        for p in self.all() {
            if self.admissibility.ok(p) && best.is_none_or(|b| p.j_mean < b.j_mean) {
                best = Some(p);
            }
        }
        best
    }
}

/// The baseline: every parameter at 0, clamped into its bounds.
pub fn baseline_value(r: &StudyRunner<'_>) -> Vec<f64> {
    r.study
        .params
        .iter()
        .map(|p| 0.0f64.clamp(p.bounds.0, p.bounds.1))
        .collect()
}

/// The Cartesian product of the parameters' grids, the last parameter fastest.
pub fn grid(r: &StudyRunner<'_>) -> Vec<Vec<f64>> {
    let mut grid: Vec<Vec<f64>> = vec![vec![]];
    for p in &r.study.params {
        grid = grid
            .iter()
            .flat_map(|g| {
                p.grid.iter().map(move |v| {
                    let mut x = g.clone();
                    x.push(*v);
                    x
                })
            })
            .collect();
    }
    grid
}
