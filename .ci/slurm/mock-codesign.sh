#!/usr/bin/env bash
# A stand-in for the `codesign` binary that implements, crudely, the command-line contract of
# `codesign batch/merge/missing/slurm-script`, so that the SLURM scripts in this folder can be
# proven on a real cluster before the real commands exist:
#
#   mock-codesign.sh batch PATH... --out DIR                 all jobs: DIR/summary.{json,csv}
#   mock-codesign.sh batch PATH... --out DIR --shard I/N     shard I: DIR/shards/shard-I-of-N.jsonl
#   mock-codesign.sh batch PATH... --out DIR --shards N      I from SLURM_ARRAY_TASK_ID
#   mock-codesign.sh merge DIR                               shards -> DIR/summary.{json,csv}
#   mock-codesign.sh missing DIR --shards N                  --array= list of missing shards
#   mock-codesign.sh slurm-script PROBLEM... --shards N --cpus-per-task C [--out DIR] [--bin PATH]
#                    [--partition P] [--time HH:MM:SS] [--job-name NAME]
#
# Each problem file stands for MOCK_JOBS_PER_PROBLEM (default 6) jobs, numbered across all
# problems in order; job g belongs to shard g mod N, and its result is a hash of the problem
# file's bytes and g. A shard writes one JSON line per job it owns (temp file, then rename);
# merge checks that every shard of one N is there and that the jobs are exactly 0..K-1, and
# writes the same bytes as the unsharded run. Under SLURM a batch task also checks that
# RAYON_NUM_THREADS equals SLURM_CPUS_PER_TASK. slurm-script prints byte for byte what
# codesign/src/cli/slurm_script.rs prints. Bad input exits 2, like the real binary.
set -euo pipefail

die() {
    echo "error: $*" >&2
    exit 2
}

jobs_per_problem=${MOCK_JOBS_PER_PROBLEM:-6}
[[ $jobs_per_problem =~ ^[1-9][0-9]*$ ]] || die "MOCK_JOBS_PER_PROBLEM must be a positive integer"

