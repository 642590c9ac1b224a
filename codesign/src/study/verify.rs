//! The verification stage: the optimum re-checked by simulations the search never saw, so that
//! the check can fail.
//!
//! 1. **Re-simulation**: the optimum's own trials simulated again without the cache; J must
//!    agree with the search's to [`RESIM_TOL`] and the point stay admissible.
//! 2. **Out of sample**: the optimum and the baseline on fresh noise seeds (trial indices the
//!    search never used, [`OOS_FACTOR`] times as many); the optimum must stay admissible and
//!    beat the baseline there too. Without sensor noise every seed gives the same trial, so the
//!    re-simulation stands for it.
//! 3. **Second integration route**: the optimum's trials integrated another way (Dormand-Prince
//!    at tightened tolerances for continuous feedback, RK4 with twice the sub-steps, a 16x
//!    smaller step error, for sampled feedback); J must agree to [`ROUTE_TOL`].

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::Stage;
use super::evaluate::{EvalPoint, StudyRunner};
use super::simulate::TrialSet;
use super::summarise::TrialsOf;
use super::sweep::Sweep;
use crate::as_text::serde_as_text;
use crate::sim::Method;

/// Relative agreement of the re-simulated J with the search's.
pub const RESIM_TOL: f64 = 1e-9;
/// Relative agreement of J by the second integration route.
pub const ROUTE_TOL: f64 = 1e-3;
/// Out-of-sample trials per in-sample trial (noisy problems).
pub const OOS_FACTOR: usize = 2;
/// Tolerance factor of the second Dormand-Prince route.
pub const ROUTE_TIGHTEN: f64 = 1e-2;

/// Which trials the out-of-sample check ran (the document's `seeds`, as its text).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Seeds {
    /// Trial indices `n` to `(factor + 1) n` of each disturbance (`n` its trial count).
    Fresh {
        /// Out-of-sample trials per in-sample trial ([`OOS_FACTOR`]).
        factor: usize,
    },
    /// No sensor noise: every seed gives the same trial, so the re-simulation stands for it.
    Noiseless,
}

const NOISELESS: &str = "noiseless: every seed gives the same trial (the re-simulation)";

impl fmt::Display for Seeds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Seeds::Fresh { factor } => write!(
                f,
                "trial indices n to {}n of each disturbance (n = its trial count)",
                factor + 1
            ),
            Seeds::Noiseless => f.write_str(NOISELESS),
        }
    }
}

impl FromStr for Seeds {
    type Err = UnknownCheck;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == NOISELESS {
            return Ok(Seeds::Noiseless);
        }
        s.strip_prefix("trial indices n to ")
            .and_then(|r| r.strip_suffix("n of each disturbance (n = its trial count)"))
            .and_then(|k| k.parse::<usize>().ok())
            .filter(|k| *k >= 1)
            .map(|k| Seeds::Fresh { factor: k - 1 })
            .ok_or_else(|| UnknownCheck(s.to_string()))
    }
}

serde_as_text!(Seeds);

/// The second integration route (the document's `route`, as its text).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Route {
    /// Dormand-Prince at this relative tolerance: `dopri5, rtol 1e-10`.
    Dopri5 {
        /// The tightened tolerance.
        rtol: f64,
    },
    /// RK4 with this many sub-steps per output step (sampled feedback):
    /// `rk4, 2 sub-steps per output step`.
    Rk4 {
        /// Sub-steps.
        substeps: usize,
    },
}

impl fmt::Display for Route {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Route::Dopri5 { rtol } => write!(f, "dopri5, rtol {rtol:e}"),
            Route::Rk4 { substeps } => write!(f, "rk4, {substeps} sub-steps per output step"),
        }
    }
}

impl FromStr for Route {
    type Err = UnknownCheck;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || UnknownCheck(s.to_string());
        if let Some(r) = s.strip_prefix("dopri5, rtol ") {
            return r
                .parse()
                .map(|rtol| Route::Dopri5 { rtol })
                .map_err(|_| bad());
        }
        s.strip_prefix("rk4, ")
            .and_then(|r| r.strip_suffix(" sub-steps per output step"))
            .and_then(|n| n.parse().ok())
            .map(|substeps| Route::Rk4 { substeps })
            .ok_or_else(bad)
    }
}

serde_as_text!(Route);

