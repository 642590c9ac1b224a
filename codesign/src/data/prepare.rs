//! From a recorded [`Series`] to the series that is fitted, every step reported:
//!
//! 1. `to`: keep the samples up to `to` seconds after the record's first sample.
//! 2. Repeated samples (logger stalls: several rows with the same time) are merged into one,
//!    their values averaged.
//! 3. Degrees to radians: the position is in degrees when [`AngleUnit::Degrees`] is asked for,
//!    or, with [`AngleUnit::Auto`], when its unit or its name says so (a unit `deg`, `°`,
//!    `degree(s)`, or a name with a word `deg`/`degree(s)`, such as `angle_deg`). The velocity
//!    is then converted too, unless its own unit or name says radians.
//! 4. `unwrap`: jumps larger than half a turn between samples are taken as wraps and removed
//!    (the turn is 2 pi after step 3; so a position in degrees wraps at +-180).
//! 5. `equilibrium`: subtracted from the position, a value in the file's unit (degrees for a
//!    position in degrees) or [`Equilibrium::Auto`]: the median of the record's last tenth (at
//!    least 5 samples), reported with how much that tail still moves. After an unwrap the
//!    deviation is shifted by whole turns so that the tail lies within half a turn of zero.
//! 6. The sampling is described: steps (min, median, max), gaps over 2.5 median steps. Uneven
//!    steps are kept: the fit and the velocity estimate work on uneven grids.

use serde_json::{Value, json};

use super::{DataError, Series};
use crate::options::Field;
use std::f64::consts::{PI, TAU};

/// The unit of the position.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum AngleUnit {
    /// From the channel's unit or name (default).
    #[default]
    Auto,
    /// Degrees, converted to radians.
    Degrees,
    /// Radians (or not an angle): no conversion.
    Radians,
}

/// The position's rest value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Equilibrium {
    /// A value in the file's unit.
    Value(f64),
    /// The median of the settled tail.
    Auto,
}

/// Settings of [`prepare`]; the default changes nothing but the unit (auto).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PrepareSettings {
    /// Degrees to radians (default: from the unit or name).
    pub angle_unit: AngleUnit,
    /// Remove wraps at +-pi (+-180 degrees) (default false).
    pub unwrap: bool,
    /// Subtract an equilibrium (default none).
    pub equilibrium: Option<Equilibrium>,
    /// Keep samples up to this many seconds after the first (default all).
    pub to: Option<f64>,
}

/// What [`prepare`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct PrepareReport {
    /// Why the position was converted from degrees (`None`: not converted).
    pub degrees: Option<String>,
    /// Whether the velocity was converted from degrees.
    pub qdot_degrees: bool,
    /// Wraps removed (`None`: no unwrap asked for).
    pub unwrapped: Option<usize>,
    /// The equilibrium subtracted.
    pub equilibrium: Option<EquilibriumReport>,
    /// Rows merged into the row before them because they had the same time.
    pub repeated: usize,
    /// Samples dropped after `to`.
    pub cropped: usize,
    /// Samples in the result.
    pub samples: usize,
    /// Smallest, median and largest time step (s).
    pub dt: [f64; 3],
    /// Steps longer than 2.5 median steps, and the longest (s).
    pub gaps: (usize, f64),
}

/// The equilibrium that was subtracted.
#[derive(Debug, Clone, PartialEq)]
pub struct EquilibriumReport {
    /// The value in the file's unit.
    pub value: f64,
    /// The value in the fitted unit (radians after a conversion).
    pub fitted: f64,
    /// Whether it was estimated.
    pub auto: bool,
    /// For an estimate: the tail's start time (s) and range (fitted unit).
    pub tail: Option<(f64, f64)>,
    /// For an estimate: whether the tail's range is under a tenth of the record's.
    pub settled: bool,
}

/// The series to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    /// Times (s), strictly increasing.
    pub t: Vec<f64>,
    /// Positions (radians where converted), less the equilibrium.
    pub q: Vec<f64>,
    /// Velocities, where recorded.
    pub qdot: Option<Vec<f64>>,
    /// What was done.
    pub report: PrepareReport,
}

fn words(s: &str) -> impl Iterator<Item = String> + '_ {
    s.split(|c: char| !c.is_alphanumeric() && c != '°')
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
}

