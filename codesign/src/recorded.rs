//! Steps 1-2 from recordings: each file read, selected and prepared ([`crate::data::load`]),
//! classified from its window ([`classify_record`]: the templates fitted to the position alone
//! where no velocity is measured), and with several files the trial-averaged portrait
//! ([`crate::portrait::average_trials`], the paper's 20 trials) classified too. `codesign fit` and a
//! study's recorded baseline (`[[study]] baseline = { files = [...] }`) both go through here.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use crate::as_text::serde_as_text;

use crate::data::{self, LoadSettings};
use crate::fit::{
    Classification, FitError, FitSettings, Portrait, Record, RecordClassification, RecordSettings,
    SavitzkyGolay, VelocitySource, Window, classify, classify_record, derivative,
};
use crate::options::{Field, Names};
use crate::portrait::{AverageSettings, Averaged, Trial, average_trials};

/// Where each record's fit window starts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Start {
    /// The whole (prepared) record.
    #[default]
    Whole,
    /// This many seconds after the record's start.
    From(f64),
    /// The sample of peak |velocity| (the paper's rule for experiments).
    FromPeakVelocity,
}

/// How the trials are aligned, in words (`from_peak_velocity`, `from 0.356 s`, `record start`):
/// the document's `alignment`.
impl std::fmt::Display for Start {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Start::FromPeakVelocity => f.write_str("from_peak_velocity"),
            Start::From(t) => write!(f, "from {t} s"),
            Start::Whole => f.write_str("record start"),
        }
    }
}

/// Text that is no alignment's or velocity source's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown recording description {0:?}")]
pub struct UnknownDescription(pub String);

impl FromStr for Start {
    type Err = UnknownDescription;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "from_peak_velocity" => Ok(Start::FromPeakVelocity),
            "record start" => Ok(Start::Whole),
            _ => s
                .strip_prefix("from ")
                .and_then(|r| r.strip_suffix(" s"))
                .and_then(|t| t.parse().ok())
                .map(Start::From)
                .ok_or_else(|| UnknownDescription(s.to_string())),
        }
    }
}

serde_as_text!(Start);

/// How recordings are read and classified.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordedSettings {
    /// Reading, channel selection and preparation.
    pub load: LoadSettings,
    /// The fit window's start.
    pub start: Start,
    /// Template fitting (its `window` is set from `start`).
    pub fit: FitSettings,
    /// Savitzky-Golay half-width (default: from the noise level).
    pub sg_half_width: Option<usize>,
}

/// Where the velocity eq (5)'s C uses came from.
#[derive(Debug, Clone, PartialEq)]
pub enum Velocity {
    /// A measured channel.
    Column(String),
    /// A Savitzky-Golay derivative of the position.
    Estimated {
        /// Half-width in samples.
        half_width: usize,
        /// Polynomial degree.
        degree: usize,
    },
    /// The mean of the trials' velocities.
    Averaged,
}

const ESTIMATED: &str =
    "none measured: templates fitted to the position; Savitzky-Golay derivative for C (degree ";

/// The velocity's source in words (the document's `velocity`).
impl std::fmt::Display for Velocity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Velocity::Column(n) => write!(f, "column '{n}'"),
            Velocity::Estimated { half_width, degree } => {
                write!(f, "{ESTIMATED}{degree}, {} samples)", 2 * half_width + 1)
            }
            Velocity::Averaged => f.write_str("trial average"),
        }
    }
}

impl FromStr for Velocity {
    type Err = UnknownDescription;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "trial average" {
            return Ok(Velocity::Averaged);
        }
        if let Some(n) = s
            .strip_prefix("column '")
            .and_then(|r| r.strip_suffix('\''))
        {
            return Ok(Velocity::Column(n.to_string()));
        }
        s.strip_prefix(ESTIMATED)
            .and_then(|r| r.strip_suffix(" samples)"))
            .and_then(|r| r.split_once(", "))
            .and_then(|(d, n)| Some((d.parse().ok()?, n.parse::<usize>().ok()?)))
            .filter(|(_, n)| n % 2 == 1)
            .map(|(degree, n)| Velocity::Estimated {
                half_width: n / 2,
                degree,
            })
            .ok_or_else(|| UnknownDescription(s.to_string()))
    }
}

serde_as_text!(Velocity);

