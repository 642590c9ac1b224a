//! [`SearchMethod`]: how a study's optimum was found, with the search's statistics.

use std::fmt;
use std::str::FromStr;

use solvers::optim::ScalarStatus;

use crate::as_text::serde_as_text;

/// How the optimum was found (the document's `optimum.method`, as its text).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SearchMethod {
    /// The best admissible grid point (no continuous search ran): `grid`.
    #[default]
    Grid,
    /// Brent's method inside the admissible interval:
    /// `brent (converged, 8 evaluations)`.
    Brent {
        /// Why it stopped.
        status: ScalarStatus,
        /// Its evaluations.
        evals: usize,
    },
    /// The interval's end, where J falls towards it (a constraint is active there):
    /// `at the edge of the admissible interval (J falls towards it; constraint active)`.
    Edge,
    /// The several-parameter trust region with clarabel QP subproblems:
    /// `trust-region QP (clarabel): 7 steps, 8 QPs, 40 evaluations[, converged]`, or with the
    /// objective's own gradients `trust-region QP (clarabel, exact gradients): ...`.
    TrustRegion {
        /// Accepted steps.
        steps: usize,
        /// QP subproblems solved.
        qps: usize,
        /// Evaluations of the objective.
        evals: usize,
        /// Whether it converged (rather than ran out of budget).
        converged: bool,
        /// Whether it used the objective's gradients (else central differences).
        exact_gradients: bool,
    },
    /// A multi-component study: the trust region, then the compass search polishing its point
    /// along the class boundaries the QP cannot see (until a whole poll at the initial step,
    /// 2 % of each range, finds nothing better):
    /// `trust-region QP (...): ...; compass polish: 3 moves, 40 evaluations`.
    Polished {
        /// Accepted trust-region steps.
        steps: usize,
        /// QP subproblems solved.
        qps: usize,
        /// The trust region's evaluations.
        evals: usize,
        /// Whether the trust region converged.
        converged: bool,
        /// Whether it used the objective's gradients.
        exact_gradients: bool,
        /// The polish's moves.
        polish_moves: usize,
        /// The polish's evaluations.
        polish_evals: usize,
    },
    /// The derivative-free compass search (several parameters, a non-smooth objective):
    /// `compass search (derivative-free): 5 moves, 9 polls, 30 evaluations[, converged]`.
    Compass {
        /// Successful polls.
        moves: usize,
        /// Polls.
        polls: usize,
        /// Evaluations of the objective.
        evals: usize,
        /// Whether it converged (rather than ran out of budget).
        converged: bool,
    },
}

const EDGE: &str = "at the edge of the admissible interval (J falls towards it; constraint active)";
const TRUST: &str = "trust-region QP (clarabel): ";
const TRUST_EXACT: &str = "trust-region QP (clarabel, exact gradients): ";
const COMPASS: &str = "compass search (derivative-free): ";
const POLISH: &str = "; compass polish: ";

fn status_name(s: ScalarStatus) -> &'static str {
    match s {
        ScalarStatus::Converged => "converged",
        ScalarStatus::Budget => "budget",
        ScalarStatus::Degenerate => "degenerate",
    }
}

impl fmt::Display for SearchMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SearchMethod::Grid => write!(f, "grid"),
            SearchMethod::Brent { status, evals } => {
                write!(f, "brent ({}, {evals} evaluations)", status_name(status))
            }
            SearchMethod::Edge => write!(f, "{EDGE}"),
            SearchMethod::TrustRegion {
                steps,
                qps,
                evals,
                converged,
                exact_gradients,
            } => write!(
                f,
                "{}{steps} steps, {qps} QPs, {evals} evaluations{}",
                if exact_gradients { TRUST_EXACT } else { TRUST },
                if converged { ", converged" } else { "" }
            ),
            SearchMethod::Polished {
                steps,
                qps,
                evals,
                converged,
                exact_gradients,
                polish_moves,
                polish_evals,
            } => write!(
                f,
                "{}{POLISH}{polish_moves} moves, {polish_evals} evaluations",
                SearchMethod::TrustRegion {
                    steps,
                    qps,
                    evals,
                    converged,
                    exact_gradients
                }
            ),
            SearchMethod::Compass {
                moves,
                polls,
                evals,
                converged,
            } => write!(
                f,
                "{COMPASS}{moves} moves, {polls} polls, {evals} evaluations{}",
                if converged { ", converged" } else { "" }
            ),
        }
    }
}

/// Text that is no search method's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown search method {0:?}")]
pub struct UnknownMethod(pub String);

/// `"<n> <unit>"` -> n.
fn counted(part: Option<&str>, unit: &str) -> Option<usize> {
    part?.strip_suffix(unit)?.trim_end().parse().ok()
}

