//! `codesign slurm-script PROBLEM... --shards N --cpus-per-task C`: print a bash script that runs
//! a batch on a SLURM cluster.
//!
//! The script submits a job array of `N` tasks (`--array=0-(N-1)`), each running
//! `BIN batch PROBLEM... --out DIR --shards N` (the task takes its shard index from
//! `SLURM_ARRAY_TASK_ID`) with `RAYON_NUM_THREADS` set to the task's CPUs, then a merge job
//! `BIN merge DIR` that depends on the whole array (`--dependency=afterok:ID`) and is cancelled
//! if any shard fails (`--kill-on-invalid-dep=yes`). Run it as `bash submit.sh` to submit and
//! return, or `bash submit.sh --wait` (or with `CODESIGN_SLURM_WAIT=1`) to block until the merge
//! job ends (what CI uses): it exits 0 only if the merge job succeeded, which it proves by a
//! marker file `DIR/slurm-logs/merge.JOBID.ok` written after `codesign merge`, because
//! `sbatch --wait` exits 0 for a job cancelled before it started. A batch with an exploration
//! whose `combine` is above 1 gets a first array before the shard array (`--phase first`: every
//! job known up front), which the shard array waits for (`afterok`), so that its tasks find
//! every single's result and run their combinations. Every path in the script is absolute and
//! single-quoted; the job scripts go to `sbatch` on standard input through quoted here-documents,
//! so nothing in them is expanded by the submitting shell.
//!
//! Generation is pure text ([`render_script`]); [`slurm_script`] resolves and validates the
//! options ([`SlurmOptions`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::api::Error;
use crate::options::{Field, OptionError};

/// Default output directory (relative to the current directory) when `--out` is not given.
pub const DEFAULT_OUT: &str = "codesign-batch";

/// Default SLURM job name when `--job-name` is not given; the merge job gets `-merge` appended.
pub const DEFAULT_JOB_NAME: &str = "codesign";

/// Environment variable the generated script reads: `1` blocks like `--wait`, `0` (default) not.
pub const WAIT_ENV: &str = "CODESIGN_SLURM_WAIT";

/// Options of [`slurm_script`] (`codesign slurm-script`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlurmOptions {
    /// Problem files of the batch (TOML); they must exist and are written as absolute paths.
    pub problems: Vec<PathBuf>,
    /// Number of shards N: the job array runs tasks 0..N-1, one shard each (default 1).
    pub shards: u32,
    /// CPUs per array task; the task runs with RAYON_NUM_THREADS set to it (default 1).
    pub cpus_per_task: u32,
    /// Output directory of the batch (default [`DEFAULT_OUT`]): shards go to DIR/shards/, the
    /// merged summary to DIR/summary.json and DIR/summary.csv, SLURM logs to DIR/slurm-logs/.
    pub out: PathBuf,
    /// The codesign binary the jobs run (default `codesign`, resolved against the current
    /// folder; the command-line tool gives itself).
    pub bin: PathBuf,
    /// SLURM partition (or comma-separated partitions) for all jobs (default: the cluster's).
    pub partition: Option<String>,
    /// Time limit of each job, HH:MM:SS or D-HH:MM:SS (default: the partition's).
    pub time: Option<String>,
    /// SLURM job name of the array; the merge job is NAME-merge (default
    /// [`DEFAULT_JOB_NAME`]).
    pub job_name: String,
}

impl Default for SlurmOptions {
    fn default() -> Self {
        SlurmOptions {
            problems: Vec::new(),
            shards: 1,
            cpus_per_task: 1,
            out: PathBuf::from(DEFAULT_OUT),
            bin: PathBuf::from("codesign"),
            partition: None,
            time: None,
            job_name: DEFAULT_JOB_NAME.into(),
        }
    }
}

impl SlurmOptions {
    /// Checks the values that need no file: counts, time limit, partition, job name.
    pub fn validate(&self) -> Result<(), OptionError> {
        if self.shards < 1 {
            return Err(OptionError::at(Field::Shards).text(" must be at least 1"));
        }
        if self.cpus_per_task < 1 {
            return Err(OptionError::at(Field::CpusPerTask).text(" must be at least 1"));
        }
        if let Some(t) = &self.time {
            validate_time(t)?;
        }
        if let Some(p) = &self.partition {
            validate_partition(p)?;
        }
        validate_job_name(&self.job_name)
    }
}