/// A verification check that failed (the document's `failures`, as text).
#[derive(Debug, Clone, PartialEq)]
pub enum CheckFailure {
    /// The re-simulated optimum is not admissible.
    ResimulatedInadmissible,
    /// The re-simulated J differs from the search's by more than [`RESIM_TOL`].
    Resimulated {
        /// J re-simulated (`None`: a trial failed).
        j: Option<f64>,
        /// J the search had.
        search: Option<f64>,
    },
    /// Out of sample, the optimum is not admissible.
    OutOfSampleInadmissible,
    /// Out of sample, the optimum does not beat the baseline.
    OutOfSampleWorse {
        /// The optimum's J there.
        j: Option<f64>,
        /// The baseline's.
        baseline: Option<f64>,
    },
    /// By the second integration route J differs by more than [`ROUTE_TOL`].
    Route {
        /// The route.
        route: Route,
        /// J by that route.
        j: Option<f64>,
        /// J the search had.
        search: Option<f64>,
    },
    /// A failure read back from a result document, as its text.
    Recorded(String),
}

impl fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CheckFailure::ResimulatedInadmissible => {
                f.write_str("the optimum re-simulated is not admissible")
            }
            CheckFailure::Resimulated { j, search } => write!(
                f,
                "the optimum re-simulated gives J = {}, the search had {}",
                show(*j),
                show(*search)
            ),
            CheckFailure::OutOfSampleInadmissible => {
                f.write_str("out of sample, the optimum is not admissible")
            }
            CheckFailure::OutOfSampleWorse { j, baseline } => write!(
                f,
                "out of sample, the optimum's J = {} does not beat the baseline's {}",
                show(*j),
                show(*baseline)
            ),
            CheckFailure::Route { route, j, search } => write!(
                f,
                "by the second route ({route}) J = {}, the search had {}",
                show(*j),
                show(*search)
            ),
            CheckFailure::Recorded(s) => f.write_str(s),
        }
    }
}

impl FromStr for CheckFailure {
    type Err = std::convert::Infallible;

    /// A failure read back from a document: [`CheckFailure::Recorded`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(CheckFailure::Recorded(s.to_string()))
    }
}

serde_as_text!(CheckFailure);

/// Text that is no seed set's or route's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown verification text {0:?}")]
pub struct UnknownCheck(pub String);

/// The out-of-sample check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutOfSample {
    /// Trials per candidate.
    pub trials: usize,
    /// Which seeds.
    pub seeds: Seeds,
    /// Mean J of the optimum on them (`null`: a trial failed).
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// Mean J of the baseline on them.
    #[serde(rename = "J_baseline")]
    pub j_baseline: Option<f64>,
    /// `J - J_in_sample` of the optimum.
    pub difference: Option<f64>,
    /// The optimum stays admissible (every trial feasible, class kept).
    pub admissible: bool,
}

/// The second-route check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteCheck {
    /// The route.
    pub route: Route,
    /// Mean J by that route.
    #[serde(rename = "J")]
    pub j: Option<f64>,
    /// `|J_route - J| / |J|`.
    pub rel_diff: Option<f64>,
}

/// The verification stage's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    /// Every check passed.
    pub verified: bool,
    /// The checks that failed (empty when verified).
    pub failures: Vec<CheckFailure>,
    /// Mean J of the optimum re-simulated without the cache (same seeds).
    #[serde(rename = "J_resimulated")]
    pub j_resimulated: Option<f64>,
    /// Its relative difference from the search's J.
    pub resimulation_rel_diff: Option<f64>,
    /// On fresh seeds.
    pub out_of_sample: OutOfSample,
    /// By the second integration route.
    pub integration: RouteCheck,
}

/// A J for a message: the number, or N/A.
fn show(j: Option<f64>) -> String {
    j.map_or_else(|| "N/A (a trial failed)".into(), |v| format!("{v}"))
}

fn rel(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a - b).abs() / b.abs().max(f64::MIN_POSITIVE)),
        _ => None,
    }
}

/// How far a fresh simulation is judged.
#[derive(Clone, Copy)]
enum Depth<'e> {
    /// Costs, portraits, fits and classes.
    Full,
    /// Costs only (an integration-route check compares J).
    Costs,
    /// As `Full`, but where the fresh trials equal the cached ones bit for bit, the classes are
    /// those of this evaluation (a classification is a function of the trials), and only the
    /// costs are recomputed.
    SameTrials(&'e EvalPoint),
}

