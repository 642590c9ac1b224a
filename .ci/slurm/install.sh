#!/usr/bin/env bash
# Installs a single-node SLURM (Debian's slurm-wlm: slurmctld + slurmd + client tools) and munge.
# Idempotent and quiet: when everything is already installed it returns at once without touching
# apt. Needs root (CI runs as root on a fresh Debian machine without systemd).
#
#   bash .ci/slurm/install.sh
#
# Installing never starts daemons here: there is no systemd and policy-rc.d forbids it; the
# cluster is started by hand by start-cluster.sh.
set -euo pipefail

need=(slurm-wlm munge)
# The binaries the scripts rely on; if all are present, there is nothing to do.
bins=(munged slurmctld slurmd sbatch squeue scontrol sacct sinfo)

# Never run a slurm client here to ask its version: without SLURM_CONF it looks the controller up
# in DNS. Ask dpkg.
pkg_version() { dpkg-query -W -f='${Version}' slurm-wlm 2>/dev/null || echo unknown; }

have_all=1
for b in "${bins[@]}"; do
    # slurmctld/slurmd/munged live in /usr/sbin, which may not be on a non-root PATH.
    if ! command -v "$b" >/dev/null 2>&1 && [[ ! -x "/usr/sbin/$b" ]]; then
        have_all=0
        break
    fi
done
if [[ $have_all == 1 ]]; then
    echo "slurm install: already installed (slurm-wlm $(pkg_version))"
    exit 0
fi

if [[ $(id -u) != 0 ]]; then
    echo "slurm install: must run as root to apt-get install ${need[*]}" >&2
    exit 1
fi

export DEBIAN_FRONTEND=noninteractive
start=$(date +%s)
log=$(mktemp /tmp/slurm-install.XXXXXX.log)

# Package maintainer scripts must not try to start services (no systemd, no init here).
policy_created=0
if [[ ! -e /usr/sbin/policy-rc.d ]]; then
    printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
    chmod +x /usr/sbin/policy-rc.d
    policy_created=1
fi
cleanup() {
    if [[ $policy_created == 1 ]]; then rm -f /usr/sbin/policy-rc.d; fi
}
trap cleanup EXIT

if ! apt-get update -qq >"$log" 2>&1; then
    echo "slurm install: apt-get update failed:" >&2
    cat "$log" >&2
    exit 1
fi
if ! apt-get install -y -qq --no-install-recommends "${need[@]}" >>"$log" 2>&1; then
    echo "slurm install: apt-get install ${need[*]} failed:" >&2
    cat "$log" >&2
    exit 1
fi
rm -f "$log"

for b in "${bins[@]}"; do
    if ! command -v "$b" >/dev/null 2>&1 && [[ ! -x "/usr/sbin/$b" ]]; then
        echo "slurm install: $b missing after installing ${need[*]}" >&2
        exit 1
    fi
done
echo "slurm install: installed ${need[*]} (slurm-wlm $(pkg_version)) in $(($(date +%s) - start)) s"
