//! From paths to jobs: folders to files, `[batch]` tables to variants, variants to resolved,
//! validated and hashed problem documents.

use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::{BatchError, VERSION};
pub use crate::problem::keypath::{KeyPathError, Segment, parse_path, set_path};
use crate::problem::spec::BatchSpec;
use crate::problem::{self, Problem, ProblemError, Source};

/// Most variants one `[batch]` table may expand into: every job holds its validated problem
/// (about 25 KB, 0.5 ms to validate), so 10^5 variants take about 2.5 GB and a minute to expand.
pub const MAX_VARIANTS: usize = 100_000;

/// One job of a batch: a resolved problem document.
#[derive(Debug, Clone)]
pub struct Job {
    /// Position in the batch (0-based): files in the order given, variants in expansion order.
    pub id: usize,
    /// Problem name; a variant gets `name[k]` with `k` its index within its file.
    pub name: String,
    /// The problem file's name (no folder), for tables.
    pub source: String,
    /// The problem file as given, for messages.
    pub file: String,
    /// The varied key paths and their values, in key order (empty without `[batch]`).
    pub variant: Vec<(String, Value)>,
    /// The resolved TOML document (what runs, and what the hash covers).
    pub text: String,
    /// Content hash of the resolved document, the files its problem read and the tool version.
    pub hash: String,
    /// The validated problem.
    pub problem: Problem,
}

/// The problem files of `paths`: files as given, folders as their `*.toml` files, sorted.
pub fn collect_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, BatchError> {
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let rd = std::fs::read_dir(p).map_err(|e| BatchError::io(p, e))?;
            let mut found: Vec<PathBuf> = rd
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|f| f.is_file() && f.extension().is_some_and(|x| x == "toml"))
                .collect();
            if found.is_empty() {
                return Err(BatchError::Input(format!(
                    "{}: the folder holds no .toml problem files",
                    p.display()
                )));
            }
            found.sort();
            files.extend(found);
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            return Err(BatchError::Input(format!(
                "{}: no such problem file or folder",
                p.display()
            )));
        }
    }
    Ok(files)
}

/// Every job of the files known before any runs, in order, each validated (including what a
/// run checks before it starts), so that a bad variant fails before any work.
pub fn expand_files(files: &[PathBuf]) -> Result<Vec<Job>, BatchError> {
    Ok(expand_batch(files)?.jobs)
}

/// A batch as expanded before any runs: its jobs, and the combination phases of its files with
/// `explore.combine` above 1, whose jobs follow once their singles have results
/// ([`super::explore::combination_jobs`]).
#[derive(Debug, Clone)]
pub struct Expanded {
    /// The jobs known up front, numbered from 0.
    pub jobs: Vec<Job>,
    /// The combination phases, in file order.
    pub combining: Vec<super::explore::Combining>,
}

/// Every job of the files known before any runs ([`expand_files`]) and their combination
/// phases.
pub fn expand_batch(files: &[PathBuf]) -> Result<Expanded, BatchError> {
    let mut out = Expanded {
        jobs: Vec::new(),
        combining: Vec::new(),
    };
    for f in files {
        let next = out.jobs.len();
        let (jobs, combining) = expand_file(f, next)?;
        out.jobs.extend(jobs);
        out.combining.extend(combining);
    }
    Ok(out)
}

/// Seed of job `id` in a batch whose problem seed is `seed` (SplitMix64 of both; below 2^63,
/// as problem files take seeds as non-negative 64-bit integers). It depends on nothing else:
/// not on the shard, the thread count or the order in which jobs finish.
pub fn mix_seed(seed: u64, id: usize) -> u64 {
    use crate::sim::{GOLDEN, mix64};
    mix64(seed ^ (id as u64).wrapping_add(1).wrapping_mul(GOLDEN)) >> 1
}

/// Content hash of a resolved document and of every file its problem read
/// ([`Problem::inputs`]: recordings, URDF, component libraries and their tables), in the order
/// read: editing one of those files changes the hash of exactly the jobs that read it.
pub fn job_hash(text: &str, inputs: &[crate::input::InputFile]) -> String {
    let mut parts: Vec<&[u8]> = vec![b"codesign batch job", VERSION.as_bytes(), text.as_bytes()];
    parts.extend(inputs.iter().map(|f| f.sha256.as_bytes()));
    crate::cache::hash_parts(&parts)
}

/// The study hash: over every job's hash, in job order.
pub fn study_hash<'a>(hashes: impl IntoIterator<Item = &'a str>) -> String {
    let mut parts: Vec<&[u8]> = vec![b"codesign batch study", VERSION.as_bytes()];
    parts.extend(hashes.into_iter().map(str::as_bytes));
    crate::cache::hash_parts(&parts)
}