/// Whether a unit or name says degrees (`Some(reason)`), radians (`Some("")`) or nothing.
fn unit_says(name: &str, unit: Option<&str>) -> Option<(bool, String)> {
    let deg = |w: &str| matches!(w, "deg" | "degree" | "degrees" | "°") || w.starts_with('°');
    let rad = |w: &str| matches!(w, "rad" | "radian" | "radians");
    if let Some(u) = unit {
        if words(u).any(|w| deg(&w)) || u.contains('°') {
            return Some((true, format!("unit '{u}'")));
        }
        if words(u).any(|w| rad(&w)) {
            return Some((false, format!("unit '{u}'")));
        }
    }
    if words(name).any(|w| deg(&w)) {
        return Some((true, format!("name '{name}'")));
    }
    if words(name).any(|w| rad(&w)) {
        return Some((false, format!("name '{name}'")));
    }
    None
}

fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    let (lo, &mut mid, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    if n % 2 == 1 {
        mid
    } else {
        let below = lo.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (below + mid)
    }
}

fn crop(s: &mut Series, to: f64) -> Result<usize, DataError> {
    if !to.is_finite() || to <= 0.0 {
        return Err(DataError::Option {
            field: Field::WindowTo,
            reason: format!("{to} s: must be a positive number of seconds"),
        });
    }
    let (t0, t1) = (s.t[0], s.t[s.t.len() - 1]);
    if to > (t1 - t0) * (1.0 + 1e-9) + 1e-12 {
        return Err(DataError::Option {
            field: Field::WindowTo,
            reason: format!(
                "{to} s is after the record's end ({} s from its start)",
                t1 - t0
            ),
        });
    }
    let end =
        s.t.partition_point(|&v| v - t0 <= to * (1.0 + 1e-12) + 1e-12);
    let dropped = s.t.len() - end;
    s.t.truncate(end);
    s.q.truncate(end);
    if let Some(d) = s.qdot.as_mut() {
        d.truncate(end);
    }
    Ok(dropped)
}

/// Merges runs of equal times into one sample with the mean values; returns rows merged.
fn merge_repeated(s: &mut Series) -> usize {
    let n = s.t.len();
    if s.t.windows(2).all(|w| w[1] > w[0]) {
        return 0;
    }
    let (mut t, mut q) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut d = s.qdot.as_ref().map(|_| Vec::with_capacity(n));
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && s.t[j] == s.t[i] {
            j += 1;
        }
        let m = (j - i) as f64;
        t.push(s.t[i]);
        q.push(s.q[i..j].iter().sum::<f64>() / m);
        if let (Some(d), Some(src)) = (d.as_mut(), s.qdot.as_ref()) {
            d.push(src[i..j].iter().sum::<f64>() / m);
        }
        i = j;
    }
    let merged = n - t.len();
    s.t = t;
    s.q = q;
    s.qdot = d;
    merged
}

fn unwrap(q: &mut [f64]) -> usize {
    let mut offset = 0.0;
    let mut wraps = 0;
    let mut prev = q.first().copied().unwrap_or(0.0);
    for v in q.iter_mut() {
        let raw = *v;
        let d = raw - prev;
        if d.abs() > PI {
            let k = (d / TAU).round();
            offset -= k * TAU;
            wraps += k.abs() as usize;
        }
        prev = raw;
        *v = raw + offset;
    }
    wraps
}

fn tail(q: &[f64]) -> (usize, f64, f64) {
    let n = q.len();
    let len = (n / 10).max(5).min(n);
    let from = n - len;
    let mut v = q[from..].to_vec();
    let med = median(&mut v);
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let range = hi - lo;
    (from, med, range)
}

fn sampling(t: &[f64]) -> ([f64; 3], (usize, f64)) {
    if t.len() < 2 {
        return ([0.0; 3], (0, 0.0));
    }
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let (lo, hi) = dt
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &d| (a.min(d), b.max(d)));
    let med = median(&mut dt);
    let gaps = dt.iter().filter(|&&d| d > 2.5 * med).count();
    ([lo, med, hi], (gaps, if gaps > 0 { hi } else { 0.0 }))
}

