//! The batch summary: `summary.json` (every job's metadata, per-study figures and full result),
//! `summary.csv` (a header, then one row per job and study, for pandas or MATLAB) and the table
//! printed on stdout. All three are built from the jobs' result lines, parsed, in job order: the
//! unsharded batch and a merge of shards feed the same lines and so write the same bytes. No
//! timing is included.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::BatchError;
use crate::report::csv::CsvText;
use crate::study::{RunResult, StudyResult};

/// A job's result line, parsed through the same types that wrote it.
#[derive(Debug, Clone, Deserialize)]
pub struct Record {
    /// Job id.
    pub job: usize,
    /// Job hash.
    pub hash: String,
    /// Job name.
    pub name: String,
    /// Problem file name.
    pub source: String,
    /// Varied key paths and values.
    pub variant: Map<String, Value>,
    /// The run's result document (without timing).
    pub result: RunResult,
}

/// The per-study figures of a job (one CSV row, one table row).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize)]
pub struct StudyRow {
    /// Study index within the job.
    pub study: usize,
    /// DoF.
    pub dof: String,
    /// Component (or `matrix`).
    pub component: String,
    /// Tuned parameter.
    pub parameter: String,
    /// Class of the baseline portrait.
    pub baseline_class: Option<crate::fit::Family>,
    /// Baseline J.
    pub baseline_J: Option<f64>,
    /// Optimal parameter value.
    pub optimum_value: Option<f64>,
    /// J at the optimum.
    pub optimum_J: Option<f64>,
    /// J reduction against the baseline (%).
    pub J_reduction_pct: Option<f64>,
    /// RMS u reduction against the baseline (%).
    pub rms_u_reduction_pct: Option<f64>,
    /// Class at the optimum.
    pub optimum_class: Option<crate::fit::Family>,
    /// Acceptable range, low end.
    pub acceptable_lo: Option<f64>,
    /// Acceptable range, high end.
    pub acceptable_hi: Option<f64>,
    /// Optimum verified.
    pub verified: bool,
    /// Failed trials over the sweep.
    pub failed_trials: usize,
    /// Trials over the sweep.
    pub trials: usize,
}

#[derive(Serialize)]
struct JobSummary<'a> {
    job: usize,
    name: &'a str,
    source: &'a str,
    hash: &'a str,
    variant: &'a Map<String, Value>,
    studies: &'a [StudyRow],
    result: &'a RunResult,
}

#[derive(Serialize)]
struct SummaryDoc<'a> {
    version: &'a str,
    study_hash: &'a str,
    jobs: usize,
    results: Vec<JobSummary<'a>>,
    /// The pairs and combinations of an exploration (jobs with `explore.dof`), ranked as
    /// `codesign run` ranks its `designs` (without the skipped ones, which are not jobs).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    designs: Vec<crate::explore::Design>,
}

/// The designs of the exploration jobs among `records`, ranked best first; a combination (a
/// job with `explore.singles`) lists its parts and what it adds over its best part, from its
/// singles' results ([`crate::explore::combine::design_parts`]).
pub fn designs(records: &[Record]) -> Vec<crate::explore::Design> {
    use crate::explore::{Design, combine};
    let design = |r: &Record| {
        r.result
            .studies
            .first()
            .map(|s| Design::of_study(s.clone(), None, None))
    };
    let by_id: std::collections::BTreeMap<usize, &Record> =
        records.iter().map(|r| (r.job, r)).collect();
    let mut v: Vec<(Design, ())> = records
        .iter()
        .filter(|r| r.variant.contains_key("explore.dof"))
        .filter_map(|r| {
            let mut d = design(r)?;
            if let Some(Value::Array(ids)) = r.variant.get("explore.singles") {
                let parts: Vec<Design> = ids
                    .iter()
                    .filter_map(|id| by_id.get(&(id.as_u64()? as usize)))
                    .filter_map(|s| design(s))
                    .collect();
                let parts: Vec<&Design> = parts.iter().collect();
                d.components = combine::design_parts(&parts, &d);
                d.over_best_part = combine::over_best_part(&parts, d.j);
            }
            Some((d, ()))
        })
        .collect();
    crate::explore::design::rank(&mut v);
    v.into_iter().map(|(d, ())| d).collect()
}

/// The three renderings of a batch's results.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// `summary.json`.
    pub json: String,
    /// `summary.csv`.
    pub csv: String,
    /// The table for stdout.
    pub table: String,
}

fn study_row(i: usize, s: &StudyResult) -> StudyRow {
    let (mut failed, mut trials) = (0, 0);
    for d in s.sweep.iter().flat_map(|r| &r.per_disturbance) {
        failed += d.failures;
        trials += d.trials;
    }
    let opt = s.optimum.as_ref();
    StudyRow {
        study: i,
        dof: s.dof.clone(),
        component: s.component.clone(),
        parameter: s.parameter.clone(),
        baseline_class: s.baseline.class,
        baseline_J: s.baseline.j,
        optimum_value: opt.map(|o| o.value),
        optimum_J: opt.map(|o| o.j),
        J_reduction_pct: opt.map(|o| o.reduction_pct),
        rms_u_reduction_pct: opt.map(|o| o.rms_u_reduction_pct),
        optimum_class: opt.and_then(|o| o.class),
        acceptable_lo: s.acceptable_range.map(|r| r[0]),
        acceptable_hi: s.acceptable_range.map(|r| r[1]),
        verified: s.verified,
        failed_trials: failed,
        trials,
    }
}