/// The variants of a `[batch]` table: one list of (key path, value) per variant.
pub fn variants(
    src: &Source<'_>,
    spec: &BatchSpec,
) -> Result<Vec<Vec<(String, Value)>>, ProblemError> {
    let grid = match &spec.mode {
        None => true,
        Some(m) if m.get_ref() == "grid" => true,
        Some(m) if m.get_ref() == "list" => false,
        Some(m) => {
            return Err(src.at(
                m.span(),
                "batch.mode",
                format!(
                    "unknown mode {:?}: expected \"grid\" (Cartesian product) or \"list\" (zip)",
                    m.get_ref()
                ),
            ));
        }
    };
    if spec.vary.is_empty() {
        return Err(src.key(
            "batch.vary",
            "expected at least one key path to vary, e.g. vary = { \"controller.r\" = [0.1, 1.0] }",
        ));
    }
    for (key, vals) in &spec.vary {
        let at = format!("batch.vary.\"{key}\"");
        parse_path(key).map_err(|e| src.at(vals.span(), &at, e.to_string()))?;
        if key == "batch" || key.starts_with("batch.") || key.starts_with("batch[") {
            return Err(src.at(vals.span(), &at, "cannot vary the [batch] table itself"));
        }
        if vals.get_ref().is_empty() {
            return Err(src.at(vals.span(), &at, "expected at least one value"));
        }
    }
    let lists: Vec<(&String, &Vec<Value>)> =
        spec.vary.iter().map(|(k, v)| (k, v.get_ref())).collect();
    let mut out = Vec::new();
    if grid {
        let mut total: usize = 1;
        for (_, v) in &lists {
            total = total.saturating_mul(v.len());
        }
        if total > MAX_VARIANTS {
            return Err(src.key(
                "batch.vary",
                format!("the grid has {total} variants, more than {MAX_VARIANTS}"),
            ));
        }
        for v in 0..total {
            let mut rem = v;
            let mut one = vec![(String::new(), Value::Boolean(false)); lists.len()];
            for (slot, (k, vals)) in one.iter_mut().zip(&lists).rev() {
                *slot = ((*k).clone(), vals[rem % vals.len()].clone());
                rem /= vals.len();
            }
            out.push(one);
        }
    } else {
        let (k0, v0) = lists[0];
        for (k, v) in &lists[1..] {
            if v.len() != v0.len() {
                return Err(src.at(
                    spec.vary[*k].span(),
                    format!("batch.vary.\"{k}\""),
                    format!(
                        "has {} values but \"{k0}\" has {}: mode = \"list\" zips the lists, so they need equal lengths",
                        v.len(),
                        v0.len()
                    ),
                ));
            }
        }
        if v0.len() > MAX_VARIANTS {
            return Err(src.key(
                "batch.vary",
                format!(
                    "the lists have {} variants, more than {MAX_VARIANTS}",
                    v0.len()
                ),
            ));
        }
        for i in 0..v0.len() {
            out.push(
                lists
                    .iter()
                    .map(|(k, v)| ((*k).clone(), v[i].clone()))
                    .collect(),
            );
        }
    }
    Ok(out)
}