/// Validated, resolved inputs of the script: every path absolute, every value checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScriptSpec {
    /// Absolute path of the codesign binary the jobs run.
    pub bin: String,
    /// Absolute paths of the problem files, in the order given.
    pub problems: Vec<String>,
    /// Absolute path of the batch output directory.
    pub out: String,
    /// Number of shards (array tasks), at least 1.
    pub shards: u32,
    /// CPUs per array task, at least 1.
    pub cpus_per_task: u32,
    /// Partition for all jobs, if any.
    pub partition: Option<String>,
    /// Time limit for each job (`HH:MM:SS` or `D-HH:MM:SS`), if any.
    pub time: Option<String>,
    /// Job name of the array.
    pub job_name: String,
    /// Whether a problem file explores with `combine` above 1: the shard array then waits for a
    /// first-phase array (`--phase first`) that runs every job known up front.
    pub two_phase: bool,
}

/// The submit script of a batch: the options checked, every path made absolute against the
/// current folder and the files checked ([`resolve`]), then [`render_script`].
pub fn slurm_script(options: &SlurmOptions) -> Result<String, Error> {
    let cwd = std::env::current_dir()
        .map_err(|e| Error::Internal(format!("cannot read the current directory: {e}")))?;
    Ok(render_script(&resolve(options, &cwd)?))
}

/// Checks the options and the files they name, and resolves every path against `cwd`.
pub fn resolve(options: &SlurmOptions, cwd: &Path) -> Result<ScriptSpec, Error> {
    options.validate()?;
    let bin_abs = absolute(&options.bin, cwd, What::Field(Field::Bin))?;
    check_executable(&bin_abs)?;
    let mut problems = Vec::with_capacity(options.problems.len());
    let mut two_phase = false;
    for p in &options.problems {
        let abs = absolute(p, cwd, What::Problem)?;
        if !abs.is_file() {
            return Err(Error::Input(format!(
                "problem file {} does not exist or is not a file",
                abs.display()
            )));
        }
        problems.push(path_text(&abs, What::Problem)?);
        two_phase |= combines(&abs);
    }
    let out_abs = absolute(&options.out, cwd, What::Field(Field::Out))?;
    if out_abs.exists() && !out_abs.is_dir() {
        return Err(OptionError::at(Field::Out)
            .text(format!(
                " {} exists and is not a directory",
                out_abs.display()
            ))
            .into());
    }
    Ok(ScriptSpec {
        bin: path_text(&bin_abs, What::Field(Field::Bin))?,
        problems,
        out: path_text(&out_abs, What::Field(Field::Out))?,
        shards: options.shards,
        cpus_per_task: options.cpus_per_task,
        partition: options.partition.clone(),
        time: options.time.clone(),
        job_name: options.job_name.clone(),
        two_phase,
    })
}

/// Whether the problem file at `path` explores with `combine` above 1 (read as TOML only: a
/// file that is not valid is left to the batch to report).
fn combines(path: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(path) else {
        return false;
    };
    let Ok(doc) = text.parse::<toml::Table>() else {
        return false;
    };
    doc.get("explore")
        .and_then(|e| e.get("combine"))
        .and_then(toml::Value::as_integer)
        .is_some_and(|c| c > 1)
}

/// What a path is, in messages: an option's value or a problem file.
#[derive(Debug, Clone, Copy)]
enum What {
    Field(Field),
    Problem,
}

impl What {
    /// An error about this path whose message starts with what it is.
    fn error(self, rest: String) -> Error {
        match self {
            What::Field(f) => OptionError::at(f).text(rest).into(),
            What::Problem => Error::Input(format!("problem file{rest}")),
        }
    }
}

/// `path` made absolute against `cwd` (lexically: `.` components dropped, symbolic links and
/// `..` kept, so the script names the path the user named).
fn absolute(path: &Path, cwd: &Path, what: What) -> Result<PathBuf, Error> {
    if path.as_os_str().is_empty() {
        return Err(what.error(": empty path".into()));
    }
    std::path::absolute(cwd.join(path)).map_err(|e| what.error(format!(" {}: {e}", path.display())))
}

