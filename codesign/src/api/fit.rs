//! [`fit`]: classify one DoF's recorded trajectories (steps 1-2; `codesign fit`), and
//! [`fit_series`]: the same for a series already in memory (the Python `codesign.fit`).
//!
//! Each recording is read through [`crate::data::read`] (delimited text, MATLAB v5, ROS 2 bag
//! folder or `.mcap`), its time, position and (optionally) velocity channels selected,
//! prepared ([`crate::data::prepare()`]: degrees, unwrap, equilibrium, `window_to`, repeated
//! samples) and classified with [`crate::fit::classify_record`] (without a velocity the
//! templates are fitted to the position alone, and eq (5)'s C uses a noise-aware
//! Savitzky-Golay derivative). With several files each is fitted; `average` adds the
//! trial-averaged portrait ([`crate::data::average_trials`]).

use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

use super::Error;
use crate::data::{
    self, AngleUnit, Averaged, ColumnRef, Equilibrium, LoadSettings, PrepareSettings, ReadOptions,
    Selection, Series,
};
use crate::fit::{Classification, DecisionRule, FitSettings};
use crate::options::{Field, OptionError};
use crate::recorded::{self, FileFit, RecordedError, RecordedSettings, Start};

/// Options of [`fit`] and [`fit_series`]; the Python keywords of `codesign.fit` are these
/// fields.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FitOptions {
    /// With several files: also fit the trial-averaged portrait (each file aligned at its
    /// window start, resampled on a common grid). Default false.
    pub average: bool,
    /// Time channel by name or 1-based index (default: `t`, `time` or `timestamp`; column 1
    /// without a header).
    pub time: Option<ColumnRef>,
    /// Position channel (default `q`; column 2 without a header); a matrix column as `NAME:J`.
    pub q: Option<ColumnRef>,
    /// Velocity channel (default `qdot` if present; otherwise the templates are fitted to the
    /// position alone and eq (5)'s C uses a Savitzky-Golay derivative of the position).
    pub qdot: Option<ColumnRef>,
    /// ROS 2 bags: the `sensor_msgs/msg/JointState` topic (default `/joint_states`).
    pub topic: Option<String>,
    /// ROS 2 bags: the joint (default: the only one).
    pub joint: Option<String>,
    /// The position is in degrees (default: when its unit or name says so).
    pub degrees: bool,
    /// The position is not in degrees, whatever its name says.
    pub radians: bool,
    /// Remove wraps of the angle at +-pi (+-180 degrees for a position in degrees).
    pub unwrap: bool,
    /// Subtract the equilibrium: a value in the data's unit, or the settled tail (default
    /// none).
    pub equilibrium: Option<Equilibrium>,
    /// Fit from the sample of peak |velocity| on (the paper's rule for experiments).
    pub from_peak_velocity: bool,
    /// Fit from this many seconds after the record's start (default: the whole record).
    pub window_from: Option<f64>,
    /// Use the record up to this many seconds after its start (default: all of it).
    pub window_to: Option<f64>,
    /// Divide q and qdot by the peak |q| in the window before fitting.
    pub normalise: bool,
    /// Also fit the growing variants of spiral, star, improper and node.
    pub unstable: bool,
    /// The decision rule (default BIC).
    pub rule: DecisionRule,
    /// Half-width in samples of the Savitzky-Golay window (default: from the noise level).
    pub sg_half_width: Option<usize>,
}

/// A decision rule by name: `bic`, `aic` or `argmin`.
pub fn parse_rule(s: &str) -> Result<DecisionRule, OptionError> {
    match s {
        "bic" => Ok(DecisionRule::Bic),
        "aic" => Ok(DecisionRule::Aic),
        "argmin" => Ok(DecisionRule::Argmin),
        other => Err(OptionError::at(Field::Rule).text(format!(
            ": unknown rule '{other}' (expected bic, aic or argmin)"
        ))),
    }
}

/// An equilibrium: a number (in the data's unit) or `auto`.
pub fn parse_equilibrium(s: &str) -> Result<Equilibrium, OptionError> {
    if s == "auto" {
        return Ok(Equilibrium::Auto);
    }
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(Equilibrium::Value(x)),
        _ => Err(OptionError::at(Field::Equilibrium)
            .text(format!(": '{s}' is neither a number nor 'auto'"))),
    }
}

