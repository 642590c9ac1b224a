//! The trial-averaged portrait (the paper averages 20 trials per disturbance, section V): one
//! algorithm for a study's simulated trials and for recordings.
//!
//! Each trial is aligned at its own window start (the sample its start rule picks, e.g.
//! [`crate::fit::window::window_start`] with the fit's [`crate::fit::Window`]): its time is
//! counted from there. The trials are then brought onto one common grid, up to the shortest
//! trial's length, and `q` and `qdot` are averaged sample by sample:
//! - [`GridRule::Resample`] (recordings): linear interpolation on `tau = 0, dt, 2 dt, ...`
//!   (`dt`: by default the coarsest of the trials' median steps, so no trial is upsampled
//!   beyond its own rate);
//! - [`GridRule::Shared`] (a simulation's trials on its output grid): the trials' own common
//!   time samples, no interpolation.
//!
//! ```
//! use codesign::data::{average_trials, AverageSettings, Trial};
//! let t: Vec<f64> = (0..101).map(|i| i as f64 * 0.01).collect();
//! let a: Vec<f64> = t.iter().map(|t| 1.0 - t).collect();
//! let b: Vec<f64> = t.iter().map(|t| 3.0 - t).collect();
//! let d = vec![-1.0; 101];
//! let trials = [
//!     Trial { t: &t, q: &a, qdot: &d, start: 0 },
//!     Trial { t: &t, q: &b, qdot: &d, start: 0 },
//! ];
//! let m = average_trials(&trials, &AverageSettings::default()).unwrap();
//! assert!((m.q[0] - 2.0).abs() < 1e-12 && m.t.len() == 101);
//! ```

use crate::data::DataError;

/// One trial: a series of the DoF and the index of its window start.
#[derive(Debug, Clone, Copy)]
pub struct Trial<'a> {
    /// Times (s), strictly increasing.
    pub t: &'a [f64],
    /// Positions.
    pub q: &'a [f64],
    /// Velocities (measured or estimated).
    pub qdot: &'a [f64],
    /// Index of the first sample of the window; time is counted from it.
    pub start: usize,
}

/// How the common grid is formed.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum GridRule {
    /// Interpolate every trial onto `0, dt, 2 dt, ...`.
    #[default]
    Resample,
    /// The trials share their time samples from the start on (an error otherwise): average
    /// them as they are.
    Shared,
}

/// Settings of [`average_trials`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AverageSettings {
    /// Grid step (s) of [`GridRule::Resample`] (default: the largest of the trials' median
    /// steps).
    pub dt: Option<f64>,
    /// Length of the grid (s) (default, and at most: the shortest aligned trial).
    pub duration: Option<f64>,
    /// How the grid is formed.
    pub grid: GridRule,
}

impl AverageSettings {
    /// A simulation's trials: their shared output grid, whole.
    pub fn shared() -> Self {
        AverageSettings {
            grid: GridRule::Shared,
            ..Default::default()
        }
    }
}

/// The averaged portrait on its grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Averaged {
    /// Grid times from the aligned start (s).
    pub t: Vec<f64>,
    /// Mean position.
    pub q: Vec<f64>,
    /// Mean velocity.
    pub qdot: Vec<f64>,
    /// Number of trials.
    pub trials: usize,
    /// Grid step (s) (the median step of a shared grid).
    pub dt: f64,
    /// Grid length (s).
    pub duration: f64,
    /// Each trial's start time in its own record (s).
    pub starts: Vec<f64>,
    /// Root-mean-square over the grid of the trials' standard deviation of `q`, divided by the
    /// root-mean-square of the mean `q` (0: identical trials).
    pub spread: f64,
}

