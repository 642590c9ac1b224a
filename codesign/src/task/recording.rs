//! References from a recording ([`crate::data`]: delimited text, MATLAB v5, ROS 2 bags): one
//! column per joint, read, prepared (repeated samples merged; an angle in degrees, by its unit or
//! name, converted to radians) and put through a C2 cubic spline ([`SplineProfile`]).
//!
//! The task's clock starts at the record's first sample (a logger's time that starts at
//! several seconds is shifted to 0). A record must last the whole task; with `periodic` it is
//! one period instead (its duration the period) and must end where it starts: a gap of at most
//! 5 % of its range is closed by moving both ends to their mean, a larger one is an error.
//!
//! In a ROS 2 bag every joint of a `sensor_msgs/msg/JointState` topic is a record of its own:
//! there the column names the bag's joint, and its position is the reference.

use std::path::Path;

use solvers::interp::{CubicSpline, SplineEnds};

use super::{SplineProfile, TaskError};
use crate::data::{
    AngleUnit, ColumnRef, Format, PrepareSettings, ReadOptions, Recording, Selection, prepare, read,
};

/// Largest gap between a periodic record's ends that is closed, as a fraction of its range.
pub const MAX_CLOSING_GAP: f64 = 0.05;

/// What to read from a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordColumns {
    /// The time column (default: the readers' detection, e.g. `t` or `time`).
    pub time: Option<ColumnRef>,
    /// ROS 2 bags: the JointState topic (default `/joint_states`).
    pub topic: Option<String>,
    /// One column per referenced joint, and whether that joint is an angle (degrees are then
    /// converted).
    pub columns: Vec<(ColumnRef, bool)>,
}

/// An error of one column (`Some(index)`) or of the whole file (`None`).
pub type ColumnError = (Option<usize>, TaskError);

/// Reads the file once (a bag once per joint) and builds one spline per column.
pub fn load(
    path: &Path,
    what: &RecordColumns,
    periodic: bool,
    duration: f64,
) -> Result<Vec<SplineProfile>, ColumnError> {
    let data_err = |i: Option<usize>| {
        move |e: crate::data::DataError| (i, TaskError::Recording(e.to_string()))
    };
    let options = |joint: Option<&ColumnRef>| ReadOptions {
        topic: what.topic.clone(),
        joint: match joint {
            Some(ColumnRef::Name(n)) => Some(n.clone()),
            _ => None,
        },
    };
    // an error of the first read is the file's (missing, unreadable, a bag's unknown topic)
    let first = read(path, &options(what.columns.first().map(|c| &c.0))).map_err(data_err(None))?;
    let bag = matches!(first.format(), Format::Ros2 { .. });
    let mut out = Vec::with_capacity(what.columns.len());
    for (i, (col, angular)) in what.columns.iter().enumerate() {
        let profile = if bag {
            let rec = if i == 0 {
                None
            } else {
                Some(read(path, &options(Some(col))).map_err(data_err(Some(i)))?)
            };
            let q = ColumnRef::Name("q".into());
            column(
                rec.as_ref().unwrap_or(&first),
                &what.time,
                &q,
                *angular,
                periodic,
                duration,
            )
        } else {
            column(&first, &what.time, col, *angular, periodic, duration)
        };
        out.push(profile.map_err(|e| (Some(i), e))?);
    }
    Ok(out)
}

/// One column's spline.
fn column(
    rec: &Recording,
    time: &Option<ColumnRef>,
    q: &ColumnRef,
    angular: bool,
    periodic: bool,
    duration: f64,
) -> Result<SplineProfile, TaskError> {
    let rec_err = |e: crate::data::DataError| TaskError::Recording(e.to_string());
    // the position doubles as the velocity channel: a reference needs none, and this keeps a
    // `qdot` column the readers would pick by default out of it
    let sel = Selection {
        time: time.clone(),
        q: Some(q.clone()),
        qdot: Some(q.clone()),
    };
    let series = rec.select(&sel).map_err(rec_err)?;
    let settings = PrepareSettings {
        angle_unit: if angular {
            AngleUnit::Auto
        } else {
            AngleUnit::Radians
        },
        ..PrepareSettings::default()
    };
    let p = prepare(series, &settings).map_err(rec_err)?;
    let t0 = p.t[0];
    let t: Vec<f64> = p.t.iter().map(|&t| t - t0).collect();
    let mut y = p.q;
    let n = y.len();
    if n < 2 {
        return Err(TaskError::TooFewWaypoints { got: n });
    }
    let span = t[n - 1];
    let ends = if periodic {
        close(&mut y)?;
        SplineEnds::Periodic
    } else {
        if span < duration * (1.0 - 1e-9) {
            return Err(TaskError::SplineTooShort {
                last: span,
                duration,
            });
        }
        SplineEnds::Natural
    };
    Ok(SplineProfile::from_spline(CubicSpline::new(t, y, ends)?))
}

/// Closes a periodic record: both ends moved to their mean when they are at most
/// [`MAX_CLOSING_GAP`] of the range apart.
fn close(y: &mut [f64]) -> Result<(), TaskError> {
    let n = y.len();
    let (first, last) = (y[0], y[n - 1]);
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let range = hi - lo;
    let gap = (last - first).abs();
    if gap > MAX_CLOSING_GAP * range {
        return Err(TaskError::RecordNotClosed {
            first,
            last,
            percent: 100.0 * gap / range,
        });
    }
    let mid = 0.5 * (first + last);
    y[0] = mid;
    y[n - 1] = mid;
    Ok(())
}