/// The path as text for the script: UTF-8 without control characters (a newline in a path
/// would otherwise end a here-document line).
fn path_text(path: &Path, what: What) -> Result<String, Error> {
    let s = path
        .to_str()
        .ok_or_else(|| what.error(format!(" {}: path is not valid UTF-8", path.display())))?;
    if s.chars().any(char::is_control) {
        return Err(what.error(format!(" {s:?}: path contains control characters")));
    }
    Ok(s.to_owned())
}

/// The binary must be an existing file with an execute bit.
fn check_executable(bin: &Path) -> Result<(), OptionError> {
    let bad = |rest: String| OptionError::at(Field::Bin).text(rest);
    let meta = std::fs::metadata(bin).map_err(|e| bad(format!(" {}: {e}", bin.display())))?;
    if !meta.is_file() {
        return Err(bad(format!(" {} is not a file", bin.display())));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        if meta.permissions().mode() & 0o111 == 0 {
            return Err(bad(format!(" {} is not executable", bin.display())));
        }
    }
    Ok(())
}

/// Checks a SLURM time limit: `HH:MM:SS` or `D-HH:MM:SS`, hours of one or more digits, minutes
/// and seconds of exactly two digits below 60, and not zero.
pub fn validate_time(t: &str) -> Result<(), OptionError> {
    let bad = || {
        OptionError::at(Field::Time).text(format!(
            " {t:?}: expected HH:MM:SS or D-HH:MM:SS (e.g. 02:30:00, 1-00:00:00)"
        ))
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let (days, hms) = match t.split_once('-') {
        Some((d, rest)) => {
            if !digits(d) || d.len() > 5 {
                return Err(bad());
            }
            (d.parse::<u64>().map_err(|_| bad())?, rest)
        }
        None => (0, t),
    };
    let parts: Vec<&str> = hms.split(':').collect();
    let [h, m, s] = parts.as_slice() else {
        return Err(bad());
    };
    if !digits(h) || h.len() > 6 || !digits(m) || m.len() != 2 || !digits(s) || s.len() != 2 {
        return Err(bad());
    }
    let (h, m, s): (u64, u64, u64) = (
        h.parse().map_err(|_| bad())?,
        m.parse().map_err(|_| bad())?,
        s.parse().map_err(|_| bad())?,
    );
    if m >= 60 || s >= 60 {
        return Err(OptionError::at(Field::Time)
            .text(format!(" {t:?}: minutes and seconds must be below 60")));
    }
    if days == 0 && h == 0 && m == 0 && s == 0 {
        return Err(
            OptionError::at(Field::Time).text(format!(" {t:?}: the time limit must be above zero"))
        );
    }
    Ok(())
}

/// Checks a partition name (or comma-separated list): letters, digits, `_`, `-`, `.`.
pub fn validate_partition(p: &str) -> Result<(), OptionError> {
    let ok_name = |n: &str| {
        !n.is_empty()
            && n.bytes()
                .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
    };
    if p.split(',').all(ok_name) {
        Ok(())
    } else {
        Err(OptionError::at(Field::Partition).text(format!(
            " {p:?}: expected a partition name (letters, digits, _ - .) or a comma-separated list of them"
        )))
    }
}

/// Checks a job name: 1 to 200 printable characters, no whitespace, no `%` (sbatch would not
/// expand it, but log names built from it would be confusing).
pub fn validate_job_name(n: &str) -> Result<(), OptionError> {
    if n.is_empty() || n.chars().count() > 200 {
        return Err(
            OptionError::at(Field::JobName).text(format!(" {n:?}: expected 1 to 200 characters"))
        );
    }
    if n.chars()
        .any(|c| c.is_whitespace() || c.is_control() || c == '%')
    {
        return Err(OptionError::at(Field::JobName).text(format!(
            " {n:?}: whitespace, control characters and % are not allowed"
        )));
    }
    Ok(())
}

/// `s` as one bash word: single-quoted, with each `'` written as `'\''`.
pub fn sh_quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('\'');
    for c in s.chars() {
        if c == '\'' {
            q.push_str("'\\''");
        } else {
            q.push(c);
        }
    }
    q.push('\'');
    q
}

