//! [`SplineProfile`]: a C2 cubic spline through waypoints or recorded samples
//! ([`solvers::interp::CubicSpline`]): natural ends, or periodic with the last time as the
//! period. A natural spline starts at `t = 0` and must reach the task's end (past its points it
//! would move on with its end slope; the task holds its last pose after its duration).

use serde::Serialize;
use solvers::interp::{CubicSpline, SplineEnds};

use super::{TaskError, Waypoints};

/// A C2 cubic spline reference (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SplineProfile {
    spline: CubicSpline,
}

impl SplineProfile {
    /// The spline through validated waypoints, for a task of `duration` seconds: periodic
    /// (starting at 0 and closed) or natural (from 0 to at least `duration`).
    pub fn new(w: Waypoints, periodic: bool, duration: f64) -> Result<Self, TaskError> {
        let first = w.times()[0];
        if periodic {
            w.check_periodic()?;
        } else {
            if first != 0.0 {
                return Err(TaskError::SplineStart { first });
            }
            if w.last_time() < duration * (1.0 - 1e-12) {
                return Err(TaskError::SplineTooShort {
                    last: w.last_time(),
                    duration,
                });
            }
        }
        let ends = if periodic {
            SplineEnds::Periodic
        } else {
            SplineEnds::Natural
        };
        let (x, y) = w.into_parts();
        let spline = CubicSpline::new(x, y, ends)?;
        Ok(SplineProfile { spline })
    }

    /// A profile of a spline built elsewhere (a recording's).
    pub fn from_spline(spline: CubicSpline) -> Self {
        SplineProfile { spline }
    }

    /// The spline.
    pub fn spline(&self) -> &CubicSpline {
        &self.spline
    }

    /// `[q, qd, qdd]` at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; 3] {
        self.spline.eval(t)
    }
}

impl Serialize for SplineProfile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("SplineProfile", 3)?;
        st.serialize_field("t", self.spline.x())?;
        st.serialize_field("q", self.spline.y())?;
        st.serialize_field("periodic", &self.spline.period().is_some())?;
        st.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(p: &[(f64, f64)]) -> Waypoints {
        Waypoints::new(p.to_vec()).unwrap()
    }

    #[test]
    fn natural_needs_the_whole_task_and_periodic_closes() {
        let s = SplineProfile::new(w(&[(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)]), false, 2.0).unwrap();
        assert!((s.eval(1.0)[0] - 1.0).abs() < 1e-15);
        let e = SplineProfile::new(w(&[(0.0, 0.0), (1.0, 1.0)]), false, 2.0).unwrap_err();
        assert!(matches!(e, TaskError::SplineTooShort { .. }), "{e:?}");
        let e = SplineProfile::new(w(&[(0.5, 0.0), (3.0, 1.0)]), false, 2.0).unwrap_err();
        assert!(matches!(e, TaskError::SplineStart { .. }), "{e:?}");
        let p = SplineProfile::new(w(&[(0.0, 0.0), (0.5, 1.0), (1.0, 0.0)]), true, 5.0).unwrap();
        let (a, b) = (p.eval(0.25), p.eval(3.25));
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[2] - b[2]).abs() < 1e-9);
        let e = SplineProfile::new(w(&[(0.0, 0.0), (1.0, 1.0)]), true, 5.0).unwrap_err();
        assert!(matches!(e, TaskError::NotClosed { .. }), "{e:?}");
    }
}
