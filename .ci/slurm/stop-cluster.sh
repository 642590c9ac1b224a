#!/usr/bin/env bash
# Stops the daemons that start-cluster.sh started, by the PIDs it recorded in ROOT/pids, and
# nothing else. Jobs still in the cluster are cancelled first, so that no job step outlives it.
# A PID is only signalled while /proc/PID/cmdline still names the daemon and this ROOT (guards
# against a PID reused since). Safe to call twice, or when the cluster never fully started.
#
#   bash .ci/slurm/stop-cluster.sh [ROOT]          # ROOT defaults to /tmp/codesign-slurm
set -uo pipefail

root=${1:-${CODESIGN_SLURM_ROOT:-/tmp/codesign-slurm}}
[[ $root == /* ]] || root="$PWD/$root"
pidfile="$root/pids"
export PATH="$PATH:/usr/sbin:/sbin"

if [[ ! -e $pidfile ]]; then
    echo "stop-cluster: no cluster recorded in $root"
    exit 0
fi

# True while PID $1 is alive and is daemon $2 started with this root.
ours() {
    local pid=$1 name=$2 cmd
    [[ -r /proc/$pid/cmdline ]] || return 1
    cmd=$(tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null) || return 1
    [[ $cmd == *"$name"* && $cmd == *"$root/"* ]]
}

# Cancel remaining jobs while slurmctld and slurmd still run, and give their steps a moment.
if [[ -e $root/etc/slurm.conf ]] && grep -q '^slurmctld ' "$pidfile"; then
    export SLURM_CONF="$root/etc/slurm.conf"
    if timeout 10 squeue -h -o '%i' 2>/dev/null | grep -q .; then
        timeout 10 scancel --full --quiet --user=root 2>/dev/null || true
        for ((i = 0; i < 100; i++)); do
            timeout 5 squeue -h -t running,completing -o '%i' 2>/dev/null | grep -q . || break
            sleep 0.1
        done
    fi
fi

# Stop in reverse start order: slurmd, slurmctld, munged.
status=0
stopped=()
while read -r name pid; do
    [[ -n ${name:-} && $pid =~ ^[0-9]+$ ]] || continue
    if ! ours "$pid" "$name"; then
        continue
    fi
    kill -TERM "$pid" 2>/dev/null || true
    for ((i = 0; i < 100; i++)); do
        ours "$pid" "$name" || break
        sleep 0.1
    done
    if ours "$pid" "$name"; then
        echo "stop-cluster: $name ($pid) ignored SIGTERM for 10 s; sending SIGKILL" >&2
        kill -KILL "$pid" 2>/dev/null || true
        sleep 0.2
        if ours "$pid" "$name"; then
            echo "stop-cluster: could not stop $name ($pid)" >&2
            status=1
            continue
        fi
    fi
    stopped+=("$name($pid)")
done < <(tac "$pidfile")

if [[ $status == 0 ]]; then
    rm -f -- "$pidfile"
fi
echo "stop-cluster: stopped ${stopped[*]:-nothing (already gone)}"
exit $status
