#!/usr/bin/env bash
# End-to-end test of sharded batch runs on a real (single-node, loopback) SLURM cluster.
#
#   bash .ci/slurm/test.sh CODESIGN_BIN PROBLEM... [--combine COMBINE_PROBLEM]
#   e.g. bash .ci/slurm/test.sh target/release/codesign problems/batch.toml \
#            --combine problems/three-mass-chain-combine.toml
#
# Builds nothing. Needs slurm-wlm and munge (install.sh) and root. Steps:
#   1. runs the unsharded batch locally: BIN batch PROBLEM... --out WORK/local;
#   2. starts the cluster (start-cluster.sh), and always stops it again on exit (trap);
#   3. test "sharded": `BIN slurm-script PROBLEM... --shards 4 ...` writes a submit script, run
#      with --wait (sbatch --wait on the merge job); summary.json and summary.csv must equal
#      the local run's byte for byte, and all 4 shard files must be there;
#   4. test "failing shard": the same through a wrapper binary whose array task 2 fails; the
#      wait (CODESIGN_SLURM_WAIT=1) must fail, no summary may appear, and
#      `BIN missing DIR --shards 4` must print 2;
#   5. test "two-phase" (with --combine: an explore file with `combine > 1`): its submit script
#      runs a first array (the singles), the shard array after it (afterok), then the merge;
#      summary.json and summary.csv must equal its local unsharded batch's byte for byte.
# On any failure it prints the SLURM daemon logs and job logs, and exits non-zero. The last
# line is always `slurm: P passed, F failed`.
#
# Environment: CODESIGN_SLURM_ROOT (cluster root, default /tmp/codesign-slurm),
# CODESIGN_SLURM_TIMEOUT (seconds allowed per submit script run, default 600),
# CODESIGN_SLURM_CPUS_PER_TASK (default: 2 if the machine has 4+ CPUs, else 1),
# CODESIGN_SLURM_KEEP=1 (keep the work directory).
set -uo pipefail