# Lexically absolute path: relative to $PWD, with "." components dropped (as Rust's
# std::path::absolute does on Unix for the simple paths used here).
absolute() {
    local p=$1
    [[ -n $p ]] || die "empty path"
    [[ $p == /* ]] || p="$PWD/$p"
    while [[ $p == *"/./"* ]]; do p=${p//\/.\//\/}; done
    [[ $p == */. ]] && p=${p%/.}
    while [[ $p == *//* ]]; do p=${p//\/\//\/}; done
    printf '%s' "$p"
}

# One job's result line (JSON, no trailing newline).
job_line() {
    local g=$1 problem_index=$2 file=$3 h
    h=$({ cat -- "$file"; printf '|%s' "$g"; } | sha256sum | cut -c1-16)
    printf '{"job":%d,"problem":%d,"value":"%s"}' "$g" "$problem_index" "$h"
}

# summary.json / summary.csv from job lines on stdin (already in job order), into DIR.
write_summary() {
    local dir=$1 lines=() l tmp
    mapfile -t lines
    tmp="$dir/.summary.json.tmp.$$"
    {
        printf '{"jobs":[\n'
        local i
        for ((i = 0; i < ${#lines[@]}; i++)); do
            if ((i + 1 < ${#lines[@]})); then printf '%s,\n' "${lines[i]}"; else printf '%s\n' "${lines[i]}"; fi
        done
        printf ']}\n'
    } >"$tmp"
    mv -f -- "$tmp" "$dir/summary.json"
    tmp="$dir/.summary.csv.tmp.$$"
    {
        printf 'job,problem,value\n'
        for l in "${lines[@]}"; do
            sed -E 's/^\{"job":([0-9]+),"problem":([0-9]+),"value":"([0-9a-f]+)"\}$/\1,\2,\3/' <<<"$l"
        done
    } >"$tmp"
    mv -f -- "$tmp" "$dir/summary.csv"
}

cmd_batch() {
    local problems=() out="" shard="" shards="" a
    while (($#)); do
        case $1 in
            --out) (($# >= 2)) || die "--out needs a value"; out=$2; shift 2 ;;
            --shard) (($# >= 2)) || die "--shard needs I/N"; shard=$2; shift 2 ;;
            --shards) (($# >= 2)) || die "--shards needs N"; shards=$2; shift 2 ;;
            --*) die "batch: unknown option $1" ;;
            *) problems+=("$1"); shift ;;
        esac
    done
    ((${#problems[@]})) || die "batch: no problem files"
    [[ -n $out ]] || die "batch: --out DIR is required"
    [[ -z $shard || -z $shards ]] || die "batch: --shard and --shards exclude each other"
    for a in "${problems[@]}"; do [[ -f $a ]] || die "problem file $a does not exist"; done

    local i="" n=""
    if [[ -n $shard ]]; then
        [[ $shard =~ ^([0-9]+)/([0-9]+)$ ]] || die "--shard $shard: expected I/N"
        i=$((10#${BASH_REMATCH[1]}))
        n=$((10#${BASH_REMATCH[2]}))
    elif [[ -n $shards ]]; then
        [[ $shards =~ ^[0-9]+$ ]] || die "--shards $shards: expected a number"
        n=$((10#$shards))
        [[ -n ${SLURM_ARRAY_TASK_ID:-} ]] || die "--shards needs SLURM_ARRAY_TASK_ID (run it as a SLURM array task, or use --shard I/N)"
        [[ $SLURM_ARRAY_TASK_ID =~ ^[0-9]+$ ]] || die "SLURM_ARRAY_TASK_ID=$SLURM_ARRAY_TASK_ID is not a number"
        i=$((10#$SLURM_ARRAY_TASK_ID))
    fi
    if [[ -n $n ]]; then
        ((n >= 1)) || die "the number of shards must be at least 1"
        ((i < n)) || die "shard $i does not exist among $n shards"
    fi
    if [[ -n ${SLURM_JOB_ID:-} && -n ${SLURM_CPUS_PER_TASK:-} ]]; then
        if [[ ${RAYON_NUM_THREADS:-} != "$SLURM_CPUS_PER_TASK" ]]; then
            echo "mock-codesign: RAYON_NUM_THREADS='${RAYON_NUM_THREADS:-}' but SLURM_CPUS_PER_TASK=$SLURM_CPUS_PER_TASK" >&2
            exit 1
        fi
    fi

    mkdir -p -- "$out"
    local g=0 p k lines=()
    for ((p = 0; p < ${#problems[@]}; p++)); do
        for ((k = 0; k < jobs_per_problem; k++)); do
            if [[ -z $n ]] || ((g % n == i)); then
                lines+=("$(job_line "$g" "$p" "${problems[p]}")")
            fi
            g=$((g + 1))
        done
    done
    if [[ -z $n ]]; then
        printf '%s\n' "${lines[@]}" | write_summary "$out"
        echo "batch: $g jobs -> $out/summary.json, $out/summary.csv"
    else
        mkdir -p -- "$out/shards"
        local final="$out/shards/shard-$i-of-$n.jsonl" tmp
        tmp="$out/shards/.shard-$i-of-$n.jsonl.tmp.$$"
        if ((${#lines[@]})); then printf '%s\n' "${lines[@]}" >"$tmp"; else : >"$tmp"; fi
        mv -f -- "$tmp" "$final"
        echo "batch: shard $i of $n: ${#lines[@]} of $g jobs -> $final"
    fi
}

# Prints the shard indices of 0..N-1 with no file in DIR/shards, as a SLURM --array= list.
missing_list() {
    local dir=$1 n=$2 i start=-1 out=()
    for ((i = 0; i <= n; i++)); do
        if ((i < n)) && [[ ! -f $dir/shards/shard-$i-of-$n.jsonl ]]; then
            ((start >= 0)) || start=$i
        elif ((start >= 0)); then
            if ((start == i - 1)); then out+=("$start"); else out+=("$start-$((i - 1))"); fi
            start=-1
        fi
    done
    local IFS=,
    printf '%s' "${out[*]}"
}

cmd_missing() {
    local dir="" n=""
    while (($#)); do
        case $1 in
            --shards) (($# >= 2)) || die "--shards needs N"; n=$2; shift 2 ;;
            --*) die "missing: unknown option $1" ;;
            *) [[ -z $dir ]] || die "missing: one DIR only"; dir=$1; shift ;;
        esac
    done
    [[ -n $dir ]] || die "missing: DIR is required"
    [[ $n =~ ^[0-9]+$ ]] && ((10#$n >= 1)) || die "missing: --shards N (N >= 1) is required"
    missing_list "$dir" "$((10#$n))"
    echo
}

cmd_merge() {
    (($# == 1)) || die "merge: expected exactly one DIR"
    local dir=$1 f n="" name
    [[ -d $dir/shards ]] || die "merge: $dir/shards does not exist"
    shopt -s nullglob
    local files=("$dir"/shards/shard-*-of-*.jsonl)
    ((${#files[@]})) || die "merge: no shard files in $dir/shards"
    for f in "${files[@]}"; do
        name=${f##*/}
        [[ $name =~ ^shard-([0-9]+)-of-([0-9]+)\.jsonl$ ]] || die "merge: unexpected file $name"
        if [[ -z $n ]]; then n=${BASH_REMATCH[2]}; fi
        [[ ${BASH_REMATCH[2]} == "$n" ]] || die "merge: shards of different counts ($n and ${BASH_REMATCH[2]}) in $dir/shards"
    done
    local miss
    miss=$(missing_list "$dir" "$n")
    [[ -z $miss ]] || { echo "error: merge: shards missing: $miss (of $n)" >&2; exit 1; }
    local sorted
    sorted=$(cat -- "$dir"/shards/shard-*-of-"$n".jsonl | LC_ALL=C sort -t: -k2,2n)
    # Jobs must be exactly 0..K-1, each once.
    local expect=0 line job
    while IFS= read -r line; do
        [[ $line =~ ^\{\"job\":([0-9]+), ]] || { echo "error: merge: bad line: $line" >&2; exit 1; }
        job=${BASH_REMATCH[1]}
        ((job == expect)) || { echo "error: merge: expected job $expect, found $job" >&2; exit 1; }
        expect=$((expect + 1))
    done <<<"$sorted"
    printf '%s\n' "$sorted" | write_summary "$dir"
    echo "merge: $n shards, $expect jobs -> $dir/summary.json, $dir/summary.csv"
}

# Prints what `codesign slurm-script` prints (codesign/src/cli/slurm_script.rs, render_script).
cmd_slurm_script() {
    local problems=() shards="" cpus="" out="codesign-batch" bin="" partition="" time="" job_name="codesign"
    local have_partition=0 have_time=0
    while (($#)); do
        case $1 in
            --shards) (($# >= 2)) || die "--shards needs N"; shards=$2; shift 2 ;;
            --cpus-per-task) (($# >= 2)) || die "--cpus-per-task needs C"; cpus=$2; shift 2 ;;
            --out) (($# >= 2)) || die "--out needs DIR"; out=$2; shift 2 ;;
            --bin) (($# >= 2)) || die "--bin needs PATH"; bin=$2; shift 2 ;;
            --partition) (($# >= 2)) || die "--partition needs P"; partition=$2; have_partition=1; shift 2 ;;
            --time) (($# >= 2)) || die "--time needs HH:MM:SS"; time=$2; have_time=1; shift 2 ;;
            --job-name) (($# >= 2)) || die "--job-name needs NAME"; job_name=$2; shift 2 ;;
            --*) die "slurm-script: unknown option $1" ;;
            *) problems+=("$1"); shift ;;
        esac
    done
    ((${#problems[@]})) || die "slurm-script: no problem files"
    [[ $shards =~ ^[0-9]+$ ]] && ((10#$shards >= 1)) || die "--shards must be at least 1"
    [[ $cpus =~ ^[0-9]+$ ]] && ((10#$cpus >= 1)) || die "--cpus-per-task must be at least 1"
    shards=$((10#$shards))
    cpus=$((10#$cpus))
    if ((have_time)); then
        [[ $time =~ ^([0-9]{1,5}-)?[0-9]{1,6}:[0-5][0-9]:[0-5][0-9]$ ]] || die "--time $time: expected HH:MM:SS or D-HH:MM:SS"
        [[ $time =~ [1-9] ]] || die "--time $time: the time limit must be above zero"
    fi
    if ((have_partition)); then
        [[ $partition =~ ^[A-Za-z0-9_.-]+(,[A-Za-z0-9_.-]+)*$ ]] || die "--partition $partition: bad partition name"
    fi
    [[ -n $job_name && ! $job_name =~ [[:space:]%] ]] || die "--job-name $job_name: bad job name"
    [[ -n $bin ]] || bin=${BASH_SOURCE[0]}
    bin=$(absolute "$bin")
    [[ -f $bin && -x $bin ]] || die "--bin $bin is not an executable file"
    local p abs_problems=()
    for p in "${problems[@]}"; do
        p=$(absolute "$p")
        [[ -f $p ]] || die "problem file $p does not exist or is not a file"
        abs_problems+=("$p")
    done
    out=$(absolute "$out")
    [[ ! -e $out || -d $out ]] || die "--out $out exists and is not a directory"

    q() { local s=${1//\'/\'\\\'\'}; printf "'%s'" "$s"; }
    local qbin qout qproblems="" common="" n=$shards
    qbin=$(q "$bin")
    qout=$(q "$out")
    for p in "${abs_problems[@]}"; do qproblems+="${qproblems:+ }$(q "$p")"; done
    ((have_partition)) && common+="        --partition=$(q "$partition") \\"$'\n'
    ((have_time)) && common+="        --time=$(q "$time") \\"$'\n'
    local wait_env=CODESIGN_SLURM_WAIT
    cat <<EOF
#!/usr/bin/env bash
# SLURM submit script generated by \`codesign slurm-script\`.
#
# Submits a job array of $n task(s), one shard each: task I runs
#   codesign batch PROBLEM... --out DIR --shards $n
# and writes DIR/shards/shard-I-of-$n.jsonl; then a merge job, started only after every shard
# succeeded, runs \`codesign merge DIR\` and writes DIR/summary.json and DIR/summary.csv.
# SLURM logs go to DIR/slurm-logs/. If a shard fails, the merge job is cancelled;
# \`codesign missing DIR --shards $n\` prints the --array= list of shards to resubmit.
#
#   bash submit.sh          submit both jobs and return
#   bash submit.sh --wait   submit, then wait for the merge job; exits 0 only if it succeeded
#                           (the same: $wait_env=1 bash submit.sh)
set -euo pipefail

wait=\${$wait_env:-0}
for arg in "\$@"; do
    case \$arg in
        --wait) wait=1 ;;
        *)
            echo "usage: \$0 [--wait]" >&2
            exit 2
            ;;
    esac
done
case \$wait in
    0 | 1) ;;
    *)
        echo "error: $wait_env must be 0 or 1, not '\$wait'" >&2
        exit 2
        ;;
esac

bin=$qbin
out=$qout
logs="\$out/slurm-logs"
mkdir -p -- "\$out/shards" "\$logs"
rm -f -- "\$logs"/merge.*.ok

array_id=\$(
    sbatch --parsable \\
        --job-name=$(q "$job_name") \\
        --array=0-$((n - 1)) \\
        --cpus-per-task=$cpus \\
${common}        --chdir="\$out" \\
        --output=slurm-logs/shard-%a-of-$n.%A.out \\
        <<'CODESIGN_SHARD_JOB'
#!/usr/bin/env bash
set -euo pipefail
export RAYON_NUM_THREADS="\${SLURM_CPUS_PER_TASK:-$cpus}"
exec $qbin batch $qproblems --out $qout --shards $n
CODESIGN_SHARD_JOB
)
array_id=\${array_id%%;*}
echo "submitted shard array job \$array_id ($n task(s)), logs in \$logs"

merge_job() {
    sbatch "\$@" \\
        --job-name=$(q "$job_name-merge") \\
        --dependency="afterok:\$array_id" \\
        --kill-on-invalid-dep=yes \\
        --cpus-per-task=1 \\
${common}        --chdir="\$out" \\
        --output=slurm-logs/merge.%j.out \\
        <<'CODESIGN_MERGE_JOB'
#!/usr/bin/env bash
set -euo pipefail
out=$qout
$qbin merge "\$out"
touch -- "\$out/slurm-logs/merge.\$SLURM_JOB_ID.ok"
CODESIGN_MERGE_JOB
}

if [[ \$wait == 0 ]]; then
    if ! merge_id=\$(merge_job --parsable); then
        echo "error: submitting the merge job failed; cancelling shard array job \$array_id" >&2
        scancel "\$array_id" 2>/dev/null || true
        exit 1
    fi
    echo "submitted merge job \${merge_id%%;*} (runs after every shard of job \$array_id succeeds)"
    echo "results will be in \$out/summary.json and \$out/summary.csv"
    exit 0
fi

# sbatch --wait exits 0 for a job cancelled before it started (the merge job when a shard
# failed), so success is the marker file the merge job writes after \`codesign merge\` succeeded.
echo "waiting for the merge job (after every shard of job \$array_id)..."
status=0
merge_id=\$(merge_job --parsable --wait) || status=\$?
merge_id=\${merge_id%%;*}
if [[ \$status != 0 || -z \$merge_id || ! -e "\$logs/merge.\$merge_id.ok" ]]; then
    echo "error: merge job \${merge_id:-?} failed or was cancelled (sbatch exit \$status); see \$logs" >&2
    missing=\$("\$bin" missing "\$out" --shards $n 2>/dev/null) || missing=""
    missing=\${missing#--array=}
    if [[ -n \$missing ]]; then
        echo "error: shards without results: \$missing (resubmit with --array=\$missing)" >&2
    fi
    scancel "\$array_id" 2>/dev/null || true
    exit 1
fi
echo "merge job \$merge_id done: \$out/summary.json and \$out/summary.csv"
EOF
}

(($#)) || die "usage: mock-codesign.sh {batch|merge|missing|slurm-script} ..."
sub=$1
shift
case $sub in
    batch) cmd_batch "$@" ;;
    merge) cmd_merge "$@" ;;
    missing) cmd_missing "$@" ;;
    slurm-script) cmd_slurm_script "$@" ;;
    *) die "unknown subcommand $sub" ;;
esac