/// What the array jobs of a script share: the quoted binary, problems and output folder, the
/// optional SLURM options (one continuation line each) and the CPUs per task.
struct ArrayText<'a> {
    spec: &'a ScriptSpec,
    bin: String,
    out: String,
    problems: String,
    common: String,
}

impl ArrayText<'_> {
    /// The submission of one job array into the variable `var`: its job name, extra `sbatch`
    /// options (continuation lines), log file stem, here-document delimiter and the flags
    /// after `--shards N`.
    fn submit(
        &self,
        var: &str,
        name: &str,
        extra: &str,
        log: &str,
        eof: &str,
        flags: &str,
    ) -> String {
        let n = self.spec.shards;
        let last = n - 1;
        let cpus = self.spec.cpus_per_task;
        let (bin, out, problems, common) = (&self.bin, &self.out, &self.problems, &self.common);
        let name = sh_quote(name);
        format!(
            r#"{var}=$(
    sbatch --parsable \
        --job-name={name} \
{extra}        --array=0-{last} \
        --cpus-per-task={cpus} \
{common}        --chdir="$out" \
        --output=slurm-logs/{log}-%a-of-{n}.%A.out \
        <<'{eof}'
#!/usr/bin/env bash
set -euo pipefail
export RAYON_NUM_THREADS="${{SLURM_CPUS_PER_TASK:-{cpus}}}"
exec {bin} batch {problems} --out {out} --shards {n}{flags}
{eof}
)"#
        )
    }
}