impl FromStr for SearchMethod {
    type Err = UnknownMethod;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || UnknownMethod(s.to_string());
        if s == "grid" {
            return Ok(SearchMethod::Grid);
        }
        if s == EDGE {
            return Ok(SearchMethod::Edge);
        }
        if let Some((tr, polish)) = s.split_once(POLISH) {
            let SearchMethod::TrustRegion {
                steps,
                qps,
                evals,
                converged,
                exact_gradients,
            } = tr.parse()?
            else {
                return Err(bad());
            };
            let (m, e) = polish.split_once(", ").ok_or_else(bad)?;
            return Ok(SearchMethod::Polished {
                steps,
                qps,
                evals,
                converged,
                exact_gradients,
                polish_moves: counted(Some(m), "moves").ok_or_else(bad)?,
                polish_evals: counted(Some(e), "evaluations").ok_or_else(bad)?,
            });
        }
        if let Some(inner) = s.strip_prefix("brent (").and_then(|r| r.strip_suffix(')')) {
            let (status, evals) = inner.split_once(", ").ok_or_else(bad)?;
            let status = [
                ScalarStatus::Converged,
                ScalarStatus::Budget,
                ScalarStatus::Degenerate,
            ]
            .into_iter()
            .find(|x| status_name(*x) == status)
            .ok_or_else(bad)?;
            let evals = counted(Some(evals), "evaluations").ok_or_else(bad)?;
            return Ok(SearchMethod::Brent { status, evals });
        }
        let (prefix, rest) = [TRUST, TRUST_EXACT, COMPASS]
            .into_iter()
            .find_map(|p| s.strip_prefix(p).map(|r| (p, r)))
            .ok_or_else(bad)?;
        let (rest, converged) = match rest.strip_suffix(", converged") {
            Some(r) => (r, true),
            None => (rest, false),
        };
        let mut parts = rest.split(", ");
        let units = if prefix == COMPASS {
            ["moves", "polls"]
        } else {
            ["steps", "QPs"]
        };
        let first = counted(parts.next(), units[0]).ok_or_else(bad)?;
        let second = counted(parts.next(), units[1]).ok_or_else(bad)?;
        let evals = counted(parts.next(), "evaluations").ok_or_else(bad)?;
        if parts.next().is_some() {
            return Err(bad());
        }
        Ok(if prefix == COMPASS {
            SearchMethod::Compass {
                moves: first,
                polls: second,
                evals,
                converged,
            }
        } else {
            SearchMethod::TrustRegion {
                steps: first,
                qps: second,
                evals,
                converged,
                exact_gradients: prefix == TRUST_EXACT,
            }
        })
    }
}

serde_as_text!(SearchMethod);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_write_the_documented_text_and_read_it_back() {
        let cases = [
            (SearchMethod::Grid, "grid"),
            (
                SearchMethod::Brent {
                    status: ScalarStatus::Converged,
                    evals: 8,
                },
                "brent (converged, 8 evaluations)",
            ),
            (
                SearchMethod::Brent {
                    status: ScalarStatus::Budget,
                    evals: 40,
                },
                "brent (budget, 40 evaluations)",
            ),
            (SearchMethod::Edge, EDGE),
            (
                SearchMethod::TrustRegion {
                    steps: 7,
                    qps: 8,
                    evals: 40,
                    converged: false,
                    exact_gradients: false,
                },
                "trust-region QP (clarabel): 7 steps, 8 QPs, 40 evaluations",
            ),
            (
                SearchMethod::TrustRegion {
                    steps: 0,
                    qps: 4,
                    evals: 4,
                    converged: true,
                    exact_gradients: false,
                },
                "trust-region QP (clarabel): 0 steps, 4 QPs, 4 evaluations, converged",
            ),
            (
                SearchMethod::TrustRegion {
                    steps: 3,
                    qps: 5,
                    evals: 6,
                    converged: true,
                    exact_gradients: true,
                },
                "trust-region QP (clarabel, exact gradients): 3 steps, 5 QPs, 6 evaluations, converged",
            ),
            (
                SearchMethod::Polished {
                    steps: 3,
                    qps: 5,
                    evals: 6,
                    converged: false,
                    exact_gradients: true,
                    polish_moves: 2,
                    polish_evals: 30,
                },
                "trust-region QP (clarabel, exact gradients): 3 steps, 5 QPs, 6 evaluations; compass polish: 2 moves, 30 evaluations",
            ),
            (
                SearchMethod::Compass {
                    moves: 5,
                    polls: 9,
                    evals: 30,
                    converged: false,
                },
                "compass search (derivative-free): 5 moves, 9 polls, 30 evaluations",
            ),
        ];
        for (m, text) in cases {
            assert_eq!(m.to_string(), text);
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(json, serde_json::to_string(text).unwrap());
            assert_eq!(serde_json::from_str::<SearchMethod>(&json).unwrap(), m);
        }
        for bad in [
            "brent",
            "brent (fast, 3 evaluations)",
            "trust-region QP (clarabel): 7 steps",
            "compass search (derivative-free): 5 moves, 9 QPs, 30 evaluations",
            "newton",
        ] {
            assert!(bad.parse::<SearchMethod>().is_err(), "{bad}");
        }
    }
}
