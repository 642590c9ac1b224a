//! A file with `[explore]` as batch jobs: one per (DoF, component) pair that runs (skipped
//! pairs are not jobs), each the file with `[explore]` replaced by the pair's `[[study]]`
//! ([`crate::explore::jobs::study_table`]), so that a cluster can take them; plus, first, one job
//! with the file's own `[[study]]` tables if it has any. Seeds are kept, not mixed per job:
//! every pair sees the same noise (common random numbers), as in `codesign run`, and each job's
//! study equals the pair's study there. The variant of a pair's job is
//! `explore.dof` and `explore.component`.
//!
//! With `explore.combine` above 1 the file has a second phase ([`Combining`]): once its singles
//! have results, [`combination_jobs`] ranks them as `codesign run` does
//! ([`crate::explore::design::rank`]), picks the entrants and designs the combinations as it
//! does ([`crate::explore::combine::entrants`], [`crate::explore::combine::planned`]) and writes
//! one job per combination that runs: the file with `[explore]` replaced by the combination's
//! multi-component `[[study]]`, whose grids hold its singles' optima (so its hash changes with
//! them). Its variant adds `explore.singles`, the job ids of its parts.

use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::BatchError;
use super::expand::{Job, job_hash};
use crate::cache::SimCache;
use crate::explore::Design;
use crate::explore::combine::{self, Single};
use crate::problem::{ExploreDef, Problem, Source, StudyDef};

/// What the jobs of one file share.
pub struct FileCtx<'a> {
    /// The file as given.
    pub file: &'a str,
    /// Its name (no folder).
    pub source: &'a str,
    /// Its stem.
    pub stem: &'a str,
    /// Its folder.
    pub dir: Option<&'a Path>,
}

/// One job from a resolved document.
fn job(
    ctx: &FileCtx<'_>,
    id: usize,
    name: String,
    variant: Vec<(String, Value)>,
    mut d: Table,
) -> Result<Job, BatchError> {
    d.insert("name".into(), Value::String(name.clone()));
    let text = toml::to_string(&d).map_err(|e| {
        BatchError::Input(format!(
            "{}: {name}: cannot write the document: {e}",
            ctx.file
        ))
    })?;
    let label = format!("{} ({name})", ctx.file);
    let src = Source {
        name: &label,
        text: &text,
    };
    let problem = Problem::from_source(&src, ctx.stem, ctx.dir)
        .map_err(|e| BatchError::Internal(format!("{label}: the job does not validate: {e}")))?;
    Ok(Job {
        id,
        name,
        source: ctx.source.to_string(),
        file: label,
        variant,
        hash: job_hash(&text, &problem.inputs),
        text,
        problem,
    })
}

/// The combination phase of a file with `explore.combine` above 1: what its combination jobs
/// need besides its singles' results.
#[derive(Debug, Clone)]
pub struct Combining {
    file: String,
    source: String,
    stem: String,
    dir: Option<PathBuf>,
    name: String,
    ex: ExploreDef,
    /// The file without `[explore]` and `[[study]]`.
    doc: Table,
    /// `[explore]` as written.
    raw: Table,
    /// The file's single jobs (their ids), in plan order.
    pub singles: Vec<usize>,
}

impl Combining {
    fn ctx(&self) -> FileCtx<'_> {
        FileCtx {
            file: &self.file,
            source: &self.source,
            stem: &self.stem,
            dir: self.dir.as_deref(),
        }
    }
}

/// The jobs of a file with `[explore]`, numbered from `first`, and its combination phase if it
/// has one. The plan classifies the unadapted loop at each DoF (simulated once) to know the
/// suggestions.
pub fn explore_jobs(
    ctx: &FileCtx<'_>,
    base: &Problem,
    ex: &ExploreDef,
    doc: &Table,
    first: usize,
) -> Result<(Vec<Job>, Option<Combining>), BatchError> {
    let mut d = doc.clone();
    let raw = match d.remove("explore") {
        Some(Value::Table(t)) => t,
        _ => Table::new(),
    };
    let mut jobs = Vec::new();
    if !base.studies.is_empty() {
        jobs.push(job(ctx, first, base.name.clone(), Vec::new(), d.clone())?);
    }
    d.remove("study");
    let cache = SimCache::new(None);
    let plan = crate::explore::plan::plan(base, ex, &cache, crate::study::Stage::Report);
    let mut singles = Vec::new();
    for def in plan.studies() {
        let id = first + jobs.len();
        jobs.push(study_job(ctx, &base.name, id, &def, &raw, &d, Vec::new())?);
        singles.push(id);
    }
    let combining = (ex.combine > 1).then(|| Combining {
        file: ctx.file.to_string(),
        source: ctx.source.to_string(),
        stem: ctx.stem.to_string(),
        dir: ctx.dir.map(Path::to_path_buf),
        name: base.name.clone(),
        ex: ex.clone(),
        doc: d,
        raw,
        singles,
    });
    Ok((jobs, combining))
}