fn median_step(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

fn bad(k: usize, reason: impl std::fmt::Display) -> DataError {
    DataError::setting(format!("trial {}", k + 1), reason.to_string())
}

fn setting(reason: String) -> DataError {
    DataError::setting("average", reason)
}

/// Linear interpolation of `(t, y)` at increasing `x`, from the sample `start` on.
fn resample(t: &[f64], y: &[f64], start: usize, grid: &[f64], out: &mut [f64]) {
    let t0 = t[start];
    let mut i = start;
    for (x, o) in grid.iter().zip(out.iter_mut()) {
        let x = t0 + x;
        while i + 2 < t.len() && t[i + 1] < x {
            i += 1;
        }
        let (ta, tb) = (t[i], t[i + 1]);
        let w = ((x - ta) / (tb - ta)).clamp(0.0, 1.0);
        *o = y[i] + w * (y[i + 1] - y[i]);
    }
}

/// Checks each trial; returns the shortest aligned duration and the coarsest median step.
fn check(trials: &[Trial<'_>]) -> Result<(f64, f64), DataError> {
    let mut duration = f64::INFINITY;
    let mut coarsest = 0.0f64;
    for (k, tr) in trials.iter().enumerate() {
        let n = tr.t.len();
        if tr.q.len() != n || tr.qdot.len() != n {
            return Err(bad(k, "t, q and qdot differ in length"));
        }
        if tr.start + 2 > n {
            return Err(bad(
                k,
                format!(
                    "the window starts at sample {} of {n}: too few samples",
                    tr.start + 1
                ),
            ));
        }
        let t = &tr.t[tr.start..];
        if t.windows(2).any(|w| w[1] <= w[0]) || t.iter().any(|v| !v.is_finite()) {
            return Err(bad(k, "time must be finite and strictly increasing"));
        }
        duration = duration.min(t[t.len() - 1] - t[0]);
        coarsest = coarsest.max(median_step(t));
    }
    Ok((duration, coarsest))
}

/// The resampling grid `0, dt, ...` and its step.
fn even_grid(
    settings: &AverageSettings,
    mut duration: f64,
    coarsest: f64,
) -> Result<(Vec<f64>, f64), DataError> {
    let dt = settings.dt.unwrap_or(coarsest);
    if !(dt.is_finite() && dt > 0.0) {
        return Err(setting(format!("grid step {dt}: must be positive")));
    }
    if let Some(d) = settings.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(setting(format!("duration {d}: must be positive")));
        }
        duration = duration.min(d);
    }
    let m = (duration / dt * (1.0 + 1e-12)).floor() as usize + 1;
    if m < 2 {
        return Err(setting(format!(
            "the shortest trial lasts {duration} s, under one grid step of {dt} s"
        )));
    }
    Ok(((0..m).map(|j| j as f64 * dt).collect(), dt))
}

/// The trials' shared grid (times from the first trial's start), up to `settings.duration`.
fn shared_grid(trials: &[Trial<'_>], settings: &AverageSettings) -> Result<Vec<f64>, DataError> {
    let first = &trials[0];
    let mut m = trials
        .iter()
        .map(|tr| tr.t.len() - tr.start)
        .min()
        .unwrap_or(0);
    let t0 = first.t[first.start];
    if let Some(d) = settings.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(setting(format!("duration {d}: must be positive")));
        }
        m = m.min(first.t[first.start..].partition_point(|t| t - t0 <= d));
    }
    let own = &first.t[first.start..first.start + m];
    if let Some(k) = trials
        .iter()
        .position(|tr| tr.t[tr.start..tr.start + m] != *own)
    {
        return Err(bad(k, "its times differ from trial 1's (a shared grid)"));
    }
    if m < 2 {
        return Err(setting("the shared grid has fewer than 2 samples".into()));
    }
    Ok(own.iter().map(|t| t - t0).collect())
}

