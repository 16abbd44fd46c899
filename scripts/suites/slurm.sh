#!/usr/bin/env bash
# A sweep sharded over a Slurm job array on a one-node cluster started here
# (../shared/recipes/slurm-single-node.md): examples/cluster/sweep-array.sbatch
# as a 4-task array, merge.sbatch after it, and the merged files compared byte
# for byte with the unsharded run. Installs Debian's slurmctld, slurmd and munge
# if missing (needs root); runs its own slurmctld and slurmd on private ports with
# their own config, state and pid files under a temporary folder, and stops what
# it started (and only that) on any exit. ROADWEAR_SKIP_SLURM=1 skips it.
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)
if [ "${ROADWEAR_SKIP_SLURM:-0}" = 1 ]; then
    echo "slurm suite skipped (ROADWEAR_SKIP_SLURM=1)"
    exit 0
fi
if [ "$(id -u)" != 0 ]; then
    echo "slurm suite: needs root (to install and run slurmctld/slurmd); ROADWEAR_SKIP_SLURM=1 skips it" >&2
    exit 1
fi

work=$(mktemp -d /tmp/roadwear-slurm.XXXXXX)
started_munge=""
cleanup() {
    local rc=$?
    for pidfile in "$work/slurmd.pid" "$work/slurmctld.pid"; do
        if [ -s "$pidfile" ]; then
            pid=$(cat "$pidfile")
            kill "$pid" 2>/dev/null || true
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            kill -9 "$pid" 2>/dev/null || true
        fi
    done
    if [ -n "$started_munge" ] && [ -s /run/munge/munged.pid ]; then
        kill "$(cat /run/munge/munged.pid)" 2>/dev/null || true
    fi
    if [ "$rc" != 0 ]; then
        echo "slurm suite failed (exit $rc); logs:" >&2
        tail -n 20 "$work"/*.log "$work"/run/*.out 2>/dev/null >&2 || true
    fi
    rm -rf "$work"
    exit "$rc"
}
trap cleanup EXIT INT TERM

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
    || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    echo "installing slurmctld slurmd slurm-client munge (apt-get)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null
fi

# munge: one per machine; reuse a running one, else start it (and stop it after).
if ! pgrep -x munged >/dev/null; then
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge
    su -s /bin/sh munge -c /usr/sbin/munged
    started_munge=1
fi

target=${CARGO_TARGET_DIR:-$repo/target}
if [ -n "${ROADWEAR_SLURM_STUDY:-}" ]; then
    # A benchmark study: the release binary.
    echo "== building the release binary"
    cargo build --release --locked -p roadwear-cli -q
    export ROADWEAR="$target/release/roadwear"
else
    # The test's small sweep: the binary `cargo test --workspace` built already
    # (a release build would add minutes to CI for no check).
    echo "== the debug binary"
    cargo build --locked -p roadwear-cli -q
    export ROADWEAR="$target/debug/roadwear"
fi

host=$(hostname)
mkdir -p "$work/state" "$work/spool" "$work/run"
export SLURM_CONF="$work/slurm.conf"
cat > "$SLURM_CONF" <<CONF
ClusterName=roadwear-test
SlurmctldHost=$host
SlurmctldPort=${ROADWEAR_SLURMCTLD_PORT:-6917}
SlurmdPort=${ROADWEAR_SLURMD_PORT:-6918}
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
/usr/sbin/slurmctld -f "$SLURM_CONF" -c
/usr/sbin/slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do
    sinfo -h -o %t 2>/dev/null | grep -q idle && break
    sleep 0.2
done
sinfo -h -o "%n %t %c" | grep -q idle || { echo "the node did not come up" >&2; exit 1; }

# The study: examples/study.toml (90 runs of 1 km), or ROADWEAR_SLURM_STUDY (the
# benchmark: examples/cluster/study-10000.toml), by the same path text in every
# run, so the files name it alike.
study_src=${ROADWEAR_SLURM_STUDY:-examples/study.toml}
cp "$study_src" "$work/run/study.toml"
cd "$work/run"
ms() { echo $(( ($(date +%s%N) - $1) / 1000000 )); }
echo "== unsharded ($study_src)"
start=$(date +%s%N)
"$ROADWEAR" sweep study.toml --out whole >/dev/null 2>&1
echo "unsharded on $(nproc) threads: $(ms "$start") ms"
echo "== sbatch --array=0-3 sweep-array.sbatch, then merge.sbatch"
start=$(date +%s%N)
jid=$(sbatch --parsable --wait --array=0-3 "$repo/examples/cluster/sweep-array.sbatch" study.toml out)
last=$(stat -c %.3Y out/shard-*/shard.json | sort -n | tail -1)
echo "4-task array: last shard written $(awk -v a="$start" -v b="$last" 'BEGIN { printf "%d", b * 1000 - a / 1e6 }') ms after the submit;" \
    "sbatch --wait returned after $(ms "$start") ms (it polls)"
start=$(date +%s%N)
sbatch --wait --dependency="afterok:$jid" "$repo/examples/cluster/merge.sbatch" out >/dev/null
echo "merge job: $(ms "$start") ms"
grep -h "^sweep shard" roadwear-sweep-*.out 2>/dev/null || true
grep -h "^merged" roadwear-merge-*.out 2>/dev/null || true
for i in 0 1 2 3; do
    grep -q "\"shard\": \"$((i + 1))/4\"" "out/shard-$i/shard.json" \
        || { echo "out/shard-$i is not shard $((i + 1))/4" >&2; exit 1; }
done
n=0
for f in whole/*; do
    cmp "$f" "out/merged/$(basename "$f")"
    n=$((n + 1))
done
[ "$(ls out/merged | wc -l)" = "$n" ] || { echo "merged has other files than the unsharded run" >&2; exit 1; }
echo "slurm suite: 4 shards on Slurm merged into the unsharded run's $n files, byte for byte"