/// One recording classified.
#[derive(Debug, Clone)]
pub struct FileFit {
    /// The file.
    pub path: PathBuf,
    /// What was read and prepared.
    pub data: data::Loaded,
    /// The velocity's source.
    pub velocity: Velocity,
    /// The velocity eq (5)'s C and an average use (measured, or the derivative).
    pub qdot: Vec<f64>,
    /// The classification.
    pub c: RecordClassification,
}

/// Why a recording could not be classified: the file, then what went wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordedError {
    /// Reading, selecting or preparing the file.
    #[error("{}: {error}", path.display())]
    Data {
        /// The file.
        path: PathBuf,
        /// The reader's error.
        error: data::DataError,
    },
    /// Fitting the file's record.
    #[error("{}: {message}", path.display())]
    Fit {
        /// The file.
        path: PathBuf,
        /// What went wrong, naming the column.
        message: String,
    },
    /// The fit window's start (the option [`Field::WindowFrom`]) lies outside the record.
    #[error("{}: {} {from}: outside column '{time}' (0 to {span} s from its start)", path.display(), Field::WindowFrom)]
    WindowOutside {
        /// The file.
        path: PathBuf,
        /// The start given (s from the record's start).
        from: f64,
        /// The time column's name.
        time: String,
        /// The record's length (s).
        span: f64,
    },
    /// The trial average.
    #[error("{0}")]
    Average(AverageFailure),
}

/// Why several recordings give no classified trial average.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AverageFailure {
    /// The trials cannot be averaged.
    #[error("{0}")]
    Data(data::DataError),
    /// The averaged portrait cannot be fitted.
    #[error("the averaged portrait: {0}")]
    Fit(FitError),
}

impl RecordedError {
    /// The message with option fields spelled by `names` ([`crate::options`]).
    pub fn render(&self, names: Names<'_>) -> String {
        match self {
            RecordedError::Data { path, error } => {
                format!("{}: {}", path.display(), error.render(names))
            }
            RecordedError::WindowOutside {
                path,
                from,
                time,
                span,
            } => format!(
                "{}: {} {from}: outside column '{time}' (0 to {span} s from its start)",
                path.display(),
                names(Field::WindowFrom)
            ),
            other => other.to_string(),
        }
    }
}