/// The job `id` of an explore-made study `def`: the file `d` (without `[explore]` and
/// `[[study]]`) with `def` as its one `[[study]]`; its variant is `explore.dof`,
/// `explore.component` and `extra`.
fn study_job(
    ctx: &FileCtx<'_>,
    base_name: &str,
    id: usize,
    def: &StudyDef,
    raw: &Table,
    d: &Table,
    extra: Vec<(String, Value)>,
) -> Result<Job, BatchError> {
    let mut pd = d.clone();
    let table = crate::explore::jobs::study_table(def, raw);
    pd.insert("study".into(), Value::Array(vec![Value::Table(table)]));
    let component = def.adaptation.name().to_string();
    let name = format!("{base_name}[{}/{component}]", def.dof_name);
    let mut variant = vec![
        (
            "explore.dof".to_string(),
            Value::String(def.dof_name.clone()),
        ),
        ("explore.component".to_string(), Value::String(component)),
    ];
    variant.extend(extra);
    let j = job(ctx, id, name, variant, pd)?;
    // the study the job's text gives must be the one designed, to the bit
    let back = j.problem.studies.first().map(|s| format!("{s:?}"));
    if back.as_deref() != Some(format!("{def:?}").as_str()) {
        return Err(BatchError::Internal(format!(
            "{}: the written study does not read back as the designed one",
            j.file
        )));
    }
    Ok(j)
}

/// The combination jobs of `c`, numbered from `first`, from its singles' jobs and result
/// lines (`singles[k]` is job `c.singles[k]` with its line): the singles ranked, the entrants
/// picked and the combinations designed as `codesign run` does; a skipped combination (too
/// many parameters) is not a job.
pub fn combination_jobs(
    c: &Combining,
    singles: &[(&Job, &str)],
    first: usize,
) -> Result<Vec<Job>, BatchError> {
    let mut ranked: Vec<(Design, (usize, &StudyDef))> = Vec::with_capacity(singles.len());
    for (j, line) in singles {
        let rec: super::summary::Record = serde_json::from_str(line).map_err(|e| {
            BatchError::Internal(format!("{}: result of job {}: {e}", j.file, j.id))
        })?;
        let (Some(s), Some(def)) = (rec.result.studies.first(), j.problem.studies.first()) else {
            return Err(BatchError::Internal(format!(
                "{}: job {} has no study",
                j.file, j.id
            )));
        };
        ranked.push((Design::of_study(s.clone(), None, None), (j.id, def)));
    }
    crate::explore::design::rank(&mut ranked);
    let entering = combine::entrants(&c.ex, ranked.iter().map(|(d, (_, def))| (d, Some(*def))));
    let id_of = |s: &Single<'_>| {
        ranked
            .iter()
            .find(|(d, _)| std::ptr::eq(d, s.design))
            .map_or(0, |(_, (id, _))| *id)
    };
    let mut jobs = Vec::new();
    for (set, study) in combine::planned(&c.ex, &entering) {
        let Ok(def) = study else { continue };
        let ids = set
            .iter()
            .map(|&k| Value::Integer(id_of(&entering[k]) as i64))
            .collect();
        let extra = vec![("explore.singles".to_string(), Value::Array(ids))];
        let id = first + jobs.len();
        jobs.push(study_job(
            &c.ctx(),
            &c.name,
            id,
            &def,
            &c.raw,
            &c.doc,
            extra,
        )?);
    }
    Ok(jobs)
}

/// What the combination phase of a batch finds in its folder ([`second_phase`]).
#[derive(Debug, Clone)]
pub enum SecondPhase {
    /// Every single has a result: the combination jobs, numbered after the first phase's.
    Jobs(Vec<Job>),
    /// These singles (job ids, ascending) have no result in the folder yet: the combinations
    /// wait for them.
    Waiting(Vec<usize>),
}

/// The combination jobs of every combining file of `ex`, numbered after its jobs, from the
/// singles' results stored under `dir` ([`super::runner::stored`]); or the singles without
/// one.
pub fn second_phase(ex: &super::expand::Expanded, dir: &Path) -> Result<SecondPhase, BatchError> {
    let mut waiting = Vec::new();
    let mut found: Vec<Vec<(&Job, String)>> = Vec::with_capacity(ex.combining.len());
    for c in &ex.combining {
        let mut lines = Vec::with_capacity(c.singles.len());
        for &id in &c.singles {
            let j = &ex.jobs[id];
            match super::runner::stored(dir, j) {
                Some(l) => lines.push((j, l)),
                None => waiting.push(id),
            }
        }
        found.push(lines);
    }
    if !waiting.is_empty() {
        return Ok(SecondPhase::Waiting(waiting));
    }
    let mut jobs = Vec::new();
    for (c, lines) in ex.combining.iter().zip(&found) {
        let refs: Vec<(&Job, &str)> = lines.iter().map(|(j, l)| (*j, l.as_str())).collect();
        let first = ex.jobs.len() + jobs.len();
        jobs.extend(combination_jobs(c, &refs, first)?);
    }
    Ok(SecondPhase::Jobs(jobs))
}
