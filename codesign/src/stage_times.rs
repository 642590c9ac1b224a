//! Where a run's time goes: the time spent in each stage, for the `timing` block of the result
//! document (`stage_*_s` keys, [`StageTimes::entries`]; docs/result-format.md).
//!
//! The work stages (simulate, margins, cost, gradient, fit) run inside parallel evaluations: their
//! times are summed over the worker threads, so with two threads they can add up to more than
//! the wall time. The driver stages (search, verify) are wall times and contain the work stages
//! of the evaluations they ask for.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// A stage whose time is kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StageClock {
    /// Simulating trials (cache misses only).
    Simulate,
    /// The linear analysis of a candidate loop: stability, margins, tail and window models, the
    /// search's margin screening of its candidates and the stability-boundary scan.
    Margins,
    /// The cost J of every trial (the exact window cost included).
    Cost,
    /// The exact gradient of J.
    Gradient,
    /// Template fitting and classification of the portraits (steps 1-2).
    Fit,
    /// The continuous magnitude search (wall time, its evaluations included).
    Search,
    /// Verification of the optimum (wall time, its re-simulations included).
    Verify,
}

impl StageClock {
    const ALL: [StageClock; 7] = [
        StageClock::Simulate,
        StageClock::Margins,
        StageClock::Cost,
        StageClock::Gradient,
        StageClock::Fit,
        StageClock::Search,
        StageClock::Verify,
    ];

    /// The key in `timing`.
    pub fn key(self) -> &'static str {
        match self {
            StageClock::Simulate => "stage_simulate_s",
            StageClock::Margins => "stage_margins_s",
            StageClock::Cost => "stage_cost_s",
            StageClock::Gradient => "stage_gradient_s",
            StageClock::Fit => "stage_fit_s",
            StageClock::Search => "stage_search_s",
            StageClock::Verify => "stage_verify_s",
        }
    }
}

/// Nanoseconds per stage, added to from any thread.
#[derive(Debug, Default)]
pub struct StageTimes {
    nanos: [AtomicU64; 7],
}

impl StageTimes {
    /// Runs `f`, adding its wall time to `stage`.
    pub fn time<T>(&self, stage: StageClock, f: impl FnOnce() -> T) -> T {
        let t0 = Instant::now();
        let out = f();
        let ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.nanos[stage as usize].fetch_add(ns, Ordering::Relaxed);
        out
    }

    /// Seconds spent in `stage` so far.
    pub fn seconds(&self, stage: StageClock) -> f64 {
        self.nanos[stage as usize].load(Ordering::Relaxed) as f64 * 1e-9
    }

    /// `(key, seconds)` of every stage, in the order of [`StageClock`].
    pub fn entries(&self) -> Vec<(&'static str, f64)> {
        StageClock::ALL
            .iter()
            .map(|&s| (s.key(), self.seconds(s)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_add_up_per_stage() {
        let t = StageTimes::default();
        let v = t.time(StageClock::Fit, || {
            std::thread::sleep(std::time::Duration::from_millis(3));
            7
        });
        assert_eq!(v, 7);
        t.time(StageClock::Fit, || {
            std::thread::sleep(std::time::Duration::from_millis(2))
        });
        assert!(
            t.seconds(StageClock::Fit) >= 0.005,
            "{}",
            t.seconds(StageClock::Fit)
        );
        assert_eq!(t.seconds(StageClock::Simulate), 0.0);
        let keys: Vec<&str> = t.entries().iter().map(|e| e.0).collect();
        assert_eq!(keys.len(), 7);
        assert!(
            keys.iter()
                .all(|k| k.starts_with("stage_") && k.ends_with("_s"))
        );
    }
}