/// Averages trials aligned at their starts on a common grid (see the [module docs](self)).
pub fn average_trials(
    trials: &[Trial<'_>],
    settings: &AverageSettings,
) -> Result<Averaged, DataError> {
    if trials.is_empty() {
        return Err(setting("no trials".into()));
    }
    let (duration, coarsest) = check(trials)?;
    let (grid, dt) = match settings.grid {
        GridRule::Resample => even_grid(settings, duration, coarsest)?,
        GridRule::Shared => (shared_grid(trials, settings)?, coarsest),
    };
    let m = grid.len();
    let (mut q, mut qdot) = (vec![0.0; m], vec![0.0; m]);
    let mut sq = vec![0.0; m];
    let mut buf = vec![0.0; m];
    for tr in trials {
        let on_grid = |y: &[f64], buf: &mut [f64]| match settings.grid {
            GridRule::Resample => resample(tr.t, y, tr.start, &grid, buf),
            GridRule::Shared => buf.copy_from_slice(&y[tr.start..tr.start + m]),
        };
        on_grid(tr.q, &mut buf);
        for j in 0..m {
            q[j] += buf[j];
            sq[j] += buf[j] * buf[j];
        }
        on_grid(tr.qdot, &mut buf);
        for j in 0..m {
            qdot[j] += buf[j];
        }
    }
    let inv = 1.0 / trials.len() as f64;
    let (mut var, mut ms) = (0.0, 0.0);
    for j in 0..m {
        q[j] *= inv;
        qdot[j] *= inv;
        var += (sq[j] * inv - q[j] * q[j]).max(0.0);
        ms += q[j] * q[j];
    }
    Ok(Averaged {
        duration: grid[m - 1] - grid[0],
        t: grid,
        q,
        qdot,
        trials: trials.len(),
        dt,
        starts: trials.iter().map(|tr| tr.t[tr.start]).collect(),
        spread: if ms > 0.0 { (var / ms).sqrt() } else { 0.0 },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligns_at_starts_and_interpolates() {
        // The same signal, recorded with different lead-ins and rates.
        let f = |x: f64| (-0.5 * x).exp() * (4.0 * x).cos();
        let t1: Vec<f64> = (0..300).map(|i| i as f64 * 0.01).collect();
        let q1: Vec<f64> = t1
            .iter()
            .map(|&t| if t < 0.5 { 1.0 } else { f(t - 0.5) })
            .collect();
        let t2: Vec<f64> = (0..500).map(|i| 0.3 + i as f64 * 0.004).collect();
        let q2: Vec<f64> = t2
            .iter()
            .map(|&t| if t < 0.7 { 1.0 } else { f(t - 0.7) })
            .collect();
        let (d1, d2) = (vec![0.0; 300], vec![0.0; 500]);
        let trials = [
            Trial {
                t: &t1,
                q: &q1,
                qdot: &d1,
                start: 50,
            },
            Trial {
                t: &t2,
                q: &q2,
                qdot: &d2,
                start: 100,
            },
        ];
        let m = average_trials(&trials, &AverageSettings::default()).unwrap();
        assert!((m.dt - 0.01).abs() < 1e-12);
        assert!((m.duration - 1.59).abs() < 1e-9, "{}", m.duration);
        assert_eq!(m.starts.len(), 2);
        for (t, q) in m.t.iter().zip(&m.q) {
            assert!((q - f(*t)).abs() < 2e-4, "{t} {q}");
        }
        assert!(m.spread < 1e-3);
        let e = average_trials(
            &trials[..1],
            &AverageSettings {
                dt: Some(0.0),
                ..Default::default()
            },
        );
        assert!(e.is_err());
        let short = [Trial {
            t: &t1,
            q: &q1,
            qdot: &d1,
            start: 299,
        }];
        assert!(
            average_trials(&short, &AverageSettings::default())
                .unwrap_err()
                .to_string()
                .contains("trial 1")
        );
        // the shared rule refuses trials on different grids
        let e = average_trials(&trials, &AverageSettings::shared()).unwrap_err();
        assert!(e.to_string().contains("trial 2"), "{e}");
    }

    #[test]
    fn a_shared_grid_averages_sample_by_sample_exactly() {
        let t: Vec<f64> = (0..5).map(|i| i as f64 * 0.1).collect();
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [3.0, 2.0, 1.0, 0.0];
        let tb = &t[..4];
        let (da, db) = ([10.0; 5], [30.0; 4]);
        let trials = [
            Trial {
                t: &t,
                q: &a,
                qdot: &da,
                start: 0,
            },
            Trial {
                t: tb,
                q: &b,
                qdot: &db,
                start: 0,
            },
        ];
        let m = average_trials(&trials, &AverageSettings::shared()).unwrap();
        assert_eq!(m.t, tb);
        assert_eq!(m.q, [2.0, 2.0, 2.0, 2.0]);
        assert_eq!(m.qdot, [20.0; 4]);
        assert_eq!(m.trials, 2);
        assert!((m.duration - 0.3).abs() < 1e-15);
        // the spread of q about its mean: std 1, 0, 1, 2 over a mean of 2
        let expect = ((1.0 + 0.0 + 1.0 + 4.0) / 16.0f64).sqrt();
        assert!((m.spread - expect).abs() < 1e-15, "{}", m.spread);
    }
}