/// Prepares a selected series for fitting (see the [module docs](self)).
pub fn prepare(series: Series, settings: &PrepareSettings) -> Result<Prepared, DataError> {
    let mut s = series;
    if s.t.is_empty() {
        return Err(DataError::NoSamples);
    }
    let cropped = match settings.to {
        Some(to) => crop(&mut s, to)?,
        None => 0,
    };
    let repeated = merge_repeated(&mut s);
    let degrees = match settings.angle_unit {
        AngleUnit::Degrees => Some("--degrees".to_string()),
        AngleUnit::Radians => None,
        AngleUnit::Auto => match unit_says(&s.q_name, s.q_unit.as_deref()) {
            Some((true, why)) => Some(why),
            _ => None,
        },
    };
    let scale = if degrees.is_some() { PI / 180.0 } else { 1.0 };
    let mut qdot_degrees = false;
    if degrees.is_some() {
        s.q.iter_mut().for_each(|v| *v *= scale);
        if let Some(d) = s.qdot.as_mut() {
            let name = s.qdot_name.as_deref().unwrap_or("");
            if !matches!(unit_says(name, s.qdot_unit.as_deref()), Some((false, _))) {
                d.iter_mut().for_each(|v| *v *= scale);
                qdot_degrees = true;
            }
        }
    }
    let unwrapped = settings.unwrap.then(|| unwrap(&mut s.q));
    let equilibrium = match settings.equilibrium {
        None => None,
        Some(e) => {
            let (value, auto) = match e {
                Equilibrium::Value(v) if v.is_finite() => (v * scale, false),
                Equilibrium::Value(v) => {
                    return Err(DataError::Option {
                        field: Field::Equilibrium,
                        reason: format!("{v}: must be finite"),
                    });
                }
                Equilibrium::Auto => (tail(&s.q).1, true),
            };
            s.q.iter_mut().for_each(|v| *v -= value);
            if settings.unwrap {
                let shift = (tail(&s.q).1 / TAU).round() * TAU;
                s.q.iter_mut().for_each(|v| *v -= shift);
            }
            let (from, _, range) = tail(&s.q);
            let (lo, hi) =
                s.q.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                        (a.min(v), b.max(v))
                    });
            Some(EquilibriumReport {
                value: value / scale,
                fitted: value,
                auto,
                tail: auto.then(|| (s.t[from], range)),
                settled: range <= 0.1 * (hi - lo),
            })
        }
    };
    let (dt, gaps) = sampling(&s.t);
    let samples = s.t.len();
    Ok(Prepared {
        t: s.t,
        q: s.q,
        qdot: s.qdot,
        report: PrepareReport {
            degrees,
            qdot_degrees,
            unwrapped,
            equilibrium,
            repeated,
            cropped,
            samples,
            dt,
            gaps,
        },
    })
}

impl PrepareReport {
    /// Whether the steps differ by more than 0.1 % of the median.
    pub fn uneven(&self) -> bool {
        self.dt[2] - self.dt[0] > 1e-3 * self.dt[1]
    }