/// `key = value, ...` of a variant, for messages and tables.
pub fn describe(variant: &[(String, Value)]) -> String {
    variant
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn input(e: ProblemError) -> BatchError {
    BatchError::Input(e.to_string())
}

/// The jobs of one file, numbered from `first`, and its combination phase if it has one.
type FileJobs = (Vec<Job>, Option<super::explore::Combining>);

/// The jobs of one file, numbered from `first` ([`FileJobs`]).
fn expand_file(path: &Path, first: usize) -> Result<FileJobs, BatchError> {
    let text = problem::read_text(path).map_err(input)?;
    let file = path.display().to_string();
    let src = Source {
        name: &file,
        text: &text,
    };
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "problem".into());
    let source = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| file.clone());
    let dir = path.parent();
    let base = Problem::from_source(&src, &stem, dir).map_err(input)?;
    let doc: Table = text
        .parse()
        .map_err(|e: toml::de::Error| BatchError::Input(format!("{file}: {}", e.message())))?;
    if let Some(ex) = &base.explore {
        let ctx = super::explore::FileCtx {
            file: &file,
            source: &source,
            stem: &stem,
            dir,
        };
        return super::explore::explore_jobs(&ctx, &base, ex, &doc, first);
    }
    let list = match &base.batch {
        Some(spec) => variants(&src, spec).map_err(input)?,
        None => vec![Vec::new()],
    };
    let is_batch = base.batch.is_some();
    let mut jobs = Vec::with_capacity(list.len());
    for (k, variant) in list.into_iter().enumerate() {
        let id = first + k;
        let what = if is_batch {
            format!("variant {k} ({})", describe(&variant))
        } else {
            String::new()
        };
        let mut d = doc.clone();
        d.remove("batch");
        for (key, value) in &variant {
            set_path(&mut d, key, value.clone()).map_err(|e| {
                let span = base.batch.as_ref().map(|b| b.vary[key].span());
                let at = match span {
                    Some(s) => src.at(s, format!("batch.vary.\"{key}\""), e.to_string()),
                    None => src.key("batch", e.to_string()),
                };
                BatchError::Input(at.to_string())
            })?;
        }
        let seed_given = match d.get("seed") {
            Some(Value::Integer(s)) if *s >= 0 => *s as u64,
            Some(_) => {
                return Err(BatchError::Input(format!(
                    "{file}: {what}: seed: expected an integer >= 0"
                )));
            }
            None => base.seed,
        };
        d.insert(
            "seed".into(),
            Value::Integer(mix_seed(seed_given, id) as i64),
        );
        let name = if is_batch && !variant.iter().any(|(key, _)| key == "name") {
            format!("{}[{k}]", base.name)
        } else {
            match d.get("name") {
                Some(Value::String(s)) => s.clone(),
                _ => base.name.clone(),
            }
        };
        d.insert("name".into(), Value::String(name.clone()));
        let resolved = toml::to_string(&d).map_err(|e| {
            BatchError::Input(format!("{file}: {what}: cannot write the document: {e}"))
        })?;
        let label = if is_batch {
            format!("{file} {what}")
        } else {
            file.clone()
        };
        let rsrc = Source {
            name: &label,
            text: &resolved,
        };
        let prob = Problem::from_source(&rsrc, &stem, dir)
            .map_err(|e| BatchError::Input(variant_error(&src, &base, &file, &what, &e)))?;
        let hash = job_hash(&resolved, &prob.inputs);
        jobs.push(Job {
            id,
            name,
            source: source.clone(),
            file: label,
            variant,
            text: resolved,
            hash,
            problem: prob,
        });
    }
    Ok((jobs, None))
}