/// Builds the summary from result lines in job order.
pub fn build(version: &str, study_hash: &str, lines: &[String]) -> Result<Summary, BatchError> {
    let mut records = Vec::with_capacity(lines.len());
    let mut rows = Vec::with_capacity(lines.len());
    for (k, l) in lines.iter().enumerate() {
        let rec: Record = serde_json::from_str(l)
            .map_err(|e| BatchError::Input(format!("result of job {k}: {e}")))?;
        let r: Vec<StudyRow> = rec
            .result
            .studies
            .iter()
            .enumerate()
            .map(|(i, s)| study_row(i, s))
            .collect();
        records.push(rec);
        rows.push(r);
    }
    let designs = designs(&records);
    let doc = SummaryDoc {
        version,
        study_hash,
        jobs: records.len(),
        designs: designs.clone(),
        results: records
            .iter()
            .zip(&rows)
            .map(|(r, s)| JobSummary {
                job: r.job,
                name: &r.name,
                source: &r.source,
                hash: &r.hash,
                variant: &r.variant,
                studies: s,
                result: &r.result,
            })
            .collect(),
    };
    let mut json = serde_json::to_string_pretty(&doc)
        .map_err(|e| BatchError::Internal(format!("cannot encode the summary: {e}")))?;
    json.push('\n');
    let mut table = table(&records, &rows);
    if let Some(d) = designs.first() {
        table.push_str(&best_line(d));
    }
    Ok(Summary {
        json,
        csv: csv(&records, &rows),
        table,
    })
}

/// The file names [`write()`] writes.
pub const FILES: [&str; 2] = ["summary.json", "summary.csv"];

/// Writes `summary.json` and `summary.csv` into `dir` atomically (after removing the temporary
/// files of them that a killed run left); returns their paths.
pub fn write(dir: &Path, s: &Summary) -> Result<[PathBuf; 2], BatchError> {
    crate::atomic::remove_stale(dir, |n| FILES.contains(&n)).map_err(|e| BatchError::io(dir, e))?;
    let j = dir.join(FILES[0]);
    let c = dir.join(FILES[1]);
    crate::atomic::write(&j, s.json.as_bytes()).map_err(|e| BatchError::io(&j, e))?;
    crate::atomic::write(&c, s.csv.as_bytes()).map_err(|e| BatchError::io(&c, e))?;
    Ok([j, c])
}

/// A number as CSV text: shortest round-trip form, empty for none.
fn num(x: Option<f64>) -> String {
    x.map(crate::format::round_trip).unwrap_or_default()
}

