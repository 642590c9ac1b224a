//! The linear analysis of one candidate's closed loop: spectral abscissa (stability), margins
//! ([`crate::control::margins`]) and the infinite-horizon tail model ([`crate::cost::Tail`]),
//! all from the adapted linearisation `x' = A x + B u + c0` and the controller
//! `u = u* - K (x - x*)`. Computed once per candidate (the tail's `P` is shared by its trials).
//!
//! The closed loop's stability and margins (its eigenvalues, the open loop's, the frequency
//! sweep) are memoised by the loop's matrices ([`loop_verdict`]): the search judges a candidate
//! by them before simulating it ([`crate::study::evaluate::StudyRunner::margins_at`]) and the
//! summary of its trials needs them again; the memo returns the very value computed the first
//! time, so results do not depend on it.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, DVector};
use solvers::riccati::{LyapunovOperator, lyapunov, stein};

use crate::control::margins::{margins_given, margins_of_open_loops, open_loops};
use crate::control::{Controller, LoopStability, Margins, SampledLoop, loop_stability};
use crate::cost::{LinearLoop, Tail, TailKind, TailRefusal, WindowModel};
use crate::problem::Problem;

/// The analysis.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Spectral abscissa of the closed loop (continuous-equivalent for sampled control).
    pub spectral_abscissa: f64,
    /// Margins.
    pub margins: Margins,
    /// The tail model, or why there is none (unstable, a steady state with a nonzero cost
    /// rate).
    pub tail: Result<Tail, TailRefusal>,
    /// The exact window-cost model of a linear loop (`None` for a nonlinear loop, whose trials
    /// carry their integrated cost).
    pub window: Option<WindowModel>,
    /// The Lyapunov operator of a stable continuous closed loop `A - B K` (its real Schur form),
    /// factored once for the tail's `P` and shared with the tail gradient.
    pub lyapunov: Option<LyapunovOperator>,
}

impl Analysis {
    /// For a candidate whose loop cannot be formed.
    pub fn unavailable() -> Self {
        Analysis {
            spectral_abscissa: f64::INFINITY,
            margins: Margins {
                decay_rate: f64::NEG_INFINITY,
                gain_margin_db: crate::control::MarginValue(solvers::margins::Margin::Undefined),
                phase_margin_deg: crate::control::MarginValue(solvers::margins::Margin::Undefined),
                delay_margin_s: crate::control::MarginValue(solvers::margins::Margin::Undefined),
                channels: Vec::new(),
            },
            tail: Err(TailRefusal::NoLoop),
            window: None,
            lyapunov: None,
        }
    }
}

/// The adapted linearisation of a candidate: `x' = A x + B u + c0 + E tau`.
#[derive(Debug, Clone)]
pub struct LinearParts {
    /// `A`.
    pub a: DMatrix<f64>,
    /// `B`.
    pub b: DMatrix<f64>,
    /// `E`.
    pub e: DMatrix<f64>,
    /// `c0`.
    pub c0: Vec<f64>,
}

/// A closed loop's stability and margins.
#[derive(Debug, Clone)]
pub struct LoopVerdict {
    /// The stability (eigenvalues, the sampled loop).
    pub stability: LoopStability,
    /// The margins.
    pub margins: Margins,
}

/// One memoised verdict and the loop it is of.
struct MemoEntry {
    /// [`fingerprint`] of the loop: entries of another fingerprint are not compared entry by
    /// entry (the loops of a study's candidates differ in a few entries of `A`, often its
    /// last).
    print: u64,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    k: DMatrix<f64>,
    period: Option<u64>,
    verdict: Arc<LoopVerdict>,
}

impl MemoEntry {
    fn is_of(
        &self,
        print: u64,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        k: &DMatrix<f64>,
        period: Option<u64>,
    ) -> bool {
        self.print == print && self.period == period && self.k == *k && self.b == *b && self.a == *a
    }
}