/// A variant that fails validation: the message names the file, the `[batch]` key it most
/// likely comes from (located in the original file), the variant, and what is wrong.
fn variant_error(
    src: &Source<'_>,
    base: &Problem,
    file: &str,
    what: &str,
    e: &ProblemError,
) -> String {
    let inner = match &e.key {
        Some(k) => format!("{k}: {}", e.message),
        None => e.message.clone(),
    };
    let Some(spec) = &base.batch else {
        return format!("{file}: {inner}");
    };
    let ekey = e.key.clone().unwrap_or_default();
    let hit = spec.vary.iter().find(|(k, _)| {
        !ekey.is_empty() && (k.starts_with(ekey.as_str()) || ekey.starts_with(k.as_str()))
    });
    match hit {
        Some((k, v)) => {
            let (l, c) = src.line_col(v.span().start);
            format!("{file}:{l}:{c}: batch.vary.\"{k}\": {what} is not a valid problem: {inner}")
        }
        None => format!("{file}: batch: {what} is not a valid problem: {inner}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_and_reject_junk() {
        let s = parse_path("disturbance[0].initial.theta").unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s[0].index, Some(0));
        assert_eq!(s[2].key, "theta");
        for bad in ["", "a..b", "a[x]", "a[1", "a b", "a[-1]"] {
            assert!(parse_path(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn set_path_edits_tables_and_arrays() {
        let mut d: Table = "[plant]\nm = 1.0\n[[disturbance]]\ninitial = { theta = 0.2 }\n"
            .parse()
            .unwrap();
        set_path(&mut d, "plant.m", Value::Float(2.0)).unwrap();
        set_path(&mut d, "disturbance[0].initial.theta", Value::Float(0.3)).unwrap();
        set_path(&mut d, "noise.theta.std", Value::Float(0.01)).unwrap();
        assert_eq!(d["plant"]["m"].as_float(), Some(2.0));
        assert_eq!(
            d["disturbance"][0]["initial"]["theta"].as_float(),
            Some(0.3)
        );
        assert_eq!(d["noise"]["theta"]["std"].as_float(), Some(0.01));
        let e = set_path(&mut d, "disturbance[3].initial.theta", Value::Float(0.1)).unwrap_err();
        assert!(e.to_string().contains("disturbance[3]"), "{e}");
        let e = set_path(&mut d, "plant.m.x", Value::Float(0.1)).unwrap_err();
        assert!(e.to_string().contains("plant.m is not a table"), "{e}");
        let e = set_path(&mut d, "study[0].dof", Value::Float(0.1)).unwrap_err();
        assert!(e.to_string().contains("no study"), "{e}");
    }

    fn batch(text: &str) -> Result<Vec<Vec<(String, Value)>>, ProblemError> {
        #[derive(serde::Deserialize)]
        struct W {
            batch: BatchSpec,
        }
        let w: W = toml::from_str(text).unwrap();
        let src = Source {
            name: "t.toml",
            text,
        };
        variants(&src, &w.batch)
    }

    #[test]
    fn grid_is_the_product_in_key_order_last_fastest() {
        let v = batch("[batch]\nvary = { \"a\" = [1, 2], \"b\" = [10, 20, 30] }\n").unwrap();
        assert_eq!(v.len(), 6);
        let pairs: Vec<(i64, i64)> = v
            .iter()
            .map(|x| (x[0].1.as_integer().unwrap(), x[1].1.as_integer().unwrap()))
            .collect();
        assert_eq!(
            pairs,
            [(1, 10), (1, 20), (1, 30), (2, 10), (2, 20), (2, 30)]
        );
    }

    #[test]
    fn list_zips_and_needs_equal_lengths() {
        let v =
            batch("[batch]\nmode = \"list\"\nvary = { \"a\" = [1, 2], \"b\" = [3, 4] }\n").unwrap();
        assert_eq!(v.len(), 2);
        assert_eq!(v[1][1].1.as_integer(), Some(4));
        let e = batch("[batch]\nmode = \"list\"\nvary = { \"a\" = [1, 2], \"b\" = [3] }\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("batch.vary.\"b\"") && e.contains("equal lengths"),
            "{e}"
        );
        let e = batch("[batch]\nmode = \"zip\"\nvary = { \"a\" = [1] }\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("batch.mode") && e.contains("zip"), "{e}");
        let e = batch("[batch]\nvary = { \"a\" = [] }\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least one value"), "{e}");
        let e = batch("[batch]\nvary = { \"a[x]\" = [1] }\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("a[x]"), "{e}");
    }

    #[test]
    fn seeds_depend_on_seed_and_id_only() {
        assert_eq!(mix_seed(1, 5), mix_seed(1, 5));
        assert_ne!(mix_seed(1, 5), mix_seed(1, 6));
        assert_ne!(mix_seed(1, 5), mix_seed(2, 5));
        assert!((0..1000).all(|i| mix_seed(u64::MAX, i) < 1 << 63));
    }

    #[test]
    fn fixture_expands_deterministically_into_resolved_documents() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/batch_set");
        let files = collect_files(&[dir]).unwrap();
        assert_eq!(files.len(), 2);
        let jobs = expand_files(&files).unwrap();
        assert_eq!(jobs.len(), 7);
        let again = expand_files(&files).unwrap();
        for (a, b) in jobs.iter().zip(&again) {
            assert_eq!((&a.text, &a.hash), (&b.text, &b.hash));
        }
        let mut hashes: Vec<&str> = jobs.iter().map(|j| j.hash.as_str()).collect();
        hashes.sort_unstable();
        hashes.dedup();
        assert_eq!(hashes.len(), 7);
        for (i, j) in jobs.iter().enumerate() {
            assert_eq!(j.id, i);
            let d: Table = j.text.parse().unwrap();
            assert!(d.get("batch").is_none());
            let seed = d["seed"].as_integer().unwrap() as u64;
            let given = if i < 6 { 7 } else { 1 };
            assert_eq!(seed, mix_seed(given, i));
            assert_eq!(j.problem.seed, seed);
        }
        assert_eq!(jobs[3].name, "a_paper[3]");
        assert_eq!(jobs[6].name, "double-integrator");
        // (R, theta) = (0.1, 0.3): the last key varies fastest.
        let d: Table = jobs[3].text.parse().unwrap();
        assert_eq!(d["controller"]["r"][0][0].as_float(), Some(0.1));
        assert_eq!(
            d["disturbance"][0]["initial"]["theta"].as_float(),
            Some(0.3)
        );
        assert_eq!(
            describe(&jobs[3].variant),
            "controller.r = [[0.1]], disturbance[0].initial.theta = 0.3"
        );
    }

    #[test]
    fn hashes_are_stable_and_cover_the_version_and_text() {
        let a = job_hash("x = 1\n", &[]);
        assert_eq!(a, job_hash("x = 1\n", &[]));
        assert_ne!(a, job_hash("x = 2\n", &[]));
        let file = |sha: &str| crate::input::InputFile {
            path: "lib.toml".into(),
            sha256: sha.into(),
        };
        let one = job_hash("x = 1\n", &[file("aa")]);
        assert_ne!(a, one);
        assert_ne!(one, job_hash("x = 1\n", &[file("ab")]));
        // the content counts, not where the file was opened from
        let moved = crate::input::InputFile {
            path: "elsewhere/lib.toml".into(),
            sha256: "aa".into(),
        };
        assert_eq!(one, job_hash("x = 1\n", &[moved]));
        assert_eq!(a.len(), 32);
        assert_ne!(
            study_hash([a.as_str()]),
            study_hash([a.as_str(), a.as_str()])
        );
    }
}