impl FitOptions {
    /// Checks the options before any file is read.
    pub fn validate(&self) -> Result<(), OptionError> {
        if self.degrees && self.radians {
            return Err(OptionError::at(Field::Degrees)
                .text(" and ")
                .field(Field::Radians)
                .text(" cannot both be set"));
        }
        if self.from_peak_velocity && self.window_from.is_some() {
            return Err(OptionError::at(Field::FromPeakVelocity)
                .text(" and ")
                .field(Field::WindowFrom)
                .text(" cannot both be set"));
        }
        for (field, v) in [
            (Field::WindowFrom, self.window_from),
            (Field::WindowTo, self.window_to),
        ] {
            if let Some(t) = v
                && !(t.is_finite() && t >= 0.0)
            {
                return Err(OptionError::at(field).text(format!(
                    ": must be a finite number of seconds from the record's start, not {t}"
                )));
            }
        }
        if let (Some(f), Some(t)) = (self.window_from, self.window_to)
            && t <= f
        {
            return Err(OptionError::at(Field::WindowTo)
                .text(format!(" {t} must come after "))
                .field(Field::WindowFrom)
                .text(format!(" {f}")));
        }
        if self.sg_half_width == Some(0) {
            return Err(OptionError::at(Field::SgHalfWidth).text(": must be at least 1"));
        }
        if let Some(Equilibrium::Value(v)) = self.equilibrium
            && !v.is_finite()
        {
            return Err(OptionError::at(Field::Equilibrium).text(format!(": {v}: must be finite")));
        }
        Ok(())
    }

    /// Where each record's fit window starts.
    pub fn start(&self) -> Start {
        match (self.from_peak_velocity, self.window_from) {
            (true, _) => Start::FromPeakVelocity,
            (false, Some(from)) => Start::From(from),
            (false, None) => Start::Whole,
        }
    }

    /// The settings of the recorded-data pipeline ([`crate::recorded`]).
    fn settings(&self) -> RecordedSettings {
        RecordedSettings {
            fit: FitSettings {
                normalise: self.normalise,
                include_unstable: self.unstable,
                rule: self.rule,
                ..FitSettings::default()
            },
            start: self.start(),
            sg_half_width: self.sg_half_width,
            load: LoadSettings {
                selection: Selection {
                    time: self.time.clone(),
                    q: self.q.clone(),
                    qdot: self.qdot.clone(),
                },
                read: ReadOptions {
                    topic: self.topic.clone(),
                    joint: self.joint.clone(),
                },
                prepare: PrepareSettings {
                    angle_unit: match (self.degrees, self.radians) {
                        (true, _) => AngleUnit::Degrees,
                        (_, true) => AngleUnit::Radians,
                        _ => AngleUnit::Auto,
                    },
                    unwrap: self.unwrap,
                    equilibrium: self.equilibrium,
                    to: self.window_to,
                },
            },
        }
    }
}

/// The trial-averaged portrait of several recordings and its classification.
#[derive(Debug, Clone)]
pub struct AverageFit {
    /// The averaged portrait.
    pub averaged: Averaged,
    /// Its classification.
    pub classification: Classification,
}

/// What [`fit`] and [`fit_series`] return. Its serialisation is the document `codesign fit
/// --json` prints (keys sorted): one file's document, or `{"files": [...], "average": ...}`
/// for several.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// Each recording classified, in the order given.
    pub files: Vec<FileFit>,
    /// With `average`: the trial average.
    pub average: Option<AverageFit>,
    /// How each window starts (and the trials are aligned).
    pub start: Start,
}

impl Serialize for FitReport {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        super::fit_render::to_json(self).serialize(s)
    }
}

impl FitReport {
    /// The readable form `codesign fit` prints: each file's table (a header per file where
    /// there are several, then a summary line each), then the average's.
    pub fn to_text(&self) -> String {
        super::fit_render::to_text(self)
    }
}

/// The trial average fails because of the recordings, and the message names the option.
fn average_error(e: RecordedError) -> Error {
    match e {
        RecordedError::Average(m) => {
            Error::Option(OptionError::at(Field::Average).text(format!(": {m}")))
        }
        other => other.into(),
    }
}

/// Classifies recordings (steps 1-2; `codesign fit`).
///
/// Each recording is read through [`crate::data::read`] (delimited text, MATLAB v5, ROS 2 bag
/// folder or `.mcap`), its time, position and (optionally) velocity channels selected,
/// prepared ([`crate::data::prepare()`]: degrees, unwrap, equilibrium, `window_to`, repeated
/// samples) and classified with [`crate::fit::classify_record`] (without a velocity the
/// templates are fitted to the position alone, and eq (5)'s C uses a noise-aware
/// Savitzky-Golay derivative). With several files each is fitted; `average` adds the
/// trial-averaged portrait ([`crate::data::average_trials`]).
pub fn fit(files: &[PathBuf], options: &FitOptions) -> Result<FitReport, Error> {
    options.validate()?;
    if options.average && files.len() < 2 {
        return Err(OptionError::at(Field::Average)
            .text(": needs at least two files")
            .into());
    }
    let settings = options.settings();
    let mut fits = Vec::with_capacity(files.len());
    for path in files {
        fits.push(recorded::fit_file(path, &settings)?);
    }
    let average = if options.average {
        let (averaged, classification) =
            recorded::average(&fits, &settings.fit).map_err(average_error)?;
        Some(AverageFit {
            averaged,
            classification,
        })
    } else {
        None
    };
    Ok(FitReport {
        files: fits,
        average,
        start: options.start(),
    })
}