    /// One line per thing done, for the text report.
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(why) = &self.degrees {
            out.push(format!(
                "degrees -> radians (from the {why}){}",
                if self.qdot_degrees {
                    ", velocity too"
                } else {
                    ""
                }
            ));
        }
        if let Some(n) = self.unwrapped {
            out.push(format!("unwrapped: {n} wraps of a full turn removed"));
        }
        if let Some(e) = &self.equilibrium {
            let mut l = format!(
                "equilibrium {} {:.6} subtracted",
                if e.auto {
                    "(auto, from the tail)"
                } else {
                    "(given)"
                },
                e.value
            );
            if let Some((from, range)) = e.tail {
                l.push_str(&format!(
                    "; tail from t = {from:.4} s moves by {range:.4}{}",
                    if e.settled {
                        ""
                    } else {
                        ": not settled, the estimate may be off (give --equilibrium VALUE)"
                    }
                ));
            }
            out.push(l);
        }
        if self.repeated > 0 {
            out.push(format!(
                "{} repeated samples (same time as the row before) merged",
                self.repeated
            ));
        }
        if self.cropped > 0 {
            out.push(format!("{} samples after --to dropped", self.cropped));
        }
        let [lo, med, hi] = self.dt;
        if self.uneven() {
            out.push(format!(
                "uneven sampling: steps {:.3} to {:.3} ms, median {:.3} ms",
                lo * 1e3,
                hi * 1e3,
                med * 1e3
            ));
        }
        if self.gaps.0 > 0 {
            out.push(format!(
                "{} gaps over 2.5 steps, the longest {:.4} s",
                self.gaps.0, self.gaps.1
            ));
        }
        out
    }

    /// The report as JSON (sorted keys).
    pub fn to_json(&self) -> Value {
        json!({
            "degrees": self.degrees,
            "qdot_degrees": self.qdot_degrees,
            "unwrapped": self.unwrapped,
            "equilibrium": self.equilibrium.as_ref().map(|e| json!({
                "value": e.value,
                "fitted": e.fitted,
                "auto": e.auto,
                "tail_from": e.tail.map(|t| t.0),
                "tail_range": e.tail.map(|t| t.1),
                "settled": e.settled,
            })),
            "repeated_merged": self.repeated,
            "cropped": self.cropped,
            "samples": self.samples,
            "dt": {"min": self.dt[0], "median": self.dt[1], "max": self.dt[2]},
            "uneven": self.uneven(),
            "gaps": {"count": self.gaps.0, "longest": self.gaps.1},
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(t: Vec<f64>, q: Vec<f64>, name: &str, unit: Option<&str>) -> Series {
        Series {
            t,
            q,
            qdot: None,
            time_name: "t".into(),
            q_name: name.into(),
            qdot_name: None,
            q_unit: unit.map(str::to_string),
            qdot_unit: None,
        }
    }

    #[test]
    fn degrees_from_name_or_unit() {
        let s = series(vec![0.0, 1.0], vec![180.0, 90.0], "angle_deg", None);
        let p = prepare(s.clone(), &PrepareSettings::default()).unwrap();
        assert!((p.q[0] - PI).abs() < 1e-12);
        assert_eq!(p.report.degrees.as_deref(), Some("name 'angle_deg'"));
        let s = series(vec![0.0, 1.0], vec![180.0, 90.0], "Angle", Some("°"));
        assert!(
            prepare(s.clone(), &PrepareSettings::default())
                .unwrap()
                .report
                .degrees
                .is_some()
        );
        for name in ["angleD", "degrade", "q"] {
            let s = series(vec![0.0, 1.0], vec![1.0, 2.0], name, None);
            let p = prepare(s.clone(), &PrepareSettings::default()).unwrap();
            assert_eq!(p.q, vec![1.0, 2.0], "{name}");
        }
        let s = series(vec![0.0, 1.0], vec![180.0, 90.0], "angle_deg", None);
        let p = prepare(
            s.clone(),
            &PrepareSettings {
                angle_unit: AngleUnit::Radians,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(p.q, vec![180.0, 90.0]);
    }

    #[test]
    fn unwrap_and_equilibrium_at_pi() {
        // Swinging around pi, wrapped to (-pi, pi].
        let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.01).collect();
        let dev: Vec<f64> = t
            .iter()
            .map(|&t| 0.8 * (-t).exp() * (6.0 * t).cos())
            .collect();
        let wrapped: Vec<f64> = dev
            .iter()
            .map(|d| (PI + d + PI).rem_euclid(TAU) - PI)
            .collect();
        let s = series(t, wrapped, "angle", Some("rad"));
        let p = prepare(
            s.clone(),
            &PrepareSettings {
                unwrap: true,
                equilibrium: Some(Equilibrium::Auto),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(p.report.unwrapped.unwrap() > 0);
        let e = p.report.equilibrium.as_ref().unwrap();
        assert!((e.value.abs() - PI).abs() < 0.02, "{e:?}");
        assert!(e.settled);
        for (a, b) in p.q.iter().zip(&dev) {
            assert!((a - b).abs() < 0.02, "{a} {b}");
        }
        // A given value on the other branch lands on the same deviation.
        let p2 = prepare(
            s.clone(),
            &PrepareSettings {
                unwrap: true,
                equilibrium: Some(Equilibrium::Value(PI)),
                ..Default::default()
            },
        )
        .unwrap();
        for (a, b) in p2.q.iter().zip(&dev) {
            assert!((a - b).abs() < 1e-9, "{a} {b}");
        }
    }

    #[test]
    fn repeated_samples_crop_and_sampling() {
        let s = series(
            vec![0.0, 0.02, 0.02, 0.04, 0.06, 0.2, 0.22],
            vec![1.0, 2.0, 4.0, 3.0, 4.0, 5.0, 6.0],
            "q",
            None,
        );
        let p = prepare(s.clone(), &PrepareSettings::default()).unwrap();
        assert_eq!(p.report.repeated, 1);
        assert_eq!(p.q, vec![1.0, 3.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(p.report.gaps.0, 1);
        assert!(p.report.uneven());
        let p = prepare(
            s.clone(),
            &PrepareSettings {
                to: Some(0.05),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(p.t, vec![0.0, 0.02, 0.04]);
        assert_eq!(p.report.cropped, 3);
        let e = prepare(
            s.clone(),
            &PrepareSettings {
                to: Some(1.0),
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("window_to: 1 s is after"), "{e}");
        let flag = |f: Field| format!("--{f}");
        assert!(
            e.render(&flag).starts_with("--window_to: 1 s is after"),
            "{e}"
        );
    }
}
