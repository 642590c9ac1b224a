//! [`MinimumJerk`]: a motion through waypoints, at rest at every one, each move the
//! minimum-jerk profile (Flash and Hogan, 1985; DESIGN.md "Tasks").
//!
//! Between consecutive waypoints `(t0, q0)` and `(t1, q1)`, with `s = (t - t0) / (t1 - t0)`:
//!
//! ```text
//! q   = q0 + (q1 - q0) (10 s^3 - 15 s^4 + 6 s^5)
//! qd  = (q1 - q0) (30 s^2 - 60 s^3 + 30 s^4) / (t1 - t0)
//! qdd = (q1 - q0) (60 s - 180 s^2 + 120 s^3) / (t1 - t0)^2
//! ```
//!
//! Velocity and acceleration vanish at every waypoint, so the pieces join C2 and the profile
//! holds still before the first waypoint and after the last. A periodic list starts at `t = 0`,
//! ends where it starts, and repeats with its last time as the period.

use serde::Serialize;

use super::{TaskError, Waypoints};

/// Minimum-jerk moves through waypoints (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinimumJerk {
    times: Vec<f64>,
    values: Vec<f64>,
    period: Option<f64>,
}

impl MinimumJerk {
    /// The profile through validated waypoints ([`Waypoints::new`]); `periodic` repeats it
    /// with the last time as the period.
    pub fn new(w: Waypoints, periodic: bool) -> Result<Self, TaskError> {
        if periodic {
            w.check_periodic()?;
        }
        let period = periodic.then(|| w.last_time());
        let (times, values) = w.into_parts();
        Ok(MinimumJerk {
            times,
            values,
            period,
        })
    }

    /// The waypoint times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The waypoint values.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The period of a periodic profile.
    pub fn period(&self) -> Option<f64> {
        self.period
    }

    /// `[q, qd, qdd]` at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let t = match self.period {
            Some(p) if !(0.0..p).contains(&t) => t.rem_euclid(p),
            _ => t,
        };
        let (x, y) = (&self.times, &self.values);
        let n = x.len();
        if t.is_nan() {
            return [f64::NAN; 3];
        }
        if t <= x[0] {
            return [y[0], 0.0, 0.0];
        }
        if t >= x[n - 1] {
            return [y[n - 1], 0.0, 0.0];
        }
        let i = x.partition_point(|&v| v <= t) - 1;
        let h = x[i + 1] - x[i];
        let dq = y[i + 1] - y[i];
        let s = (t - x[i]) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        [
            y[i] + dq * (10.0 * s3 - 15.0 * s2 * s2 + 6.0 * s3 * s2),
            dq * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / h,
            dq * (60.0 * s - 180.0 * s2 + 120.0 * s3) / (h * h),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(points: &[(f64, f64)], periodic: bool) -> MinimumJerk {
        MinimumJerk::new(Waypoints::new(points.to_vec()).unwrap(), periodic).unwrap()
    }

    #[test]
    fn closed_form_rest_at_waypoints_and_hold_outside() {
        let p = profile(&[(0.5, 0.0), (1.5, 0.8), (2.5, -0.4)], false);
        // half-way through the first move: q = q0 + dq / 2, qd = 30/16 dq / h, qdd = 0
        let [q, qd, qdd] = p.eval(1.0);
        assert!((q - 0.4).abs() < 1e-15 && (qd - 1.5).abs() < 1e-14 && qdd.abs() < 1e-14);
        // peak acceleration at s = (3 - sqrt 3) / 6: 10 sqrt(3) / 3 dq / h^2
        let s = (3.0 - 3f64.sqrt()) / 6.0;
        let [_, _, a] = p.eval(0.5 + s);
        assert!((a - 10.0 * 3f64.sqrt() / 3.0 * 0.8).abs() < 1e-12, "{a}");
        for t in [0.0, 0.5, 1.5, 2.5, 3.0] {
            let [_, qd, qdd] = p.eval(t);
            assert!(qd.abs() < 1e-15 && qdd.abs() < 1e-15, "{t}");
        }
        assert_eq!(p.eval(0.1)[0], 0.0);
        assert_eq!(p.eval(9.0)[0], -0.4);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let p = profile(&[(0.0, 0.1), (0.7, 1.0), (1.9, -0.3)], false);
        let h = 1e-6;
        for t in [0.05, 0.33, 0.69, 0.71, 1.2, 1.85] {
            let [q, qd, qdd] = p.eval(t);
            let (a, b) = (p.eval(t - h), p.eval(t + h));
            assert!(((b[0] - a[0]) / (2.0 * h) - qd).abs() < 1e-7 * qd.abs().max(1.0));
            assert!(((b[1] - a[1]) / (2.0 * h) - qdd).abs() < 1e-6 * qdd.abs().max(1.0));
            assert!(q.is_finite());
        }
    }

    #[test]
    fn periodic_repeats_with_the_last_time() {
        let p = profile(&[(0.0, 0.0), (0.4, 0.5), (1.0, 0.0)], true);
        assert_eq!(p.period(), Some(1.0));
        for t in [0.1, 0.45, 0.9] {
            let a = p.eval(t);
            for k in [1.0, 2.0, 7.0] {
                let b = p.eval(t + k);
                for d in 0..3 {
                    assert!((a[d] - b[d]).abs() < 1e-9 * a[d].abs().max(1.0), "{t} {k}");
                }
            }
        }
        let e = MinimumJerk::new(Waypoints::new(vec![(0.0, 0.0), (1.0, 0.3)]).unwrap(), true);
        assert!(matches!(e, Err(TaskError::NotClosed { .. })), "{e:?}");
        let e = MinimumJerk::new(Waypoints::new(vec![(0.2, 0.0), (1.0, 0.0)]).unwrap(), true);
        assert!(matches!(e, Err(TaskError::PeriodicStart { .. })), "{e:?}");
    }
}
