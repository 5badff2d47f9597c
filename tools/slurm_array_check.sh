#!/usr/bin/env bash
# A real Slurm job array, end to end, on this machine: installs Debian's slurm-wlm and munge
# when missing, starts munged, slurmctld and slurmd for one node with a generated slurm.conf
# (keys, state, spool, sockets and logs under a temporary folder), submits
# deploy/slurm/sortie-batch.sbatch as a 4-task array with `sbatch --wait`, merges the shard
# folders with `sortie report`, checks the merged results equal an unsharded run's (every
# run, every metric but wall times), and stops the daemons it started, whatever happens.
#
#   tools/slurm_array_check.sh [EXPERIMENT.ron]     (default: scenarios/experiments/engine_smoke.ron)
#
# Needs root (the daemons run as root, as in a container) and a release build of sortie.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
EXPERIMENT=${1:-scenarios/experiments/engine_smoke.ron}
SORTIE="$REPO/target/release/sortie"
TASKS=4

[ -x "$SORTIE" ] || { echo "slurm check: build first (cargo build --release)" >&2; exit 2; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

TMP=$(mktemp -d /tmp/sortie-slurm.XXXXXX)
PIDS=()
cleanup() {
    for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
    for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
    rm -rf "$TMP"
}
trap cleanup EXIT
fail() {
    echo "slurm check: $*" >&2
    for log in "$TMP"/*.log "$TMP"/*.out; do echo "--- $log" >&2; tail -20 "$log" >&2; done
    exit 1
}

# munge: a fresh key and a private socket.
mkdir -p "$TMP/munge" "$TMP/state" "$TMP/spool"
chmod 700 "$TMP/munge"
dd if=/dev/urandom of="$TMP/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$TMP/munge/munge.key"
munged --force --key-file="$TMP/munge/munge.key" --socket="$TMP/munge/munge.socket" \
    --pid-file="$TMP/munge/munged.pid" --log-file="$TMP/munged.log" --seed-file="$TMP/munge/seed" \
    --foreground > "$TMP/munged.out" 2>&1 &
PIDS+=($!)

# Free ports for the controller and the node daemon.
read -r CTLD_PORT SLURMD_PORT < <(python3 -c '
import socket
ports = []
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0)); ports.append(s.getsockname()[1])
print(*ports)')
NODE=$(hostname -s)
CPUS=$(nproc)
MEM_MB=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
export SLURM_CONF="$TMP/slurm.conf"
cat > "$SLURM_CONF" <<EOF
ClusterName=sortie-ci
SlurmctldHost=$NODE
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$TMP/munge/munge.socket
StateSaveLocation=$TMP/state
SlurmdSpoolDir=$TMP/spool
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/slurmctld.log
SlurmdLogFile=$TMP/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
MpiDefault=none
ReturnToService=2
NodeName=$NODE CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=ci Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

slurmctld -D -f "$SLURM_CONF" > "$TMP/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -f "$SLURM_CONF" -N "$NODE" > "$TMP/slurmd.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 60); do
    state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1 || true)
    [ "$state" = "idle" ] && break
    sleep 1
done
[ "$state" = "idle" ] || fail "the node did not come up (state: '${state:-none}')"

# The array: 4 tasks of 1 CPU (the script asks for 4; the command line overrides it here).
echo "slurm check: submitting $EXPERIMENT as a $TASKS-task array on $NODE ($CPUS CPUs)"
SORTIE="$SORTIE" sbatch --wait --array=0-$((TASKS - 1)) --cpus-per-task=1 --mem=1G --chdir="$REPO" \
    --output="$TMP/task-%a.log" deploy/slurm/sortie-batch.sbatch "$EXPERIMENT" "$TMP/sharded" \
    || fail "the array failed"
for k in $(seq 0 $((TASKS - 1))); do
    [ -s "$TMP/sharded/shard-$k/results.jsonl" ] || fail "task $k wrote no results (Slurm's ids must be 0-based)"
done

"$SORTIE" report "$TMP"/sharded/shard-* > "$TMP/merged.md" || fail "sortie report could not merge the shards"
"$SORTIE" batch "$EXPERIMENT" --out "$TMP/unsharded" --jobs "$CPUS" > /dev/null
python3 - "$TMP" "$TASKS" <<'EOF' || fail "sharded and unsharded results differ"
import json, pathlib, sys
tmp, tasks = pathlib.Path(sys.argv[1]), int(sys.argv[2])
def runs(files):
    out = {}
    for f in files:
        for line in f.read_text().splitlines():
            r = json.loads(line)
            key = (r["scenario"], r["variant"], r["seed"])
            assert key not in out, f"run {key} appears twice"
            metrics = {k: v for k, v in r["metrics"].items() if "wall" not in k}
            out[key] = (r["status"], metrics)
    return out
sharded = runs(sorted(tmp.glob("sharded/shard-*/results.jsonl")))
whole = runs([tmp / "unsharded/results.jsonl"])
assert sharded.keys() == whole.keys(), f"{len(sharded)} sharded runs vs {len(whole)} unsharded"
diff = [k for k in whole if sharded[k] != whole[k]]
assert not diff, f"{len(diff)} runs differ, e.g. {diff[0]}"
print(f"slurm check: {len(whole)} runs from {tasks} array tasks equal the unsharded batch")
EOF
head -1 "$TMP/merged.md"