/// Summarises fresh trials of `p` (or the reason they could not be run).
fn judge(
    r: &StudyRunner<'_>,
    p: &[f64],
    set: &TrialSet,
    route: Option<(Method, f64)>,
    depth: Depth<'_>,
) -> EvalPoint {
    if r.has_environments() {
        let pts = r
            .environment_runners()
            .iter()
            .enumerate()
            .map(|(i, er)| {
                let d = match depth {
                    Depth::SameTrials(known) => known
                        .environments
                        .get(i)
                        .map_or(Depth::Full, Depth::SameTrials),
                    other => other,
                };
                judge(er, p, set, route, d)
            })
            .collect();
        return r.combine(pts);
    }
    let Some(c) = r.controller_for(p) else {
        return r.evaluate(p, false);
    };
    let sims = r.simulator().simulate_fresh(p, &c, set, route);
    let trials = match &sims {
        Ok(v) => Ok(v.as_slice()),
        Err(e) => Err(super::outcome::SetupFailure::Study(e.clone())),
    };
    let of = TrialsOf::new(&c, &set.jobs, trials);
    // the verification reads J, the classes and the margins: never a gradient
    match depth {
        Depth::Full => r.summarise_without_gradient(p, &of, false, r.until),
        Depth::Costs => r.summarise_without_gradient(p, &of, false, Stage::Simulate),
        Depth::SameTrials(known) => {
            let cached = r.simulator().simulate_many(&[p.to_vec()], &c).pop();
            let same = match (&sims, cached) {
                (Ok(fresh), Some(Ok(old))) => **fresh == **old,
                _ => false,
            };
            if !same {
                return r.summarise_without_gradient(p, &of, false, r.until);
            }
            let mut pt = r.summarise_without_gradient(p, &of, false, Stage::Portrait);
            for (d, k) in pt.per_disturbance.iter_mut().zip(&known.per_disturbance) {
                d.class = k.class;
            }
            pt.class = known.class;
            pt.classification = known.classification.clone();
            pt.classifications = known.classifications.clone();
            pt
        }
    }
}

/// The second route: its method, tolerance factor and description.
fn second_route(r: &StudyRunner<'_>) -> (Method, f64, Route) {
    let s = &r.problem.sim;
    if r.problem.controller.sample_period.is_some() {
        let substeps = (s.substeps * 2).min(crate::sim::SimSettings::MAX_SUBSTEPS);
        (Method::Rk4, 1.0, Route::Rk4 { substeps })
    } else {
        let rtol = (s.rtol * ROUTE_TIGHTEN).max(1e-13);
        (Method::Dopri5, ROUTE_TIGHTEN, Route::Dopri5 { rtol })
    }
}