fn fit_error(path: &Path, message: impl Into<String>) -> RecordedError {
    RecordedError::Fit {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Reads, prepares and classifies one file.
pub fn fit_file(path: &Path, s: &RecordedSettings) -> Result<FileFit, RecordedError> {
    let data = data::load(path, &s.load).map_err(|error| RecordedError::Data {
        path: path.to_path_buf(),
        error,
    })?;
    fit_loaded(path, data, s)
}

/// Classifies one prepared series (`path` names it in messages).
pub fn fit_loaded(
    path: &Path,
    data: data::Loaded,
    s: &RecordedSettings,
) -> Result<FileFit, RecordedError> {
    let p = &data.prepared;
    if p.t.len() < s.fit.min_samples {
        return Err(fit_error(
            path,
            format!(
                "only {} data rows in column '{}', at least {} are needed",
                p.t.len(),
                data.q_name,
                s.fit.min_samples
            ),
        ));
    }
    let mut fit = s.fit.clone();
    fit.window = match s.start {
        Start::FromPeakVelocity => Window::FromPeakVelocity,
        Start::From(from) => Window::From(p.t[0] + from),
        Start::Whole => Window::Whole,
    };
    let measured = match (&p.qdot, &data.qdot_name) {
        (Some(d), Some(n)) => Some((d.as_slice(), n.as_str())),
        _ => None,
    };
    let record = Record {
        t: &p.t,
        q: &p.q,
        qdot: measured.map(|(d, _)| d),
    };
    let sg = SavitzkyGolay {
        half_width: s.sg_half_width,
        ..SavitzkyGolay::default()
    };
    let rs = RecordSettings {
        fit,
        derivative: sg,
        ..RecordSettings::default()
    };
    let q_name = &data.q_name;
    let c = classify_record(&record, &rs).map_err(|e| match e {
        FitError::ConstantSignal { .. } => fit_error(
            path,
            format!("column '{q_name}' is constant in the fit window: nothing to fit"),
        ),
        FitError::TooFewSamples { found, needed } => fit_error(
            path,
            format!(
                "column '{q_name}': the fit window has {found} rows, at least {needed} are needed"
            ),
        ),
        FitError::WindowOutside { first, last, .. } => RecordedError::WindowOutside {
            path: path.to_path_buf(),
            from: match s.start {
                Start::From(f) => f,
                _ => 0.0,
            },
            time: data.time_name.clone(),
            span: last - first,
        },
        other => fit_error(path, other.to_string()),
    })?;
    let (qdot, velocity) = match (measured, c.velocity) {
        (Some((d, name)), _) => (d.to_vec(), Velocity::Column(name.to_string())),
        (
            None,
            VelocitySource::SavitzkyGolay {
                half_width, degree, ..
            },
        ) => {
            let sg = SavitzkyGolay {
                half_width: Some(half_width),
                degree,
            };
            let d = derivative(&p.t, &p.q, &sg)
                .map_err(|e| fit_error(path, format!("column '{q_name}': {e}")))?;
            (d, Velocity::Estimated { half_width, degree })
        }
        (None, VelocitySource::Measured) => {
            return Err(fit_error(path, "a measured velocity without a column"));
        }
    };
    Ok(FileFit {
        path: path.to_path_buf(),
        data,
        velocity,
        qdot,
        c,
    })
}

/// The trial-averaged portrait of several fitted files (each aligned at its window start) and
/// its classification over the whole averaged grid: position only (the templates fitted to the
/// mean `q`, as for one file) unless every file has a measured velocity, whose mean is then
/// fitted too.
pub fn average(
    fits: &[FileFit],
    fit: &FitSettings,
) -> Result<(Averaged, Classification), RecordedError> {
    let trials: Vec<Trial<'_>> = fits
        .iter()
        .map(|f| Trial {
            t: &f.data.prepared.t,
            q: &f.data.prepared.q,
            qdot: &f.qdot,
            start: f.c.classification.window.start_index,
        })
        .collect();
    let m = average_trials(&trials, &AverageSettings::default())
        .map_err(|e| RecordedError::Average(AverageFailure::Data(e)))?;
    let settings = FitSettings {
        window: Window::Whole,
        ..fit.clone()
    };
    let err = |e: FitError| RecordedError::Average(AverageFailure::Fit(e));
    let c = if average_velocity_measured(fits) {
        classify(&Portrait::new(&m.t, &m.q, &m.qdot), &settings).map_err(err)?
    } else {
        let record = Record {
            t: &m.t,
            q: &m.q,
            qdot: None,
        };
        let rs = RecordSettings {
            fit: settings,
            ..RecordSettings::default()
        };
        classify_record(&record, &rs).map_err(err)?.classification
    };
    Ok((m, c))
}

/// Whether an average of `fits` has a measured mean velocity (every file measured one).
pub fn average_velocity_measured(fits: &[FileFit]) -> bool {
    fits.iter()
        .all(|f| matches!(f.velocity, Velocity::Column(_)))
}

/// A study's baseline portrait from recordings (`[[study]] baseline = { files = [...] }`):
/// steps 1-2 from the experiment, steps 3-5 from the model, as in the paper's section V.
#[derive(Debug, Clone)]
pub struct RecordedBaseline {
    /// Each file classified.
    pub files: Vec<FileFit>,
    /// With several files: the trial-averaged portrait and its classification.
    pub average: Option<(Averaged, Classification)>,
    /// How each record's window starts (and the trials are aligned).
    pub start: Start,
    /// The files as the problem names them (relative to it), for reports.
    pub labels: Vec<String>,
}

impl RecordedBaseline {
    /// Classifies `paths` (and their average, with several); `labels` name them in reports.
    pub fn load(
        paths: &[PathBuf],
        labels: Vec<String>,
        s: &RecordedSettings,
    ) -> Result<Self, RecordedError> {
        let files = paths
            .iter()
            .map(|p| fit_file(p, s))
            .collect::<Result<Vec<_>, _>>()?;
        let average = if files.len() > 1 {
            Some(average(&files, &s.fit)?)
        } else {
            None
        };
        Ok(RecordedBaseline {
            files,
            average,
            start: s.start,
            labels,
        })
    }

    /// The classification the study goes by: the average's with several files, else the file's.
    pub fn classification(&self) -> &Classification {
        match &self.average {
            Some((_, c)) => c,
            None => &self.files[0].c.classification,
        }
    }

    /// The decided class.
    pub fn class(&self) -> crate::fit::Family {
        self.classification().best
    }

    /// The portrait the class was read from, `(t, q, qdot)`: the average's, or the file's.
    pub fn portrait(&self) -> (&[f64], &[f64], &[f64]) {
        match &self.average {
            Some((m, _)) => (&m.t, &m.q, &m.qdot),
            None => {
                let f = &self.files[0];
                (&f.data.prepared.t, &f.data.prepared.q, &f.qdot)
            }
        }
    }

    /// The result document's summary; `model` is the model's baseline class per disturbance.
    pub fn summary(&self, model: &[Option<crate::fit::Family>]) -> RecordedSummary {
        let class = self.class();
        let params = |c: &Classification| {
            c.best_fit()
                .params
                .iter()
                .map(|(n, v)| ((*n).to_string(), *v))
                .collect()
        };
        RecordedSummary {
            files: self
                .files
                .iter()
                .zip(&self.labels)
                .map(|(f, label)| RecordedFileSummary {
                    file: label.clone(),
                    format: f.data.format.to_string(),
                    samples: f.c.classification.window.samples,
                    window_start: f.c.classification.window.start_time,
                    class: f.c.best(),
                    confidence: f.c.confidence,
                    ambiguous: f.c.ambiguous.clone(),
                    params: params(&f.c.classification),
                    velocity: f.velocity.clone(),
                    noise_q: f.c.noise.q,
                })
                .collect(),
            average: self.average.as_ref().map(|(m, c)| RecordedAverage {
                trials: m.trials,
                dt: m.dt,
                samples: m.t.len(),
                duration: m.duration,
                spread: m.spread,
                class: c.best,
            }),
            alignment: self.start,
            class,
            params: params(self.classification()),
            rule: self.classification().rule,
            model_classes: model.to_vec(),
            model_agrees: model.iter().all(|c| *c == Some(class)),
        }
    }
}

/// What a recorded baseline reports (`recorded_baseline` in a study's result).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecordedSummary {
    /// Each file.
    pub files: Vec<RecordedFileSummary>,
    /// With several files: the average.
    pub average: Option<RecordedAverage>,
    /// How each window starts and the trials are aligned.
    pub alignment: Start,
    /// The decided class: the reference for step 3's ranking and step 5's class constraint.
    pub class: crate::fit::Family,
    /// The decided template's parameters.
    pub params: std::collections::BTreeMap<String, f64>,
    /// The decision rule.
    pub rule: crate::fit::DecisionRule,
    /// The model's baseline class per disturbance (its simulated portraits).
    pub model_classes: Vec<Option<crate::fit::Family>>,
    /// Whether the model's baseline has the recorded class at every disturbance.
    pub model_agrees: bool,
}

/// One recording of a recorded baseline.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecordedFileSummary {
    /// The file.
    pub file: String,
    /// Its format.
    pub format: String,
    /// Samples in the fit window.
    pub samples: usize,
    /// The window's first time (s, in the record's clock after preparation).
    pub window_start: f64,
    /// Its class.
    pub class: crate::fit::Family,
    /// The decision's confidence (0..1).
    pub confidence: f64,
    /// Classes it cannot tell apart from the decided one.
    pub ambiguous: Vec<crate::fit::Family>,
    /// The decided template's parameters.
    pub params: std::collections::BTreeMap<String, f64>,
    /// Where the velocity came from.
    pub velocity: Velocity,
    /// Estimated noise of q about the template (the file's unit after preparation).
    pub noise_q: f64,
}

