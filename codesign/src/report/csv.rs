//! `sweep.csv` (one line per sweep row and disturbance) and `trials.csv` (one line per trial
//! of the baseline, every sweep value and the optimum). With `[[environment]]`, `sweep.csv`
//! ends in a `J <environment>` column per environment and `trials.csv` in an `environment`
//! column; without, the headers are [`SWEEP_HEADER`] and [`TRIALS_HEADER`].
//!
//! Written with the `csv` crate (RFC 4180 quoting where needed); numbers in Rust's shortest
//! round-trip form; an empty cell for a missing value (a failed trial's J, an N/A mean); several
//! parameter values joined by `;`. [`CsvText`] is the writer every CSV output of the tool uses.

use crate::study::evaluate::EvalPoint;
use crate::study::{RunResult, StudyOutput};

/// A CSV document in memory.
pub struct CsvText(csv::Writer<Vec<u8>>);

impl Default for CsvText {
    fn default() -> Self {
        CsvText(
            csv::WriterBuilder::new()
                .flexible(true)
                .terminator(csv::Terminator::Any(b'\n'))
                .from_writer(Vec::new()),
        )
    }
}

impl CsvText {
    /// An empty document.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends one record.
    pub fn row<I, S>(&mut self, cells: I)
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        // Writing into memory cannot fail (records may differ in length: flexible).
        let _ = self.0.write_record(cells);
    }

    /// The text.
    pub fn finish(self) -> String {
        let bytes = self.0.into_inner().unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }
}

/// Header of `sweep.csv`.
pub const SWEEP_HEADER: &str = "study,dof,component,parameter,value,values,row_J,row_J_std,row_rms_u,row_class,feasible,\
class_preserved,spectral_abscissa,J_codesign,disturbance,J,J_std,rms_u,failures,trials,class,reasons";

/// Header of `trials.csv`.
pub const TRIALS_HEADER: &str = "study,dof,point,value,values,disturbance,trial,J,j_state,j_input,rms_u,t_settle,settled,failure,failed_at";

fn f(x: f64) -> String {
    crate::format::plain(x)
}

fn opt(x: Option<f64>) -> String {
    x.map(f).unwrap_or_default()
}

fn values(v: &[f64]) -> String {
    v.iter().map(|x| f(*x)).collect::<Vec<_>>().join(";")
}

/// `sweep.csv`: a line per (sweep row, disturbance); a row without disturbance statistics gets
/// one line with the disturbance columns empty.
pub fn sweep_csv(result: &RunResult) -> String {
    let mut out = CsvText::new();
    let envs = environment_names(result);
    let mut header: Vec<String> = SWEEP_HEADER.split(',').map(String::from).collect();
    header.extend(envs.iter().map(|e| format!("J {e}")));
    out.row(&header);
    for (i, s) in result.studies.iter().enumerate() {
        for r in &s.sweep {
            // with [[environment]]: the row's J in each environment, after the disturbance's
            let env_j: Vec<String> = (0..envs.len())
                .map(|k| opt(r.environments.get(k).and_then(|e| e.j)))
                .collect();
            let row = [
                i.to_string(),
                s.dof.clone(),
                s.component.clone(),
                s.parameter.clone(),
                f(r.value),
                values(&r.values),
                opt(r.j),
                opt(r.j_std),
                opt(r.rms_u),
                r.class.map(|c| c.name().to_string()).unwrap_or_default(),
                r.feasible.to_string(),
                r.class_preserved.to_string(),
                f(r.spectral_abscissa),
                opt(r.j_codesign),
            ];
            if r.per_disturbance.is_empty() {
                let mut cells = row.to_vec();
                cells.extend(std::iter::repeat_n(String::new(), 8));
                cells.extend(env_j.iter().cloned());
                out.row(&cells);
            }
            for d in &r.per_disturbance {
                let mut cells = row.to_vec();
                cells.extend([
                    d.name.clone(),
                    opt(d.j_mean),
                    opt(d.j_std),
                    opt(d.rms_u),
                    d.failures.to_string(),
                    d.trials.to_string(),
                    d.class.map(|c| c.name().to_string()).unwrap_or_default(),
                    d.reasons
                        .iter()
                        .map(ToString::to_string)
                        .collect::<Vec<_>>()
                        .join("; "),
                ]);
                cells.extend(env_j.iter().cloned());
                out.row(&cells);
            }
        }
    }
    out.finish()
}

/// The environments' names (`[[environment]]`, the same in every study), empty without.
fn environment_names(result: &RunResult) -> Vec<String> {
    result
        .studies
        .first()
        .map(|s| {
            s.baseline
                .environments
                .iter()
                .map(|e| e.name.clone())
                .collect()
        })
        .unwrap_or_default()
}