/// A JSON value as CSV text.
fn value_text(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => i.to_string(),
            (None, Some(f)) => crate::format::round_trip(f),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn csv(records: &[Record], rows: &[Vec<StudyRow>]) -> String {
    let keys: BTreeSet<&String> = records.iter().flat_map(|r| r.variant.keys()).collect();
    let mut head: Vec<String> = ["job", "name", "source", "hash"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    head.extend(keys.iter().map(|k| k.to_string()));
    head.extend(
        [
            "study",
            "dof",
            "component",
            "parameter",
            "baseline_class",
            "baseline_J",
            "optimum_value",
            "optimum_J",
            "J_reduction_pct",
            "rms_u_reduction_pct",
            "optimum_class",
            "acceptable_lo",
            "acceptable_hi",
            "verified",
            "failed_trials",
            "trials",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    let mut out = CsvText::new();
    out.row(&head);
    for (r, studies) in records.iter().zip(rows) {
        let mut lead = vec![
            r.job.to_string(),
            r.name.clone(),
            r.source.clone(),
            r.hash.clone(),
        ];
        lead.extend(
            keys.iter()
                .map(|k| r.variant.get(*k).map(value_text).unwrap_or_default()),
        );
        if studies.is_empty() {
            let mut cells = lead.clone();
            cells.extend(std::iter::repeat_n(String::new(), 16));
            out.row(&cells);
        }
        for s in studies {
            let mut cells = lead.clone();
            cells.extend([
                s.study.to_string(),
                s.dof.clone(),
                s.component.clone(),
                s.parameter.clone(),
                s.baseline_class.map(|c| c.to_string()).unwrap_or_default(),
                num(s.baseline_J),
                num(s.optimum_value),
                num(s.optimum_J),
                num(s.J_reduction_pct),
                num(s.rms_u_reduction_pct),
                s.optimum_class.map(|c| c.to_string()).unwrap_or_default(),
                num(s.acceptable_lo),
                num(s.acceptable_hi),
                s.verified.to_string(),
                s.failed_trials.to_string(),
                s.trials.to_string(),
            ]);
            out.row(&cells);
        }
    }
    out.finish()
}

/// The exploration's winner in one line.
fn best_line(d: &crate::explore::Design) -> String {
    if !d.improves() {
        return "best design: none improves on the unadapted loop\n".into();
    }
    format!(
        "best design: {} at {}, {}: J = {:.4} ({:.1}% lower)\n",
        d.component,
        d.dof,
        crate::report::figures::param_label(
            &d.parameters.join(","),
            d.values.as_deref().unwrap_or(&[])
        ),
        d.j.unwrap_or(f64::NAN),
        d.reduction_pct.unwrap_or(0.0)
    )
}

fn table(records: &[Record], rows: &[Vec<StudyRow>]) -> String {
    let mut cells: Vec<[String; 7]> = vec![[
        "job".into(),
        "name".into(),
        "class".into(),
        "optimum".into(),
        "J red.".into(),
        "acceptable range".into(),
        "failed".into(),
    ]];
    let f4 = |x: Option<f64>| crate::format::fixed_or_na(x, 4);
    for (r, studies) in records.iter().zip(rows) {
        if studies.is_empty() {
            cells.push([
                r.job.to_string(),
                r.name.clone(),
                "-".into(),
                "(no study)".into(),
                "-".into(),
                "-".into(),
                "-".into(),
            ]);
        }
        for s in studies {
            let name = if studies.len() > 1 {
                format!("{} ({})", r.name, s.dof)
            } else {
                r.name.clone()
            };
            let optimum = match s.optimum_value {
                Some(v) => format!("{} = {v:.4}", s.parameter),
                None => "none".into(),
            };
            let red = match s.J_reduction_pct {
                Some(p) => format!("{p:.1}%"),
                None => "-".into(),
            };
            let range = match (s.acceptable_lo, s.acceptable_hi) {
                (None, None) => "-".into(),
                (a, b) => format!("[{}, {}]", f4(a), f4(b)),
            };
            cells.push([
                r.job.to_string(),
                name,
                s.baseline_class
                    .map_or_else(|| "N/A".into(), |c| c.to_string()),
                optimum,
                red,
                range,
                format!("{}/{}", s.failed_trials, s.trials),
            ]);
        }
    }
    let mut w = [0usize; 7];
    for row in &cells {
        for (k, c) in row.iter().enumerate() {
            w[k] = w[k].max(c.chars().count());
        }
    }
    let mut out = String::new();
    for row in &cells {
        let mut l = String::new();
        for (k, c) in row.iter().enumerate() {
            let pad = w[k] - c.chars().count();
            // Numbers right-aligned, text left-aligned.
            if matches!(k, 0 | 4 | 6) {
                l.push_str(&" ".repeat(pad));
                l.push_str(c);
            } else {
                l.push_str(c);
                l.push_str(&" ".repeat(pad));
            }
            l.push_str("  ");
        }
        out.push_str(l.trim_end());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A result line of the report tests' sample run, with or without its optimum.
    fn line(job: usize, theta: f64, with_optimum: bool) -> String {
        let (mut r, _) = crate::report::tests::sample();
        if !with_optimum {
            r.studies[0].optimum = None;
        }
        let result = serde_json::to_string(&r).unwrap();
        format!(
            r#"{{"job":{job},"hash":"h{job}","name":"p[{job}]","source":"p.toml","variant":{{"disturbance[0].initial.theta":{theta}}},"result":{result}}}"#
        )
    }

    #[test]
    fn csv_json_and_table_hold_one_row_per_job_and_study() {
        let lines = vec![line(0, 0.1, true), line(1, 0.2, false)];
        let s = build("9.9.9", "abc", &lines).unwrap();
        let csv: Vec<&str> = s.csv.lines().collect();
        assert_eq!(csv.len(), 3);
        assert!(csv[0].starts_with("job,name,source,hash,disturbance[0].initial.theta,study,"));
        assert_eq!(
            csv[1],
            "0,p[0],p.toml,h0,0.1,0,knee,torsion_spring,k,spiral,2.0,1.0,1.2,40.0,22.54,spiral,0.1,1.3,true,1,12"
        );
        assert!(
            csv[2].contains(",k,spiral,2.0,,,,,,0.1,1.3,true,1,12"),
            "{}",
            csv[2]
        );
        let v: Value = serde_json::from_str(&s.json).unwrap();
        assert_eq!(v["jobs"], 2);
        assert_eq!(v["results"][0]["studies"][0]["J_reduction_pct"], 40.0);
        assert!(v.get("timing").is_none());
        assert!(s.table.contains("k = 1.0000") && s.table.contains("40.0%"));
        assert!(s.table.contains("1/12"));
        // Same lines, same bytes.
        assert_eq!(build("9.9.9", "abc", &lines).unwrap(), s);
    }

    #[test]
    fn a_bad_line_is_an_error() {
        assert!(build("1", "h", &["{".to_string()]).is_err());
        assert!(build("1", "h", &[r#"{"job":0}"#.to_string()]).is_err());
        // a result document that is not one
        let bad = line(0, 0.1, true).replace("\"studies\":[", "\"studies\":[7,");
        assert!(build("1", "h", &[bad]).is_err());
    }
}