/// Classifies one series in memory as [`fit`] classifies a file holding the same channels
/// (`source` names it in messages and in the document's `input.file`; its format is
/// `"arrays"`). `options.average` and the channel and reader options do not apply.
pub fn fit_series(series: Series, source: &str, options: &FitOptions) -> Result<FitReport, Error> {
    options.validate()?;
    let settings = options.settings();
    let path = Path::new(source);
    let (time_name, q_name) = (series.time_name.clone(), series.q_name.clone());
    let (q_unit, qdot_name) = (series.q_unit.clone(), series.qdot_name.clone());
    let prepared =
        data::prepare(series, &settings.load.prepare).map_err(|error| RecordedError::Data {
            path: path.to_path_buf(),
            error,
        })?;
    let loaded = data::Loaded {
        prepared,
        time_name,
        q_name,
        q_unit,
        qdot_name,
        format: "arrays",
        notes: Vec::new(),
    };
    let f = recorded::fit_loaded(path, loaded, &settings)?;
    Ok(FitReport {
        files: vec![f],
        average: None,
        start: options.start(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flag(f: Field) -> String {
        match f {
            Field::WindowFrom => "--from".into(),
            Field::WindowTo => "--to".into(),
            other => format!("--{}", other.name().replace('_', "-")),
        }
    }

    #[test]
    fn options_are_checked_naming_the_fields() {
        let o = FitOptions {
            window_from: Some(2.0),
            window_to: Some(1.0),
            ..FitOptions::default()
        };
        let e = o.validate().unwrap_err();
        assert_eq!(e.field, Field::WindowTo);
        assert_eq!(e.to_string(), "window_to 1 must come after window_from 2");
        assert_eq!(e.render(&flag), "--to 1 must come after --from 2");
        let e = parse_rule("best").unwrap_err();
        assert_eq!(
            e.render(&flag),
            "--rule: unknown rule 'best' (expected bic, aic or argmin)"
        );
        let e = parse_equilibrium("rest").unwrap_err();
        assert_eq!(
            e.to_string(),
            "equilibrium: 'rest' is neither a number nor 'auto'"
        );
        assert_eq!(parse_equilibrium(" 0.5").unwrap(), Equilibrium::Value(0.5));
        for (o, field) in [
            (
                FitOptions {
                    degrees: true,
                    radians: true,
                    ..FitOptions::default()
                },
                Field::Degrees,
            ),
            (
                FitOptions {
                    sg_half_width: Some(0),
                    ..FitOptions::default()
                },
                Field::SgHalfWidth,
            ),
            (
                FitOptions {
                    window_from: Some(f64::NAN),
                    ..FitOptions::default()
                },
                Field::WindowFrom,
            ),
            (
                FitOptions {
                    equilibrium: Some(Equilibrium::Value(f64::INFINITY)),
                    ..FitOptions::default()
                },
                Field::Equilibrium,
            ),
        ] {
            assert_eq!(o.validate().unwrap_err().field, field);
        }
        assert!(FitOptions::default().validate().is_ok());
    }

    #[test]
    fn a_series_fits_as_its_file_would() {
        let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.01).collect();
        let q: Vec<f64> = t
            .iter()
            .map(|t| (-0.5 * t).exp() * (5.0 * t).cos())
            .collect();
        let names = crate::data::SeriesNames {
            time: "t".into(),
            q: "q".into(),
            ..Default::default()
        };
        let s = Series::new(t, q, None, names).unwrap();
        let r = fit_series(s, "<arrays>", &FitOptions::default()).unwrap();
        let doc = serde_json::to_value(&r).unwrap();
        assert_eq!(doc["best"], "spiral");
        assert_eq!(doc["input"]["format"], "arrays");
        assert_eq!(doc["input"]["file"], "<arrays>");
        assert!(r.to_text().contains("decision: spiral"), "{}", r.to_text());
        let e = fit(
            &[PathBuf::from("a.csv")],
            &FitOptions {
                average: true,
                ..FitOptions::default()
            },
        )
        .unwrap_err();
        assert_eq!(e.render(&flag), "--average: needs at least two files");
        assert!(e.is_user_input());
    }
}
