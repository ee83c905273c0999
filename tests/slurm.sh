#!/usr/bin/env bash
# A real single-node Slurm runs a 16-point sweep as a job array (`sweep --slurm DIR --submit`),
# `sweep collect` merges it, and the table equals the local sweep (`sweep --jobs 2`) in every
# simulated column. Then one task of a second array is killed while it runs: collect reports its
# point missing and prints the line that reruns it; that line completes the sweep.
#
# Installs Debian's slurm-wlm and munge where they are missing (root, apt-get); where they cannot
# be installed it says why and skips. Starts munged (if no munge is running), slurmctld and
# slurmd with a configuration of its own in a scratch folder, and stops every daemon it started,
# by its pid, however it exits. Prints the tasks per minute and the overhead per task measured.
set -euo pipefail
cd "$(dirname "$0")/.."

skip() { echo "SKIP tests/slurm.sh: $*"; exit 0; }
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  [ "$(id -u)" = 0 ] || skip "slurm-wlm and munge are not installed, and installing them needs root"
  command -v apt-get >/dev/null || skip "slurm-wlm and munge are not installed, and there is no apt-get to install them"
  echo "== installing slurm-wlm and munge (apt-get)"
  if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge; } >/tmp/ddarm-slurm-apt.log 2>&1; then
    tail -5 /tmp/ddarm-slurm-apt.log
    skip "apt-get could not install slurm-wlm and munge (log above; /tmp/ddarm-slurm-apt.log)"
  fi
fi
[ "$(id -u)" = 0 ] || skip "starting slurmd with SlurmdUser=root needs root"

cargo build -q
bin="$(cargo metadata -q --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')/debug/ddarm"

