//! `[[study]] baseline = { files = [...] }` -> [`RecordedBaseline`]: the recordings read,
//! prepared and classified at load (so `check` finds a bad file), with every error located at
//! the key that names the file or setting.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use toml::Spanned;

use super::error::{ProblemError, Source};
use super::spec::RecordedBaselineSpec;
use crate::data::{
    AngleUnit, ColumnRef, Equilibrium, LoadSettings, PrepareSettings, ReadOptions, Selection,
};
use crate::fit::FitSettings;
use crate::options::Field;
use crate::recorded::{RecordedBaseline, RecordedError, RecordedSettings, Start};

/// Most files of one recorded baseline.
pub const MAX_FILES: usize = 1000;

fn column(c: &Option<Spanned<String>>) -> Option<ColumnRef> {
    c.as_ref().map(|s| {
        s.get_ref()
            .parse::<ColumnRef>()
            .unwrap_or_else(|e| match e {})
    })
}

fn angle_unit(
    src: &Source<'_>,
    base: &str,
    b: &RecordedBaselineSpec,
) -> Result<AngleUnit, ProblemError> {
    match &b.unit {
        None => Ok(AngleUnit::Auto),
        Some(u) => match u.get_ref().as_str() {
            "auto" => Ok(AngleUnit::Auto),
            "degrees" | "deg" => Ok(AngleUnit::Degrees),
            "radians" | "rad" => Ok(AngleUnit::Radians),
            other => Err(src.at(
                u.span(),
                format!("{base}.unit"),
                format!("expected \"auto\", \"degrees\" or \"radians\", not {other:?}"),
            )),
        },
    }
}

fn equilibrium(
    src: &Source<'_>,
    base: &str,
    b: &RecordedBaselineSpec,
) -> Result<Option<Equilibrium>, ProblemError> {
    let Some(e) = &b.equilibrium else {
        return Ok(None);
    };
    let bad = || {
        src.at(
            e.span(),
            format!("{base}.equilibrium"),
            "expected a finite number (in the file's unit) or \"auto\"",
        )
    };
    match e.get_ref() {
        toml::Value::String(s) if s == "auto" => Ok(Some(Equilibrium::Auto)),
        toml::Value::Float(x) if x.is_finite() => Ok(Some(Equilibrium::Value(*x))),
        toml::Value::Integer(i) => Ok(Some(Equilibrium::Value(*i as f64))),
        _ => Err(bad()),
    }
}

fn seconds(
    src: &Source<'_>,
    key: String,
    v: &Option<Spanned<f64>>,
) -> Result<Option<f64>, ProblemError> {
    match v {
        Some(s) if !(s.get_ref().is_finite() && *s.get_ref() >= 0.0) => Err(src.at(
            s.span(),
            key,
            "expected a finite number of seconds >= 0 from the record's start",
        )),
        Some(s) => Ok(Some(*s.get_ref())),
        None => Ok(None),
    }
}

/// The reading and fitting settings of a recorded baseline, checked.
fn settings(
    src: &Source<'_>,
    base: &str,
    b: &RecordedBaselineSpec,
    fit: &FitSettings,
) -> Result<RecordedSettings, ProblemError> {
    let from = seconds(src, format!("{base}.from"), &b.from)?;
    let to = seconds(src, format!("{base}.to"), &b.to)?;
    if let (Some(f), Some(t), Some(ts)) = (from, to, &b.to)
        && t <= f
    {
        return Err(src.at(
            ts.span(),
            format!("{base}.to"),
            format!("{t} s must come after from = {f} s"),
        ));
    }
    let start = match (b.from_peak_velocity.unwrap_or(false), from) {
        (true, Some(_)) => {
            return Err(src.key(
                format!("{base}.from"),
                "from and from_peak_velocity = true cannot both be set",
            ));
        }
        (true, None) => Start::FromPeakVelocity,
        (false, Some(f)) => Start::From(f),
        (false, None) => Start::Whole,
    };
    Ok(RecordedSettings {
        load: LoadSettings {
            read: ReadOptions {
                topic: b.topic.clone(),
                joint: b.joint.clone(),
            },
            selection: Selection {
                time: column(&b.time),
                q: column(&b.q),
                qdot: column(&b.qdot),
            },
            prepare: PrepareSettings {
                angle_unit: angle_unit(src, base, b)?,
                unwrap: b.unwrap.unwrap_or(false),
                equilibrium: equilibrium(src, base, b)?,
                to,
            },
        },
        start,
        fit: fit.clone(),
        sg_half_width: None,
    })
}

/// Reads and classifies the recordings of `study[si].baseline` (paths relative to `dir`).
pub fn build_recorded(
    src: &Source<'_>,
    dir: Option<&Path>,
    si: usize,
    spec: &Spanned<RecordedBaselineSpec>,
    fit: &FitSettings,
) -> Result<Arc<RecordedBaseline>, ProblemError> {
    let base = format!("study[{si}].baseline");
    let b = spec.get_ref();
    let files = b.files.get_ref();
    if files.is_empty() || files.len() > MAX_FILES {
        return Err(src.at(
            b.files.span(),
            format!("{base}.files"),
            format!("expected 1 to {MAX_FILES} recordings"),
        ));
    }
    let settings = settings(src, &base, b, fit)?;
    let paths: Vec<PathBuf> = files
        .iter()
        .map(|f| match dir {
            Some(d) => d.join(f.get_ref()),
            None => PathBuf::from(f.get_ref()),
        })
        .collect();
    let labels = files.iter().map(|f| f.get_ref().clone()).collect();
    // The baseline's options are keys of the table: `study[0].baseline.to`.
    let keys = |f: Field| match f {
        Field::WindowFrom => format!("{base}.from"),
        Field::WindowTo => format!("{base}.to"),
        other => format!("{base}.{other}"),
    };
    RecordedBaseline::load(&paths, labels, &settings)
        .map(Arc::new)
        .map_err(|e| {
            let at = match &e {
                RecordedError::Data { path, .. }
                | RecordedError::Fit { path, .. }
                | RecordedError::WindowOutside { path, .. } => paths.iter().position(|p| p == path),
                RecordedError::Average(_) => None,
            };
            match at {
                Some(j) => src.at(
                    files[j].span(),
                    format!("{base}.files[{j}]"),
                    e.render(&keys),
                ),
                None => src.at(
                    b.files.span(),
                    format!("{base}.files"),
                    format!("the trial average: {e}"),
                ),
            }
        })
}