/// A hash of the loop's matrices (their shapes and bits; FNV-1a over 64-bit words): equal
/// loops have equal fingerprints.
fn fingerprint(a: &DMatrix<f64>, b: &DMatrix<f64>, k: &DMatrix<f64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for m in [a, b, k] {
        for w in [m.nrows() as u64, m.ncols() as u64]
            .into_iter()
            .chain(m.iter().map(|v| v.to_bits()))
        {
            h = (h ^ w).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// Verdicts kept (the most recent first judged; a study's search revisits the last few
/// candidates).
const MEMO_ENTRIES: usize = 16;

static MEMO: Mutex<VecDeque<MemoEntry>> = Mutex::new(VecDeque::new());

fn memo() -> std::sync::MutexGuard<'static, VecDeque<MemoEntry>> {
    // a panic elsewhere cannot leave an entry half-written: push and pop are whole
    MEMO.lock().unwrap_or_else(|e| e.into_inner())
}

/// The memoised verdict of the loop `(a, b, k, period)`, if it was judged recently.
fn memoised(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    k: &DMatrix<f64>,
    period: Option<f64>,
) -> Option<Arc<LoopVerdict>> {
    let period = period.map(f64::to_bits);
    let print = fingerprint(a, b, k);
    memo()
        .iter()
        .find(|e| e.is_of(print, a, b, k, period))
        .map(|e| e.verdict.clone())
}

/// From this many states on, a continuous loop's open loops are formed side by side with its
/// closed loop's eigenvalues ([`loop_verdict`]).
const PARALLEL_VERDICT_MIN_STATES: usize = 64;

/// The stability and margins of `x' = A x + B u` under `c` (`None` where the sampled loop's
/// discretisation fails), memoised by `(A, B, K, period)` (see the module docs).
pub fn loop_verdict(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &Controller,
) -> Option<Arc<LoopVerdict>> {
    let k = &c.k;
    if let Some(v) = memoised(a, b, k, c.sample_period) {
        return Some(v);
    }
    let (st, margins) = match c.sample_period {
        // a large continuous loop: its open loops (eigenvalues, Hessenberg forms) side by side
        // with the closed loop's eigenvalues; the same values as computed one after the other
        None if a.nrows() >= PARALLEL_VERDICT_MIN_STATES => {
            let (st, opens) = rayon::join(|| loop_stability(a, b, k, None), || open_loops(a, b, k));
            let st = st.ok()?;
            let sa = st.spectral_abscissa;
            let margins = margins_of_open_loops(b.ncols(), &opens, None, sa, &st.eigenvalues);
            (st, margins)
        }
        _ => {
            let st = loop_stability(a, b, k, c.sample_period).ok()?;
            let sa = st.spectral_abscissa;
            let margins = match &st.sampled {
                None => margins_given(a, b, k, None, sa, &st.eigenvalues),
                Some(s) => margins_given(&s.ad, &s.bd, k, Some(s.period), sa, &st.eigenvalues),
            };
            (st, margins)
        }
    };
    let verdict = Arc::new(LoopVerdict {
        stability: st,
        margins,
    });
    let mut m = memo();
    if m.len() >= MEMO_ENTRIES {
        m.pop_front();
    }
    m.push_back(MemoEntry {
        print: fingerprint(a, b, k),
        a: a.clone(),
        b: b.clone(),
        k: k.clone(),
        period: c.sample_period.map(f64::to_bits),
        verdict: verdict.clone(),
    });
    Some(verdict)
}

/// The spectral abscissa of the loop under `c` ([`loop_stability`]), from the memo where the
/// loop was judged; `+inf` where it cannot be formed. Not memoised itself: a stability scan's
/// points are not judged again.
pub fn spectral_abscissa(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &Controller) -> f64 {
    if let Some(v) = memoised(a, b, &c.k, c.sample_period) {
        return v.stability.spectral_abscissa;
    }
    loop_stability(a, b, &c.k, c.sample_period).map_or(f64::INFINITY, |s| s.spectral_abscissa)
}

/// Analyses the loop `(a, b, c0)` under controller `c`; `linear` says whether the plant and
/// components are linear (an exact tail) or not (a linearised one).
pub fn analyse(prob: &Problem, lin: &LinearParts, c: &Controller, linear: bool) -> Analysis {
    let (a, b, c0) = (&lin.a, &lin.b, lin.c0.as_slice());
    let k = &c.k;
    let Some(v) = loop_verdict(a, b, c) else {
        return Analysis::unavailable();
    };
    let st = &v.stability;
    let sa = st.spectral_abscissa;
    let m = v.margins.clone();
    let stable = sa < 0.0;
    let lyapunov = (stable && st.sampled.is_none())
        .then(|| LyapunovOperator::continuous(&(a - b * k)).ok())
        .flatten();
    let tail = if stable {
        let sampled = st.sampled.as_ref();
        tail(prob, a, b, c0, c, sampled, lyapunov.as_ref(), linear)
    } else {
        Err(TailRefusal::Unstable {
            spectral_abscissa: sa,
        })
    };
    let window = linear.then(|| window_model(prob, lin, c)).flatten();
    Analysis {
        spectral_abscissa: sa,
        margins: m,
        tail,
        window,
        lyapunov,
    }
}

/// The exact window-cost model of the linear loop `lin` under `c` (`None` where its matrix
/// exponentials fail).
pub fn window_model(prob: &Problem, lin: &LinearParts, c: &Controller) -> Option<WindowModel> {
    let lp = LinearLoop {
        a: &lin.a,
        b: &lin.b,
        e: &lin.e,
        pushed: &prob.pushed,
        c0: &lin.c0,
        k: &c.k,
        x_ref: &c.x_ref,
        u_ref: &c.u_ref,
        sampled: c.sample_period.is_some(),
    };
    WindowModel::new(&lp, &prob.cost.weights(), prob.sim.dt).ok()
}

/// `P` and the steady state of the closed loop; `None` where the steady state has a nonzero
/// cost rate (its infinite-horizon cost diverges). `op`, where given, is the continuous loop's
/// Lyapunov operator (the same Schur form [`lyapunov`] would compute).
#[allow(clippy::too_many_arguments)]
fn tail(
    prob: &Problem,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c0: &[f64],
    c: &Controller,
    sampled: Option<&SampledLoop>,
    op: Option<&LyapunovOperator>,
    linear: bool,
) -> Result<Tail, TailRefusal> {
    let cost = &prob.cost;
    let k = &c.k;
    let n = a.nrows();
    let acl = a - b * k;
    // steady state: Acl x + c0 + B (u* + K x*) = 0
    let xr = DVector::from_column_slice(&c.x_ref);
    let ur = DVector::from_column_slice(&c.u_ref);
    let d = DVector::from_column_slice(c0) + b * (&ur + k * &xr);
    let x_ss = acl
        .clone()
        .lu()
        .solve(&(-d))
        .ok_or(TailRefusal::NoSteadyState)?;
    let e_ss = &x_ss - DVector::from_column_slice(&cost.reference);
    let u_ss = &ur - k * (&x_ss - &xr);
    let rate = (e_ss.transpose() * &cost.gamma_x * &e_ss)[(0, 0)]
        + (u_ss.transpose() * &cost.gamma_u * &u_ss)[(0, 0)];
    let scale = cost.gamma_x.amax().max(cost.gamma_u.amax()).max(1.0);
    if rate.is_nan() || rate.abs() > 1e-12 * scale {
        return Err(TailRefusal::CostRate { rate });
    }
    let p = match sampled {
        None => {
            let q = &cost.gamma_x + k.transpose() * &cost.gamma_u * k;
            match op {
                Some(op) => op.solve(&q),
                None => lyapunov(&acl, &q),
            }
            .map_err(TailRefusal::Lyapunov)?
        }
        Some(SampledLoop { phi, period, .. }) => {
            let wd = solvers::ode::van_loan_cost(a, b, &cost.gamma_x, &cost.gamma_u, *period)
                .map_err(TailRefusal::HoldCost)?;
            let m = b.ncols();
            let mut t = DMatrix::zeros(n + m, n);
            t.view_mut((0, 0), (n, n)).fill_with_identity();
            t.view_mut((n, 0), (m, n)).copy_from(&(-k));
            let w = t.transpose() * wd * &t;
            stein(phi, &w).map_err(TailRefusal::Lyapunov)?
        }
    };
    let p = (&p + p.transpose()) * 0.5;
    Ok(Tail {
        p,
        x_ss: x_ss.iter().copied().collect(),
        kind: if linear {
            TailKind::Exact
        } else {
            TailKind::Linearised
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ControllerOrigin;
    use solvers::test_models::paper;

    fn controller(k: DMatrix<f64>, period: Option<f64>) -> Controller {
        let n = k.ncols();
        Controller::new(
            k,
            vec![0.0; n],
            vec![0.0],
            None,
            period,
            ControllerOrigin::Given,
        )
        .unwrap()
    }

    #[test]
    fn the_memoised_verdict_is_the_one_computed_directly() {
        let (a, b) = (paper::a(), paper::b());
        // a gain of its own (not another test's), continuous and sampled
        let k = DMatrix::from_row_slice(1, 4, &[-3.1, -1.7, 0.9, 0.37]);
        for period in [None, Some(0.05)] {
            let c = controller(k.clone(), period);
            let first = loop_verdict(&a, &b, &c).unwrap();
            let st = loop_stability(&a, &b, &k, period).unwrap();
            assert_eq!(first.stability, st);
            let m = match &st.sampled {
                None => margins_given(&a, &b, &k, None, st.spectral_abscissa, &st.eigenvalues),
                Some(s) => margins_given(
                    &s.ad,
                    &s.bd,
                    &k,
                    period,
                    st.spectral_abscissa,
                    &st.eigenvalues,
                ),
            };
            assert_eq!(first.margins, m);
            // judged again: the memo's value itself
            let again = loop_verdict(&a, &b, &c).unwrap();
            assert!(Arc::ptr_eq(&first, &again));
            assert_eq!(spectral_abscissa(&a, &b, &c), st.spectral_abscissa);
        }
        // another gain is another loop
        let other = controller(&k * 1.01, None);
        let v = loop_verdict(&a, &b, &other).unwrap();
        let st = loop_stability(&a, &b, &other.k, None).unwrap();
        assert_eq!(v.stability.spectral_abscissa, st.spectral_abscissa);
    }
}