s=$(mktemp -d /tmp/ddarm-slurm.XXXXXX)
started_munge=""
stop() {
  for f in "$s/slurmd.pid" "$s/slurmctld.pid" $started_munge; do
    [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
  done
  for f in "$s/slurmd.pid" "$s/slurmctld.pid" $started_munge; do
    for _ in $(seq 50); do [ -f "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null || break; sleep 0.1; done
  done
}
trap stop EXIT

echo "== munge"
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  mkdir -p /run/munge && chown munge:munge /run/munge
  chown munge:munge /etc/munge/munge.key && chmod 0400 /etc/munge/munge.key
  runuser -u munge -- /usr/sbin/munged
  started_munge=/run/munge/munged.pid
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
fi
munge -n | unmunge | grep -q "STATUS: *Success" || { echo "munge does not work" >&2; exit 1; }

echo "== slurmctld and slurmd (config in $s)"
host=$(hostname -s)
free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
mem_mb=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
mkdir -p "$s/state" "$s/spool"
cat >"$s/slurm.conf" <<CONF
ClusterName=ddarmtest
SlurmctldHost=$host
SlurmctldPort=$(free_port)
SlurmdPort=$(free_port)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$s/state
SlurmdSpoolDir=$s/spool
SlurmctldPidFile=$s/slurmctld.pid
SlurmdPidFile=$s/slurmd.pid
SlurmctldLogFile=$s/slurmctld.log
SlurmdLogFile=$s/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem_mb State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$s/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do sinfo -h -o %T 2>/dev/null | grep -qx idle && break; sleep 0.2; done
sinfo -h -o %T | grep -qx idle || { echo "the node did not come up idle:"; sinfo; tail -20 "$s/slurmctld.log" "$s/slurmd.log"; exit 1; } >&2

wait_job() {
  for _ in $(seq 1200); do
    squeue -h -j "$1" 2>/dev/null | grep -q . || return 0
    sleep 0.25
  done
  echo "job $1 did not finish in 300 s" >&2; squeue; exit 1
}
# 16 points: 4 control periods × 4 steps (values with brackets and commas).
grid=(--grid rates.control_period_s=0.0012,0.0024,0.003,0.006 --grid "x0.step=[0.1,0.0],[0.15,0.0],[0.2,0.0],[0.25,0.0]")
sweep=("$bin" sweep --world link2-step --duration 2.0 "${grid[@]}" --quiet)

echo "== the local sweep (--jobs 2)"
"${sweep[@]}" --jobs 2 --out-dir "$s/local" --no-recordings

# Submits the sweep as an array of 16/PPT tasks into DIR, waits, collects, checks the table
# against the local sweep's in every simulated column; prints what the array cost.
array() { # DIR PPT
  local t0 t1 out job
  t0=$(date +%s.%N)
  out=$("${sweep[@]}" --slurm "$1" --submit --points-per-task "$2" --max-concurrent 2 --time 00:05:00 --mem 1G)
  job=$(awk '/^submitted/ {print $3}' <<<"$out")
  [ -n "$job" ] || { echo "$out"; echo "no job id from --submit" >&2; exit 1; }
  echo "submitted  job $job: $(grep -m1 '^slurm' <<<"$out")"
  wait_job "$job"
  t1=$(date +%s.%N)
  "$bin" sweep collect "$1"
  python3 - "$s/local/summary.csv" "$1" "$t0" "$t1" "$2" <<'PY'
import csv, glob, re, sys
local, d, t0, t1, ppt = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
def table(p):
    rows = list(csv.reader(open(p)))
    keep = [i for i, h in enumerate(rows[0]) if h != "wall_s"]
    return [[r[i] for i in keep] for r in rows]
a, b = table(local), table(d + "/summary.csv")
assert len(a) == 17, f"the local table has {len(a) - 1} rows, not 16"
assert a == b, "the collected table differs from the local sweep's:\n" + "\n".join(
    f"{x}\n{y}" for x, y in zip(a, b) if x != y)
print(f"equal      16 rows x {len(a[0])} columns, bit for bit (wall_s aside)")
walls = [float(m.group(1)) for f in glob.glob(d + "/logs/*.out")
         for m in [re.search(r"; ([0-9.]+) s wall", open(f).read())] if m]
n, span = len(walls), t1 - t0
slot = span * 2 / n
print(f"measured   {n} tasks of {ppt} points in {span:.1f} s from submit to done, 2 at a time: "
      f"{n / span * 60:.0f} tasks/min, {16 / span * 60:.0f} points/min; each task {sum(walls) / n:.2f} s "
      f"in ddarm of {slot:.2f} s per slot: {slot - sum(walls) / n:.2f} s overhead per task")
PY
}

echo "== the same sweep as a job array: 16 tasks of 1 point, two at a time"
array "$s/array" 1
echo "== 4 tasks of 4 points"
array "$s/array4" 4

echo "== kill one task while it runs; collect reports it; its resubmit line completes the sweep"
out=$("$bin" sweep --world link2-step --duration 20 "${grid[@]}" --quiet --no-recordings \
      --slurm "$s/killed" --submit --max-concurrent 2 --points-per-task 4)
job=$(awk '/^submitted/ {print $3}' <<<"$out")
for _ in $(seq 400); do
  [ "$(squeue -h -j "${job}_1" -o %T 2>/dev/null)" = RUNNING ] && break; sleep 0.05
done
[ "$(squeue -h -j "${job}_1" -o %T 2>/dev/null)" = RUNNING ] || { echo "task 1 never ran" >&2; exit 1; }
scancel "${job}_1"
wait_job "$job"
set +e; said=$("$bin" sweep collect "$s/killed"); code=$?; set -e
echo "$said"
[ "$code" = 1 ] || { echo "collect exited $code on an incomplete sweep, not 1" >&2; exit 1; }
grep -q "missing    point [4-7] (task 1;" <<<"$said" || { echo "collect lists no point of task 1 missing" >&2; exit 1; }
resubmit=$(sed -n 's/^resubmit   //p' <<<"$said")
[ "${resubmit%% *}" = "sbatch" ] && grep -q -- "--array=1%2 " <<<"$resubmit" || { echo "resubmit line: $resubmit" >&2; exit 1; }
job2=$(${resubmit/#sbatch /sbatch --parsable } | cut -d';' -f1)
wait_job "$job2"
said=$("$bin" sweep collect "$s/killed")
grep -q "16 of 16 points finished, 0 failed, 0 missing" <<<"$said" || { echo "$said"; echo "the rerun did not complete the sweep" >&2; exit 1; }
echo "after the rerun: $(head -1 <<<"$said")"
echo "slurm: ok"