/// The submission of the shard array (after the first-phase array, for a two-phase batch) and
/// the command that cancels what was submitted.
fn arrays(text: &ArrayText<'_>) -> (String, String) {
    let spec = text.spec;
    let n = spec.shards;
    let mut s = String::new();
    let mut cancel = String::from(r#"scancel "$array_id" 2>/dev/null || true"#);
    if spec.two_phase {
        let first = text.submit(
            "first_id",
            &format!("{}-first", spec.job_name),
            "",
            "first",
            "CODESIGN_FIRST_JOB",
            " --phase first",
        );
        let dep =
            "        --dependency=\"afterok:$first_id\" \\\n        --kill-on-invalid-dep=yes \\\n";
        let shards = text.submit(
            "array_id",
            &spec.job_name,
            dep,
            "shard",
            "CODESIGN_SHARD_JOB",
            "",
        );
        let _ = write!(
            s,
            r#"{first}
first_id=${{first_id%%;*}}
echo "submitted first-phase array job $first_id ({n} task(s): every job known up front), logs in $logs"

if ! {shards}; then
    echo "error: submitting the shard array job failed; cancelling first-phase array job $first_id" >&2
    scancel "$first_id" 2>/dev/null || true
    exit 1
fi
array_id=${{array_id%%;*}}
echo "submitted shard array job $array_id ({n} task(s), the combinations; after every task of job $first_id succeeds)"
"#
        );
        cancel = r#"scancel "$array_id" "$first_id" 2>/dev/null || true"#.into();
    } else {
        let shards = text.submit(
            "array_id",
            &spec.job_name,
            "",
            "shard",
            "CODESIGN_SHARD_JOB",
            "",
        );
        let _ = write!(
            s,
            r#"{shards}
array_id=${{array_id%%;*}}
echo "submitted shard array job $array_id ({n} task(s)), logs in $logs"
"#
        );
    }
    (s, cancel)
}

/// The submit script for `spec` (pure text generation; `spec` must come from [`resolve`] or
/// hold equally validated values). With [`ScriptSpec::two_phase`] a first array runs the jobs
/// known up front (`--phase first`) and the shard array depends on it.
pub fn render_script(spec: &ScriptSpec) -> String {
    let n = spec.shards;
    let problems: Vec<String> = spec.problems.iter().map(|p| sh_quote(p)).collect();
    // Options shared by all jobs, one per continuation line.
    let mut common = String::new();
    if let Some(p) = &spec.partition {
        let _ = writeln!(common, "        --partition={} \\", sh_quote(p));
    }
    if let Some(t) = &spec.time {
        let _ = writeln!(common, "        --time={} \\", sh_quote(t));
    }
    let text = ArrayText {
        spec,
        bin: sh_quote(&spec.bin),
        out: sh_quote(&spec.out),
        problems: problems.join(" "),
        common,
    };
    let (bin, out, common) = (&text.bin, &text.out, &text.common);
    let merge_name = sh_quote(&format!("{}-merge", spec.job_name));
    let mut s = preamble(n, spec.two_phase);
    let _ = write!(
        s,
        r#"bin={bin}
out={out}
logs="$out/slurm-logs"
mkdir -p -- "$out/shards" "$logs"
rm -f -- "$logs"/merge.*.ok

"#
    );
    let (arrays, cancel) = arrays(&text);
    s.push_str(&arrays);
    let _ = write!(
        s,
        r#"
merge_job() {{
    sbatch "$@" \
        --job-name={merge_name} \
        --dependency="afterok:$array_id" \
        --kill-on-invalid-dep=yes \
        --cpus-per-task=1 \
{common}        --chdir="$out" \
        --output=slurm-logs/merge.%j.out \
        <<'CODESIGN_MERGE_JOB'
#!/usr/bin/env bash
set -euo pipefail
out={out}
{bin} merge "$out"
touch -- "$out/slurm-logs/merge.$SLURM_JOB_ID.ok"
CODESIGN_MERGE_JOB
}}

if [[ $wait == 0 ]]; then
    if ! merge_id=$(merge_job --parsable); then
        echo "error: submitting the merge job failed; cancelling shard array job $array_id" >&2
        {cancel}
        exit 1
    fi
    echo "submitted merge job ${{merge_id%%;*}} (runs after every shard of job $array_id succeeds)"
    echo "results will be in $out/summary.json and $out/summary.csv"
    exit 0
fi

# sbatch --wait exits 0 for a job cancelled before it started (the merge job when a shard
# failed), so success is the marker file the merge job writes after `codesign merge` succeeded.
echo "waiting for the merge job (after every shard of job $array_id)..."
status=0
merge_id=$(merge_job --parsable --wait) || status=$?
merge_id=${{merge_id%%;*}}
if [[ $status != 0 || -z $merge_id || ! -e "$logs/merge.$merge_id.ok" ]]; then
    echo "error: merge job ${{merge_id:-?}} failed or was cancelled (sbatch exit $status); see $logs" >&2
    missing=$("$bin" missing "$out" --shards {n} 2>/dev/null) || missing=""
    missing=${{missing#--array=}}
    if [[ -n $missing ]]; then
        echo "error: shards without results: $missing (resubmit with --array=$missing)" >&2
    fi
    {cancel}
    exit 1
fi
echo "merge job $merge_id done: $out/summary.json and $out/summary.csv"
"#
    );
    s
}

/// The script's header comment, `set -euo pipefail` and the `--wait` argument handling.
fn preamble(n: u32, two_phase: bool) -> String {
    let mut s = String::new();
    let phases = if two_phase {
        format!(
            r#"#
# An exploration with combine > 1 is in the batch: a first array of {n} task(s) runs
#   codesign batch PROBLEM... --out DIR --shards {n} --phase first
# (every job known up front, the singles among them), and the shard array waits for all of it
# (afterok): its tasks find every single's result in DIR/jobs/ and run their combinations
# (three jobs in all).
"#
        )
    } else {
        String::new()
    };
    let _ = write!(
        s,
        r#"#!/usr/bin/env bash
# SLURM submit script generated by `codesign slurm-script`.
#
# Submits a job array of {n} task(s), one shard each: task I runs
#   codesign batch PROBLEM... --out DIR --shards {n}
# and writes DIR/shards/shard-I-of-{n}.jsonl; then a merge job, started only after every shard
# succeeded, runs `codesign merge DIR` and writes DIR/summary.json and DIR/summary.csv.
# SLURM logs go to DIR/slurm-logs/. If a shard fails, the merge job is cancelled;
# `codesign missing DIR --shards {n}` prints the --array= list of shards to resubmit.
{phases}#
#   bash submit.sh          submit both jobs and return
#   bash submit.sh --wait   submit, then wait for the merge job; exits 0 only if it succeeded
#                           (the same: {WAIT_ENV}=1 bash submit.sh)
set -euo pipefail

wait=${{{WAIT_ENV}:-0}}
for arg in "$@"; do
    case $arg in
        --wait) wait=1 ;;
        *)
            echo "usage: $0 [--wait]" >&2
            exit 2
            ;;
    esac
done
case $wait in
    0 | 1) ;;
    *)
        echo "error: {WAIT_ENV} must be 0 or 1, not '$wait'" >&2
        exit 2
        ;;
esac

"#
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> ScriptSpec {
        ScriptSpec {
            bin: "/opt/codesign/bin/codesign".into(),
            problems: vec!["/data/p1.toml".into(), "/data/my problem's.toml".into()],
            out: "/scratch/run 1".into(),
            shards: 4,
            cpus_per_task: 8,
            partition: Some("short".into()),
            time: Some("01:30:00".into()),
            job_name: "study".into(),
            two_phase: false,
        }
    }

    fn args(problems: Vec<PathBuf>) -> SlurmOptions {
        SlurmOptions {
            problems,
            shards: 4,
            cpus_per_task: 2,
            out: PathBuf::from("out"),
            bin: PathBuf::from("bin"),
            partition: None,
            time: None,
            job_name: DEFAULT_JOB_NAME.into(),
        }
    }

    /// Options spelled as the command-line tool spells them.
    fn flag(f: Field) -> String {
        format!("--{}", f.name().replace('_', "-"))
    }

    /// A scratch directory with an executable `bin` and a problem file `p.toml`.
    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("codesign-slurm-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("p.toml"), "name = 'x'\n").unwrap();
        std::fs::write(dir.join("bin"), "#!/bin/sh\n").unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            std::fs::set_permissions(dir.join("bin"), std::fs::Permissions::from_mode(0o755))
                .unwrap();
        }
        dir
    }

    fn input_msg(r: Result<ScriptSpec, Error>) -> String {
        match r {
            Err(e) if e.is_user_input() => e.render(&flag),
            other => panic!("expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn quoting_survives_quotes_and_spaces() {
        assert_eq!(sh_quote("abc"), "'abc'");
        assert_eq!(sh_quote("a b"), "'a b'");
        assert_eq!(sh_quote("it's"), "'it'\\''s'");
        assert_eq!(sh_quote("$(rm -rf /)`x`"), "'$(rm -rf /)`x`'");
        assert_eq!(sh_quote(""), "''");
    }

    #[test]
    fn script_has_array_cpus_rayon_and_commands() {
        let s = render_script(&spec());
        assert!(s.starts_with("#!/usr/bin/env bash\n"));
        assert!(s.contains("        --array=0-3 \\\n"));
        assert!(s.contains("        --cpus-per-task=8 \\\n"));
        assert!(s.contains("export RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-8}\"\n"));
        assert!(s.contains(
            "exec '/opt/codesign/bin/codesign' batch '/data/p1.toml' '/data/my problem'\\''s.toml' \
             --out '/scratch/run 1' --shards 4\n"
        ));
        assert!(s.contains("'/opt/codesign/bin/codesign' merge \"$out\"\n"));
        assert!(s.contains("touch -- \"$out/slurm-logs/merge.$SLURM_JOB_ID.ok\"\n"));
        assert!(s.contains("merge_id=$(merge_job --parsable --wait) || status=$?\n"));
        assert!(s.contains("! -e \"$logs/merge.$merge_id.ok\""));
        assert!(s.contains("\"$bin\" missing \"$out\" --shards 4 "));
        assert!(s.contains("--dependency=\"afterok:$array_id\""));
        assert!(s.contains("--kill-on-invalid-dep=yes"));
        assert!(s.contains("--job-name='study' \\\n"));
        assert!(s.contains("--job-name='study-merge' \\\n"));
        assert_eq!(s.matches("        --partition='short' \\\n").count(), 2);
        assert_eq!(s.matches("        --time='01:30:00' \\\n").count(), 2);
        assert!(s.contains("out='/scratch/run 1'\n"));
        assert!(s.contains("wait=${CODESIGN_SLURM_WAIT:-0}\n"));
        // The job scripts are quoted here-documents: their delimiters each appear twice.
        assert_eq!(s.matches("CODESIGN_SHARD_JOB").count(), 2);
        assert_eq!(s.matches("CODESIGN_MERGE_JOB").count(), 2);
        assert!(s.contains("<<'CODESIGN_SHARD_JOB'\n"));
        assert!(s.ends_with("\"\n"));
        // No braces left over from the format string.
        assert!(!s.contains("{n}") && !s.contains("{bin}") && !s.contains("{{"));
    }

    #[test]
    fn a_combining_batch_runs_its_first_phase_as_an_array_the_shards_wait_for() {
        let one = render_script(&spec());
        assert!(!one.contains("first_id") && !one.contains("--phase"));
        let mut sp = spec();
        sp.two_phase = true;
        let s = render_script(&sp);
        assert!(s.contains(
            "exec '/opt/codesign/bin/codesign' batch '/data/p1.toml' '/data/my problem'\\''s.toml' \
             --out '/scratch/run 1' --shards 4 --phase first\n"
        ));
        assert!(s.contains("--shards 4\nCODESIGN_SHARD_JOB\n"));
        assert!(s.contains("--job-name='study-first' \\\n"));
        assert!(s.contains("--output=slurm-logs/first-%a-of-4.%A.out \\\n"));
        // the shard array waits for the whole first array; the merge for the shard array
        let shards = &s[s.find("if ! array_id=$(").unwrap()..];
        assert!(shards.contains("        --dependency=\"afterok:$first_id\" \\\n        --kill-on-invalid-dep=yes \\\n        --array=0-3"));
        assert!(s.contains("--dependency=\"afterok:$array_id\""));
        assert!(s.contains("scancel \"$array_id\" \"$first_id\""));
        assert_eq!(s.matches("CODESIGN_FIRST_JOB").count(), 2);
        assert_eq!(s.matches("CODESIGN_SHARD_JOB").count(), 2);
        assert_eq!(s.matches("        --partition='short' \\\n").count(), 3);
        assert!(s.contains("# An exploration with combine > 1"));
        assert!(!s.contains("{n}") && !s.contains("{{"));
        // a problem file exploring with combine > 1 makes the script two-phase
        let dir = scratch("two_phase");
        std::fs::write(dir.join("c.toml"), "[explore]\ncombine = 2\n").unwrap();
        assert!(
            !resolve(&args(vec![PathBuf::from("p.toml")]), &dir)
                .unwrap()
                .two_phase
        );
        let both = args(vec![PathBuf::from("p.toml"), PathBuf::from("c.toml")]);
        assert!(resolve(&both, &dir).unwrap().two_phase);
    }

    #[test]
    fn optional_options_are_left_out() {
        let mut sp = spec();
        sp.partition = None;
        sp.time = None;
        sp.shards = 1;
        let s = render_script(&sp);
        assert!(!s.contains("--partition"));
        assert!(!s.contains("--time"));
        assert!(s.contains("--array=0-0 \\\n"));
        assert!(s.contains("--shards 1\n"));
        // The continuation lines stay unbroken: each option line ends with a backslash.
        let block = s.split("sbatch --parsable \\\n").nth(1).unwrap();
        let opts: Vec<&str> = block.lines().take_while(|l| !l.contains("<<'")).collect();
        assert!(opts.iter().all(|l| l.ends_with(" \\")), "{opts:?}");
    }

    #[test]
    fn script_is_valid_bash() {
        // `bash -n` parses without running; skip where bash is absent.
        let Ok(out) = std::process::Command::new("bash").arg("--version").output() else {
            return;
        };
        if !out.status.success() {
            return;
        }
        let dir = scratch("syntax");
        let path = dir.join("submit.sh");
        std::fs::write(&path, render_script(&spec())).unwrap();
        let st = std::process::Command::new("bash")
            .arg("-n")
            .arg(&path)
            .status()
            .unwrap();
        assert!(st.success());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn time_formats() {
        for ok in [
            "00:00:01",
            "01:30:00",
            "100:00:00",
            "1-00:00:00",
            "7-12:59:59",
            "0-00:10:00",
        ] {
            assert!(validate_time(ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "1:2:3",
            "01:60:00",
            "01:00:60",
            "00:00:00",
            "0-00:00:00",
            "90",
            "01:30",
            "-01:00:00",
            "1-",
            "a-01:00:00",
            "01:00:00:00",
            "01:0a:00",
            " 01:00:00",
            "1--1:00:00",
        ] {
            assert!(validate_time(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn partitions_and_job_names() {
        assert!(validate_partition("short").is_ok());
        assert!(validate_partition("gpu-a100,cpu_1.x").is_ok());
        assert!(validate_partition("").is_err());
        assert!(validate_partition("a,,b").is_err());
        assert!(validate_partition("a b").is_err());
        assert!(validate_partition("a;rm").is_err());
        assert!(validate_job_name("codesign").is_ok());
        assert!(validate_job_name("study'1").is_ok());
        assert!(validate_job_name("").is_err());
        assert!(validate_job_name("a b").is_err());
        assert!(validate_job_name("a%j").is_err());
        assert!(validate_job_name(&"x".repeat(201)).is_err());
    }

    #[test]
    fn resolve_makes_paths_absolute_and_checks_files() {
        let dir = scratch("resolve");
        let mut a = args(vec![PathBuf::from("./p.toml")]);
        a.time = Some("00:10:00".into());
        let sp = resolve(&a, &dir).unwrap();
        assert_eq!(sp.bin, dir.join("bin").to_str().unwrap());
        assert_eq!(
            sp.problems,
            vec![dir.join("p.toml").to_str().unwrap().to_owned()]
        );
        assert_eq!(sp.out, dir.join("out").to_str().unwrap());
        assert!(Path::new(&sp.out).is_absolute());
        assert_eq!(sp.time.as_deref(), Some("00:10:00"));

        let m = input_msg(resolve(&args(vec![PathBuf::from("nope.toml")]), &dir));
        assert!(
            m.contains("nope.toml") && m.contains("does not exist"),
            "{m}"
        );

        let mut a = args(vec![PathBuf::from("p.toml")]);
        a.bin = PathBuf::from("missing");
        let m = input_msg(resolve(&a, &dir));
        assert!(m.contains("--bin"), "{m}");

        // A non-executable file is refused as the binary.
        let mut a = args(vec![PathBuf::from("p.toml")]);
        a.bin = PathBuf::from("p.toml");
        let m = input_msg(resolve(&a, &dir));
        assert!(m.contains("not executable"), "{m}");

        // --out naming an existing file is refused.
        let mut a = args(vec![PathBuf::from("p.toml")]);
        a.out = PathBuf::from("p.toml");
        let m = input_msg(resolve(&a, &dir));
        assert!(m.contains("not a directory"), "{m}");

        // A newline in a path could end a here-document line: refused.
        let mut a = args(vec![PathBuf::from("p.toml")]);
        a.out = PathBuf::from("out\nCODESIGN_SHARD_JOB");
        let m = input_msg(resolve(&a, &dir));
        assert!(m.contains("control characters"), "{m}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn resolve_rejects_bad_numbers_and_formats() {
        let dir = scratch("numbers");
        let base = || args(vec![PathBuf::from("p.toml")]);
        let mut a = base();
        a.shards = 0;
        assert!(input_msg(resolve(&a, &dir)).contains("--shards"));
        let mut a = base();
        a.cpus_per_task = 0;
        assert!(input_msg(resolve(&a, &dir)).contains("--cpus-per-task"));
        let mut a = base();
        a.time = Some("1h".into());
        assert!(input_msg(resolve(&a, &dir)).contains("--time"));
        let mut a = base();
        a.partition = Some("a b".into());
        assert!(input_msg(resolve(&a, &dir)).contains("--partition"));
        let mut a = base();
        a.job_name = "has space".into();
        assert!(input_msg(resolve(&a, &dir)).contains("--job-name"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
