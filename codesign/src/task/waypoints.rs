//! [`Waypoints`]: a validated list of `(t, q)` points, the input of the waypoint profiles.

use super::TaskError;

/// At least two `(t, q)` points with finite values and times `>= 0` that increase strictly.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoints {
    times: Vec<f64>,
    values: Vec<f64>,
}

impl Waypoints {
    /// Checks and wraps the points.
    pub fn new(points: Vec<(f64, f64)>) -> Result<Self, TaskError> {
        if points.len() < 2 {
            return Err(TaskError::TooFewWaypoints { got: points.len() });
        }
        for (index, &(t, q)) in points.iter().enumerate() {
            if !(t.is_finite() && q.is_finite()) {
                return Err(TaskError::NonFiniteWaypoint { index });
            }
            if t < 0.0 {
                return Err(TaskError::NegativeTime { index, time: t });
            }
            if index > 0 && t <= points[index - 1].0 {
                return Err(TaskError::TimesNotIncreasing {
                    index,
                    time: t,
                    previous: points[index - 1].0,
                });
            }
        }
        let (times, values) = points.into_iter().unzip();
        Ok(Waypoints { times, values })
    }

    /// The times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The values.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The last time (the period of a periodic list).
    pub fn last_time(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// A periodic list starts at `t = 0` and ends where it starts.
    pub fn check_periodic(&self) -> Result<(), TaskError> {
        if self.times[0] != 0.0 {
            return Err(TaskError::PeriodicStart {
                first: self.times[0],
            });
        }
        let (first, last) = (self.values[0], self.values[self.values.len() - 1]);
        #[allow(clippy::float_cmp)]
        if first != last {
            return Err(TaskError::NotClosed { first, last });
        }
        Ok(())
    }

    /// The times and the values.
    pub fn into_parts(self) -> (Vec<f64>, Vec<f64>) {
        (self.times, self.values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_point() {
        assert!(matches!(
            Waypoints::new(vec![(0.0, 1.0)]),
            Err(TaskError::TooFewWaypoints { got: 1 })
        ));
        let e = Waypoints::new(vec![(0.0, 0.0), (1.0, 0.5), (1.0, 0.2)]).unwrap_err();
        assert!(
            matches!(e, TaskError::TimesNotIncreasing { index: 2, .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("must increase"), "{e}");
        assert!(matches!(
            Waypoints::new(vec![(-0.1, 0.0), (1.0, 0.5)]),
            Err(TaskError::NegativeTime { index: 0, .. })
        ));
        assert!(matches!(
            Waypoints::new(vec![(0.0, f64::NAN), (1.0, 0.5)]),
            Err(TaskError::NonFiniteWaypoint { index: 0 })
        ));
    }
}
