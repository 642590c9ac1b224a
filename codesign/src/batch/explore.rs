//! A file with `[explore]` as batch jobs: one per (DoF, component) pair that runs (skipped
//! pairs are not jobs), each the file with `[explore]` replaced by the pair's `[[study]]`
//! ([`crate::explore::jobs::study_table`]), so that a cluster can take them; plus, first, one job
//! with the file's own `[[study]]` tables if it has any. Seeds are kept, not mixed per job:
//! every pair sees the same noise (common random numbers), as in `codesign run`, and each job's
//! study equals the pair's study there. The variant of a pair's job is
//! `explore.dof` and `explore.component`.

use std::path::Path;

use toml::{Table, Value};

use super::BatchError;
use super::expand::{Job, job_hash};
use crate::cache::SimCache;
use crate::problem::{ExploreDef, Problem, Source};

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

/// The jobs of a file with `[explore]`, numbered from `first`. The plan classifies the
/// unadapted loop at each DoF (simulated once) to know the suggestions.
pub fn explore_jobs(
    ctx: &FileCtx<'_>,
    base: &Problem,
    ex: &ExploreDef,
    doc: &Table,
    first: usize,
) -> Result<Vec<Job>, BatchError> {
    if ex.combine > 1 {
        // a combination's study starts from its singles' optima: its job could only be
        // written once they are known, which one expansion up front cannot do
        return Err(BatchError::Input(format!(
            "{}: explore.combine = {}: codesign batch runs the single pairs only; give \
             combine = 1 here (codesign run designs the combinations)",
            ctx.file, ex.combine
        )));
    }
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
    for def in plan.studies() {
        let mut pd = d.clone();
        let table = crate::explore::jobs::study_table(&def, &raw);
        pd.insert("study".into(), Value::Array(vec![Value::Table(table)]));
        let component = def.adaptation.name().to_string();
        let name = format!("{}[{}/{component}]", base.name, def.dof_name);
        let variant = vec![
            (
                "explore.dof".to_string(),
                Value::String(def.dof_name.clone()),
            ),
            ("explore.component".to_string(), Value::String(component)),
        ];
        jobs.push(job(ctx, first + jobs.len(), name, variant, pd)?);
    }
    Ok(jobs)
}