here=$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")" && pwd)
root=${CODESIGN_SLURM_ROOT:-/tmp/codesign-slurm}
[[ $root == /* ]] || root="$PWD/$root"
wait_timeout=${CODESIGN_SLURM_TIMEOUT:-600}
shards=4
passed=0
failed=0
cluster_started=0
work=""
child=""

now_ns() { date +%s%N; }
secs_since() {
    local ms=$((($(now_ns) - $1) / 1000000))
    printf '%d.%03d' $((ms / 1000)) $((ms % 1000))
}
say() { echo "slurm test: $*"; }

dump_logs() {
    local f
    echo "===== slurm logs =====" >&2
    for f in "$root"/munge/munged.log "$root"/log/slurmctld.log "$root"/log/slurmd.log; do
        [[ $cluster_started == 1 && -s $f ]] || continue
        echo "----- $f (last 60 lines) -----" >&2
        tail -n 60 "$f" >&2
    done
    if [[ -n $work ]]; then
        for f in "$work"/*/slurm-logs/*.out "$work"/*.log; do
            [[ -e $f ]] || continue
            echo "----- $f -----" >&2
            tail -n 60 "$f" >&2
        done
    fi
    if [[ $cluster_started == 1 && -n ${SLURM_CONF:-} ]]; then
        echo "----- squeue -----" >&2
        timeout 10 squeue -a -o '%.10i %.20j %.10T %.20r' >&2 2>&1 || true
    fi
    echo "======================" >&2
}

on_exit() {
    local rc=$?
    trap - EXIT INT TERM
    if ((rc != 0 && failed == 0)); then
        # Aborted before or between the tests (setup failure, timeout, signal).
        failed=$((failed + 1))
    fi
    if [[ -n $child ]]; then
        # A submit script still running (signal): timeout forwards this to its process group.
        kill -TERM "$child" 2>/dev/null
        wait "$child" 2>/dev/null
    fi
    if ((failed > 0)); then
        dump_logs
    fi
    if [[ $cluster_started == 1 ]]; then
        bash "$here/stop-cluster.sh" "$root" || {
            echo "slurm test: FAILED to stop the cluster daemons" >&2
            failed=$((failed + 1))
        }
    fi
    if [[ -n $work && -d $work ]]; then
        if ((failed == 0)) && [[ ${CODESIGN_SLURM_KEEP:-0} != 1 ]]; then
            rm -rf -- "$work"
        else
            echo "slurm test: work directory kept: $work" >&2
        fi
    fi
    echo "slurm: $passed passed, $failed failed"
    if ((failed > 0)); then exit 1; fi
    exit 0
}
trap on_exit EXIT
trap 'echo "slurm test: interrupted" >&2; exit 130' INT
trap 'echo "slurm test: terminated" >&2; exit 143' TERM

abort() {
    echo "slurm test: error: $*" >&2
    exit 1
}

# A test failed: count it, say why, and go on to the next test.
fail() {
    echo "slurm test: FAIL: $*" >&2
    failed=$((failed + 1))
}

(($# >= 2)) || abort "usage: test.sh CODESIGN_BIN PROBLEM... [--combine COMBINE_PROBLEM]"
bin=$1
shift
[[ $bin == */* ]] || bin="./$bin"
[[ $bin == /* ]] || bin="$PWD/$bin"
[[ -f $bin && -x $bin ]] || abort "codesign binary $bin is not an executable file (build it first)"
problems=()
combine=""
while (($# > 0)); do
    p=$1
    shift
    if [[ $p == --combine ]]; then
        (($# > 0)) || abort "--combine needs a problem file"
        p=$1
        shift
        [[ $p == /* ]] || p="$PWD/$p"
        [[ -f $p ]] || abort "problem file $p does not exist"
        combine=$p
        continue
    fi
    [[ $p == /* ]] || p="$PWD/$p"
    [[ -f $p ]] || abort "problem file $p does not exist"
    problems+=("$p")
done
((${#problems[@]} > 0)) || abort "usage: test.sh CODESIGN_BIN PROBLEM... [--combine COMBINE_PROBLEM]"
[[ $wait_timeout =~ ^[1-9][0-9]*$ ]] || abort "CODESIGN_SLURM_TIMEOUT must be a positive number of seconds"
if [[ -n ${CODESIGN_SLURM_CPUS_PER_TASK:-} ]]; then
    cpt=$CODESIGN_SLURM_CPUS_PER_TASK
elif (($(nproc) >= 4)); then
    cpt=2
else
    cpt=1
fi
export PATH="$PATH:/usr/sbin:/sbin"

# One test run per machine at a time: the cluster root and ports are shared. Children that may
# outlive a killed run (daemons, sbatch) get the lock's descriptor closed (9>&-), so a stale
# cluster never holds the lock; the next run cleans it up instead.
exec 9>"$root.lock"
flock -n 9 || abort "another slurm test holds $root.lock"

work=$(mktemp -d /tmp/codesign-slurm-test.XXXXXX) || abort "mktemp failed"
chmod 0755 "$work"

# 1. The references: the unsharded local runs (DIR NAME PROBLEM...).
local_batch() {
    local dir=$1 name=$2 f
    shift 2
    t0=$(now_ns)
    if ! "$bin" batch "$@" --out "$dir" >"$dir.batch.log" 2>&1 9>&-; then
        cat "$dir.batch.log" >&2
        abort "the local unsharded $name batch failed"
    fi
    for f in summary.json summary.csv; do
        [[ -s $dir/$f ]] || abort "the local $name batch wrote no $dir/$f"
    done
    say "local unsharded $name batch: $(secs_since "$t0") s"
}
local_batch "$work/local" main "${problems[@]}"
if [[ -n $combine ]]; then
    local_batch "$work/local-combine" two-phase "$combine"
fi

# 2. The cluster.
t0=$(now_ns)
cluster_started=1
bash "$here/start-cluster.sh" "$root" 9>&- || abort "the SLURM cluster did not start"
# shellcheck source=/dev/null
source "$root/env"
say "cluster start: $(secs_since "$t0") s"

# Generates the submit script for output dir $1 and binary $2 into $1.submit.sh, for the
# problems after them (default: the main ones).
make_script() {
    local out=$1 with=$2
    shift 2
    (($# > 0)) || set -- "${problems[@]}"
    "$bin" slurm-script "$@" --shards "$shards" --cpus-per-task "$cpt" \
        --out "$out" --bin "$with" --partition ci --time 00:30:00 --job-name codesign-ci \
        >"$out.submit.sh" 2>"$out.slurm-script.log"
}

# 3. (and 5.) A sharded run on the cluster must reproduce the local summary byte for byte:
# test_sharded NAME LOCAL_DIR PROBLEM...
test_sharded() {
    local name=$1 reference=$2 out="$work/$1" t rc=0 f i ok=1
    shift 2
    if ! make_script "$out" "$bin" "$@"; then
        cat "$out.slurm-script.log" >&2
        fail "$name: codesign slurm-script failed"
        return
    fi
    t=$(now_ns)
    # In the background with `wait`, so that a signal to this script is handled at once.
    timeout "$wait_timeout" bash "$out.submit.sh" --wait >"$out-submit.log" 2>&1 9>&- &
    child=$!
    wait "$child" || rc=$?
    child=""
    say "$name: $shards-task array(s) + merge (submit to merge done): $(secs_since "$t") s"
    if ((rc != 0)); then
        cat "$out-submit.log" >&2
        if ((rc == 124)); then
            fail "$name: the submit script did not finish within $wait_timeout s"
        else
            fail "$name: the submit script exited with $rc"
        fi
        return
    fi
    for ((i = 0; i < shards; i++)); do
        f="$out/shards/shard-$i-of-$shards.jsonl"
        if [[ ! -f $f ]]; then
            fail "$name: $f is missing"
            ok=0
        fi
    done
    for f in summary.json summary.csv; do
        if [[ ! -f $out/$f ]]; then
            fail "$name: merge wrote no $out/$f"
            ok=0
        elif ! cmp -s -- "$reference/$f" "$out/$f"; then
            fail "$name: $f differs from the local unsharded run's:"
            diff -- "$reference/$f" "$out/$f" | head -n 20 >&2
            ok=0
        fi
    done
    if ((ok)); then
        say "$name: summary.json and summary.csv identical to the local run: PASS"
        passed=$((passed + 1))
    fi
}

# 4. A failing shard must fail the wait, leave no summary, and show up in `missing`.
test_failing_shard() {
    local out="$work/failing" wrapper="$work/fail-shard-2.sh" t rc=0 listed ok=1
    {
        echo '#!/usr/bin/env bash'
        echo 'if [[ ${SLURM_ARRAY_TASK_ID:-} == 2 ]]; then echo "injected failure in shard 2" >&2; exit 3; fi'
        printf 'exec %q "$@"\n' "$bin"
    } >"$wrapper"
    chmod 0755 "$wrapper"
    if ! make_script "$out" "$wrapper"; then
        cat "$out.slurm-script.log" >&2
        fail "failing shard: codesign slurm-script failed"
        return
    fi
    t=$(now_ns)
    CODESIGN_SLURM_WAIT=1 timeout "$wait_timeout" bash "$out.submit.sh" >"$work/failing-submit.log" 2>&1 9>&- &
    child=$!
    wait "$child" || rc=$?
    child=""
    say "failing shard: submit to reported failure: $(secs_since "$t") s"
    if ((rc == 0)); then
        cat "$work/failing-submit.log" >&2
        fail "failing shard: the submit script succeeded although shard 2 failed"
        ok=0
    elif ((rc == 124)); then
        cat "$work/failing-submit.log" >&2
        fail "failing shard: the wait did not end within $wait_timeout s (merge job left pending?)"
        return
    fi
    if [[ -e $out/summary.json || -e $out/summary.csv ]]; then
        fail "failing shard: a summary was written although shard 2 failed"
        ok=0
    fi
    if ! listed=$("$bin" missing "$out" --shards "$shards" 2>"$work/failing-missing.log"); then
        cat "$work/failing-missing.log" >&2
        fail "failing shard: codesign missing failed"
        ok=0
    else
        listed=${listed//[[:space:]]/}
        listed=${listed#--array=}
        if [[ $listed != 2 ]]; then
            fail "failing shard: codesign missing printed '$listed', expected 2"
            ok=0
        fi
    fi
    if ((ok)); then
        say "failing shard: wait failed, no summary, missing = 2: PASS"
        passed=$((passed + 1))
    fi
}

test_sharded sharded "$work/local" "${problems[@]}"
test_failing_shard
if [[ -n $combine ]]; then
    test_sharded two-phase "$work/local-combine" "$combine"
fi

# Nothing may be left in the queue.
left=$(timeout 10 squeue -h -o '%i %j %T' 2>&1) || left="squeue failed: $left"
if [[ -n $left ]]; then
    fail "jobs left in the queue: $left"
fi
((failed == 0))