/// Verifies `optimum` (a point the search evaluated) against the sweep's baseline.
pub fn verify(r: &StudyRunner<'_>, sweep: &Sweep, optimum: &EvalPoint) -> Verification {
    let adm = &sweep.admissibility;
    let x = &optimum.values;
    let in_set = TrialSet::in_sample(&r.adapted());
    let mut failures = Vec::new();
    // 1. re-simulation without the cache
    let again = judge(r, x, &in_set, None, Depth::SameTrials(optimum));
    let resim_diff = rel(again.j_mean, optimum.j_mean);
    if !adm.ok(&again) {
        failures.push(CheckFailure::ResimulatedInadmissible);
    } else if !resim_diff.is_some_and(|d| d <= RESIM_TOL) {
        failures.push(CheckFailure::Resimulated {
            j: again.j_mean,
            search: optimum.j_mean,
        });
    }
    // 2. out of sample
    let noisy = !r.problem.noise.is_noiseless();
    let (oos, seeds) = if noisy {
        (
            TrialSet::out_of_sample(&r.adapted(), OOS_FACTOR),
            Seeds::Fresh { factor: OOS_FACTOR },
        )
    } else {
        (in_set.clone(), Seeds::Noiseless)
    };
    let (opt_oos, base_oos) = if noisy {
        let o = judge(r, x, &oos, None, Depth::Full);
        let b = judge(r, &sweep.baseline.values, &oos, None, Depth::Costs);
        (o, b.j_mean)
    } else {
        (again.clone(), sweep.baseline.j_mean)
    };
    let is_baseline = *x == sweep.baseline.values;
    let beats = match (opt_oos.j_mean, base_oos) {
        (Some(j), Some(b)) => j < b || (is_baseline && j <= b),
        _ => false,
    };
    if !adm.ok(&opt_oos) {
        failures.push(CheckFailure::OutOfSampleInadmissible);
    } else if !beats {
        failures.push(CheckFailure::OutOfSampleWorse {
            j: opt_oos.j_mean,
            baseline: base_oos,
        });
    }
    // 3. second integration route
    let (method, tighten, route) = second_route(r);
    let by_route = judge(r, x, &in_set, Some((method, tighten)), Depth::Costs);
    let route_diff = rel(by_route.j_mean, optimum.j_mean);
    if !route_diff.is_some_and(|d| d <= ROUTE_TOL) {
        failures.push(CheckFailure::Route {
            route,
            j: by_route.j_mean,
            search: optimum.j_mean,
        });
    }
    Verification {
        verified: failures.is_empty(),
        failures,
        j_resimulated: again.j_mean,
        resimulation_rel_diff: resim_diff,
        out_of_sample: OutOfSample {
            trials: oos.jobs.len(),
            seeds,
            j: opt_oos.j_mean,
            j_baseline: base_oos,
            difference: match (opt_oos.j_mean, optimum.j_mean) {
                (Some(a), Some(b)) => Some(a - b),
                _ => None,
            },
            admissible: adm.ok(&opt_oos),
        },
        integration: RouteCheck {
            route,
            j: by_route.j_mean,
            rel_diff: route_diff,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cache::SimCache;
    use crate::problem::{DEFAULT_PROBLEM, Problem, Source};

    fn paper() -> Problem {
        let src = Source {
            name: "embedded",
            text: DEFAULT_PROBLEM,
        };
        Problem::from_source(&src, "paper", None).unwrap()
    }

    #[test]
    fn seeds_routes_and_failures_write_their_documented_text() {
        let cases: [(Seeds, &str); 2] = [
            (
                Seeds::Noiseless,
                "noiseless: every seed gives the same trial (the re-simulation)",
            ),
            (
                Seeds::Fresh { factor: 2 },
                "trial indices n to 3n of each disturbance (n = its trial count)",
            ),
        ];
        for (s, text) in cases {
            assert_eq!(s.to_string(), text);
            assert_eq!(text.parse::<Seeds>().unwrap(), s);
        }
        let routes = [
            (Route::Dopri5 { rtol: 1e-10 }, "dopri5, rtol 1e-10"),
            (
                Route::Rk4 { substeps: 2 },
                "rk4, 2 sub-steps per output step",
            ),
        ];
        for (r, text) in routes {
            let json = serde_json::to_string(&r).unwrap();
            assert_eq!(json, format!("\"{text}\""));
            assert_eq!(serde_json::from_str::<Route>(&json).unwrap(), r);
        }
        assert!("euler".parse::<Route>().is_err() && "trial indices".parse::<Seeds>().is_err());
        let f = CheckFailure::Route {
            route: Route::Rk4 { substeps: 4 },
            j: Some(1.5),
            search: None,
        };
        assert_eq!(
            f.to_string(),
            "by the second route (rk4, 4 sub-steps per output step) J = 1.5, the search had N/A (a trial failed)"
        );
    }

    #[test]
    fn a_true_optimum_verifies_and_a_perturbed_one_does_not() {
        let prob = paper();
        let cache = SimCache::new(None);
        let r = StudyRunner::new(&prob, 0, &cache);
        let sweep = Sweep::run(&r);
        let best = sweep.best().unwrap().clone();
        assert!(best.values[0] > 0.0);
        let v = verify(&r, &sweep, &best);
        assert!(v.verified, "{v:?}");
        // the same point claimed with a J 1 % lower than its trials give
        let mut claimed = best.clone();
        claimed.j_mean = claimed.j_mean.map(|j| 0.99 * j);
        let v = verify(&r, &sweep, &claimed);
        assert!(!v.verified);
        assert!(
            v.failures
                .iter()
                .any(|f| matches!(f, CheckFailure::Resimulated { .. })),
            "{v:?}"
        );
        assert!(
            v.failures
                .iter()
                .any(|f| matches!(f, CheckFailure::Route { .. })),
            "{v:?}"
        );
        // a claimed point whose trials fail (k beyond the stability boundary near 17.5)
        let mut unstable = r.evaluate(&[25.0], false);
        unstable.j_mean = best.j_mean;
        let v = verify(&r, &sweep, &unstable);
        assert!(
            !v.verified
                && v.failures
                    .iter()
                    .any(|f| matches!(f, CheckFailure::ResimulatedInadmissible)),
            "{v:?}"
        );
    }
}