fn trials_of(
    out: &mut CsvText,
    study: usize,
    dof: &str,
    point: &str,
    e: &EvalPoint,
    with_env: bool,
) {
    for t in &e.trials {
        let dist = e
            .per_disturbance
            .get(t.disturbance)
            .map_or_else(|| t.disturbance.to_string(), |d| d.name.clone());
        let c = t.cost.as_ref();
        let mut cells = vec![
            study.to_string(),
            dof.to_string(),
            point.to_string(),
            e.values.first().map(|v| f(*v)).unwrap_or_default(),
            values(&e.values),
            dist,
            t.trial.to_string(),
            opt(c.map(|c| c.j)),
            opt(c.map(|c| c.j_state)),
            opt(c.map(|c| c.j_input)),
            opt(c.map(|c| c.rms_u)),
            opt(c.map(|c| c.t_settle)),
            c.map(|c| c.settled.to_string()).unwrap_or_default(),
            t.failure
                .as_ref()
                .map(ToString::to_string)
                .unwrap_or_default(),
            opt(t.failed_at),
        ];
        if with_env {
            cells.push(t.environment.clone().unwrap_or_default());
        }
        out.row(&cells);
    }
}

/// `trials.csv`: every trial of each study's baseline (`point` = `baseline`), sweep values
/// (`sweep`) and optimum (`optimum`), in that order. `outputs[i]` belongs to
/// `result.studies[i]`.
pub fn trials_csv(result: &RunResult, outputs: &[StudyOutput]) -> String {
    let mut out = CsvText::new();
    let with_env = !environment_names(result).is_empty();
    let mut header: Vec<&str> = TRIALS_HEADER.split(',').collect();
    if with_env {
        header.push("environment");
    }
    out.row(&header);
    for (i, (s, o)) in result.studies.iter().zip(outputs).enumerate() {
        trials_of(&mut out, i, &s.dof, "baseline", &o.baseline, with_env);
        for e in &o.sweep {
            trials_of(&mut out, i, &s.dof, "sweep", e, with_env);
        }
        if let Some(e) = &o.optimum {
            trials_of(&mut out, i, &s.dof, "optimum", e, with_env);
        }
    }
    out.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Splits one CSV line into fields (RFC 4180 quoting).
    fn split(line: &str) -> Vec<String> {
        let mut v = vec![String::new()];
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', true) if chars.peek() == Some(&'"') => {
                    chars.next();
                    v.last_mut().unwrap().push('"');
                }
                ('"', _) => quoted = !quoted,
                (',', false) => v.push(String::new()),
                _ => v.last_mut().unwrap().push(c),
            }
        }
        v
    }

    #[test]
    fn fields_are_quoted_as_rfc_4180_says() {
        let mut c = CsvText::new();
        c.row(["a", "a,b", "say \"x\"", "", "two\nlines"]);
        c.row(["1"]);
        assert_eq!(
            c.finish(),
            "a,\"a,b\",\"say \"\"x\"\"\",,\"two\nlines\"\n1\n"
        );
    }

    #[test]
    fn sweep_rows_count() {
        let (r, _) = crate::report::tests::sample();
        let s = sweep_csv(&r);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], SWEEP_HEADER);
        assert_eq!(lines.len(), 1 + 3 * 2, "3 sweep rows x 2 disturbances");
        let n = SWEEP_HEADER.split(',').count();
        for l in &lines[1..] {
            assert_eq!(split(l).len(), n, "{l}");
        }
        let failed = split(lines[5]);
        assert_eq!(failed[4], "1.5");
        assert_eq!(failed[6], "", "N/A row J is empty");
        assert_eq!(failed[10], "false");
        assert_eq!(failed[14], "impulse");
        assert_eq!(failed[21], "diverged");
    }

    #[test]
    fn trials_rows_count() {
        let (r, o) = crate::report::tests::sample();
        let s = trials_csv(&r, &o);
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], TRIALS_HEADER);
        // (baseline + 3 sweep + optimum) x 2 disturbances x 2 trials
        assert_eq!(lines.len(), 1 + 5 * 4);
        let n = TRIALS_HEADER.split(',').count();
        for l in &lines[1..] {
            assert_eq!(split(l).len(), n, "{l}");
        }
        let failed: Vec<Vec<String>> = lines[1..]
            .iter()
            .map(|l| split(l))
            .filter(|c| !c[13].is_empty())
            .collect();
        assert_eq!(
            failed.len(),
            2,
            "one failed trial per disturbance at k = 1.5"
        );
        assert_eq!(failed[0][13], "diverged, \"badly\"");
        assert_eq!(failed[0][7], "");
        assert_eq!(failed[0][14], "0.7");
        assert_eq!(failed[0][5], "impulse");
        assert_eq!(failed[1][5], "step");
    }
}