/// The trial average of a recorded baseline.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecordedAverage {
    /// Trials averaged.
    pub trials: usize,
    /// Grid step (s).
    pub dt: f64,
    /// Grid samples.
    pub samples: usize,
    /// Grid length (s).
    pub duration: f64,
    /// Spread of the trials about their mean (relative RMS).
    pub spread: f64,
    /// The average's class.
    pub class: crate::fit::Family,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignments_and_velocity_sources_write_their_documented_text() {
        for (s, text) in [
            (Start::FromPeakVelocity, "from_peak_velocity"),
            (Start::From(0.356), "from 0.356 s"),
            (Start::Whole, "record start"),
        ] {
            assert_eq!(serde_json::to_value(s).unwrap(), text);
            assert_eq!(serde_json::from_value::<Start>(text.into()).unwrap(), s);
        }
        for (v, text) in [
            (Velocity::Column("qd".into()), "column 'qd'"),
            (Velocity::Averaged, "trial average"),
            (
                Velocity::Estimated {
                    half_width: 15,
                    degree: 3,
                },
                "none measured: templates fitted to the position; Savitzky-Golay derivative for C (degree 3, 31 samples)",
            ),
        ] {
            assert_eq!(v.to_string(), text);
            assert_eq!(text.parse::<Velocity>().unwrap(), v);
        }
        assert!("from soon".parse::<Start>().is_err());
        assert!("column qd".parse::<Velocity>().is_err());
    }
}
