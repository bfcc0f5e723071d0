#!/usr/bin/env bash
# scripts/slurm-array.sh against a real Slurm (ctest slurm_array_test, labels
# slurm, slow). Starts a private single-node Slurm (munged, slurmctld and
# slurmd on 127.0.0.1 with tests/slurm/slurm.conf.in, state, key, socket and
# logs in a temporary directory, two free ports), then:
#   1. submits slurm-array.sh as a 4-task array over the default suite with
#      the expert, and the merge as a job depending on it (afterany), as
#      slurm-array.sh's header says;
#   2. stops task 1's first attempt after its first result
#      (tests/slurm/pause_first_attempt.sh stands in for occloop) and
#      requeues it with `scontrol requeue` while it is running;
#   3. checks every job completed, task 1 was restarted once and its log
#      says it resumed the runs it had finished ("N runs executed, M resumed"),
#      and the merged summary.json is byte-identical (cmp) to an unsharded
#      `occloop run` of the same suite and planner.
# Exits 77 (ctest: skipped), with one line saying why, where the daemons
# cannot run: not root, Slurm or MUNGE missing, a daemon that does not start.
#
#   tests/slurm/slurm_array_test.sh OCCLOOP_BIN SOURCE_DIR [WORK_DIR]
#
# WORK_DIR (default: a new folder under $TMPDIR) keeps the outputs and the
# daemons' logs after the test; the daemons are stopped on every exit.
set -euo pipefail

OCCLOOP=${1:?usage: slurm_array_test.sh OCCLOOP_BIN SOURCE_DIR [WORK_DIR]}
SRC=${2:?usage: slurm_array_test.sh OCCLOOP_BIN SOURCE_DIR [WORK_DIR]}
OCCLOOP=$(realpath "$OCCLOOP")
SRC=$(realpath "$SRC")
SUITE=$SRC/scenarios/suites/default.yaml
PLANNER=expert
TASKS=4
PAUSED_TASK=1
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}

skip() {
  echo "SKIPPED: slurm_array_test: $*"
  exit 77
}

[[ "$(id -u)" == 0 ]] || skip "needs root to run slurmd and munged (this is uid $(id -u))"
for tool in munged munge unmunge slurmctld slurmd sbatch scontrol squeue sinfo python3; do
  command -v "$tool" >/dev/null 2>&1 ||
    skip "$tool not found (apt-get install slurm-wlm munge; scripts/install-deps.sh)"
done
[[ -x "$OCCLOOP" ]] || { echo "FAIL: $OCCLOOP is not an executable"; exit 1; }

if [[ $# -ge 3 ]]; then
  W=$3
  rm -rf "$W"
  mkdir -p "$W"
else
  W=$(mktemp -d "${TMPDIR:-/tmp}/occloop-slurm-test.XXXXXX")
fi
W=$(realpath "$W")
chmod 700 "$W"
mkdir -p "$W"/{log,jobs}
PIDS=()
D=""
cleanup() {
  local pid i
  # Jobs first, while slurmctld and slurmd still run.
  if [[ -n "${CTLD:-}" ]] && kill -0 "$CTLD" 2>/dev/null; then
    timeout 10 scancel --quiet --user=root 2>/dev/null || true
    for _ in $(seq 20); do
      [[ -z "$(timeout 5 squeue -h -o %i 2>/dev/null)" ]] && break
      sleep 0.5
    done
  fi
  # Then the daemons, slurmd first, munged last.
  for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do
    pid=${PIDS[i]}
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
    { wait "$pid"; } 2>/dev/null || true
  done
  # What the daemons started and did not end (slurmstepd, job tasks): only
  # processes whose environment names this test's slurm.conf.
  local env CONF=${SLURM_CONF:-$W/slurm.conf}
  unset SLURM_CONF
  for env in /proc/[0-9]*/environ; do
    pid=${env#/proc/}
    pid=${pid%/environ}
    [[ "$pid" != "$$" ]] || continue
    if grep -qzxF "SLURM_CONF=$CONF" "$env" 2>/dev/null; then
      kill -9 "$pid" 2>/dev/null || true
    fi
  done
  if [[ -n "$D" ]]; then rm -rf "$D"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# The daemons' key, sockets, state and spool: a short path of their own (a
# Unix socket's path has at most 107 bytes), removed on exit.
D=$(mktemp -d /tmp/occloop-slurm.XXXXXX)
mkdir -p "$D"/{munge,state,spool}
chmod 700 "$D/munge"

fail() {
  echo "FAIL: $*"
  local f
  for f in "$W"/log/*.log "$W"/jobs/*.log; do
    [[ -f "$f" ]] || continue
    echo "---- $f (last 25 lines)"
    tail -n 25 "$f"
  done
  exit 1
}

# Daemon logs, for the skip and fail lines.
daemon_tail() { tail -n 2 "$1" 2>/dev/null | tr '\n' ' '; }

# ---- MUNGE: a private key and socket --------------------------------------
dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$D/munge/munge.key"
SOCK=$D/munge/munge.socket
munged --foreground --force --socket="$SOCK" --key-file="$D/munge/munge.key" \
  --pid-file="$D/munge/munged.pid" --log-file="$W/log/munged.log" \
  --seed-file="$D/munge/munged.seed" >>"$W/log/munged.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [[ -S "$SOCK" ]] && break; sleep 0.1; done
munge -S "$SOCK" -n 2>/dev/null | unmunge -S "$SOCK" >/dev/null 2>&1 ||
  skip "munged did not start: $(daemon_tail "$W/log/munged.log")"

# ---- slurm.conf: this host, two free ports ---------------------------------
read -r CTLD_PORT SLURMD_PORT < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
HOST=$(hostname -s)
NODE=$(slurmd -C | head -n 1)
[[ "$NODE" == NodeName=* ]] || skip "slurmd -C printed no node line: $NODE"
export SLURM_CONF=$W/slurm.conf
sed -e "s|@DIR@|$D|g" -e "s|@LOG@|$W/log|g" -e "s|@HOST@|$HOST|g" -e "s|@CTLD_PORT@|$CTLD_PORT|g" \
  -e "s|@SLURMD_PORT@|$SLURMD_PORT|g" -e "s|@NODE@|$NODE|g" \
  "$SRC/tests/slurm/slurm.conf.in" >"$SLURM_CONF"
# Slurm's client commands must not find another cluster's settings.
unset SLURM_JOB_ID SLURM_ARRAY_JOB_ID SLURM_ARRAY_TASK_ID

slurmctld -D -i -f "$SLURM_CONF" >>"$W/log/slurmctld.out" 2>&1 &
CTLD=$!
PIDS+=($CTLD)
slurmd -D -f "$SLURM_CONF" >>"$W/log/slurmd.out" 2>&1 &
SLURMD=$!
PIDS+=($SLURMD)
state=""
deadline=$((SECONDS + 40))
while ((SECONDS < deadline)); do
  kill -0 "$CTLD" 2>/dev/null || skip "slurmctld exited at start: $(daemon_tail "$W/log/slurmctld.log")"
  kill -0 "$SLURMD" 2>/dev/null || skip "slurmd exited at start: $(daemon_tail "$W/log/slurmd.log")"
  state=$(timeout 5 sinfo -h -o %T 2>/dev/null | head -n 1 || true)
  [[ "$state" == idle ]] && break
  sleep 0.2
done
[[ "$state" == idle ]] ||
  skip "slurmctld/slurmd did not bring the node up in 40 s (state '${state:-none}'): $(daemon_tail "$W/log/slurmctld.log") $(daemon_tail "$W/log/slurmd.log")"
echo "slurm up: node $HOST on ports $CTLD_PORT/$SLURMD_PORT, $W"

# ---- the unsharded reference -----------------------------------------------
"$OCCLOOP" run "$SUITE" --planner "$PLANNER" -j 2 --out "$W/unsharded" \
  --cache "$W/unsharded.cache" >"$W/unsharded.log" 2>&1 || fail "unsharded run failed (see $W/unsharded.log)"

# ---- the array and the dependent merge -------------------------------------
OUT=$W/runs/default
export PAUSE_TASK=$PAUSED_TASK PAUSE_MARKER=$W/paused OCCLOOP_REAL=$OCCLOOP
export OCCLOOP=$SRC/tests/slurm/pause_first_attempt.sh
# --cpus-per-task and --mem-per-cpu override the script's #SBATCH lines
# (4 CPUs, 2G each) so the tasks fit a 2-core test node.
JID=$(timeout 30 sbatch --parsable --array=0-$((TASKS - 1)) --cpus-per-task=1 --mem-per-cpu=100M \
  --chdir="$W/jobs" --output="$W/jobs/occloop-%A_%a.log" \
  "$SRC/scripts/slurm-array.sh" "$SUITE" "$PLANNER" "$OUT") || fail "sbatch of the array failed"
MJID=$(timeout 30 sbatch --parsable --dependency="afterany:$JID" --cpus-per-task=1 --mem-per-cpu=100M \
  --chdir="$W/jobs" --output="$W/jobs/merge-%j.log" \
  --wrap "$OCCLOOP_REAL merge $OUT/shard-* --out $OUT/merged") || fail "sbatch of the merge failed"
echo "submitted array $JID (tasks 0-$((TASKS - 1))), merge $MJID after it"

# ---- requeue task 1 mid-way -------------------------------------------------
for _ in $(seq 1200); do [[ -f "$PAUSE_MARKER" ]] && break; sleep 0.1; done
[[ -f "$PAUSE_MARKER" ]] || fail "array task $PAUSED_TASK never reached its first result"
SHARD=$OUT/shard-$PAUSED_TASK
done_before=$( (compgen -G "$SHARD/scenarios/*/result.json" || true) | wc -l)
echo "task $PAUSED_TASK stopped after $done_before result(s); scontrol requeue ${JID}_$PAUSED_TASK"
timeout 30 scontrol requeue "${JID}_$PAUSED_TASK" || fail "scontrol requeue ${JID}_$PAUSED_TASK failed"

# ---- wait for everything ----------------------------------------------------
job_field() { timeout 20 scontrol -o show job "$1" 2>/dev/null | tr ' ' '\n' | sed -n "s/^$2=//p" | head -n 1; }
ALL_JOBS=("$MJID")
for t in $(seq 0 $((TASKS - 1))); do ALL_JOBS+=("${JID}_$t"); done
finished() {
  local j st
  for j in "${ALL_JOBS[@]}"; do
    st=$(job_field "$j" JobState)
    case "$st" in
      COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE | PREEMPTED) ;;
      *) return 1 ;;
    esac
  done
}
deadline=$((SECONDS + 240))
until finished; do
  ((SECONDS < deadline)) || fail "jobs not finished after 240 s: $(timeout 20 squeue -h -j "$JID,$MJID" -o '%i %T %r' | tr '\n' ';')"
  sleep 1
done

for t in $(seq 0 $((TASKS - 1))); do
  st=$(job_field "${JID}_$t" JobState)
  ec=$(job_field "${JID}_$t" ExitCode)
  [[ "$st" == COMPLETED && "$ec" == 0:0 ]] || fail "array task $t ended $st, exit code $ec"
done
st=$(job_field "$MJID" JobState)
ec=$(job_field "$MJID" ExitCode)
[[ "$st" == COMPLETED && "$ec" == 0:0 ]] || fail "merge job ended $st, exit code $ec"
restarts=$(job_field "${JID}_$PAUSED_TASK" Restarts)
[[ "$restarts" == 1 ]] || fail "task $PAUSED_TASK restarted ${restarts:-?} times, not once"

# ---- the requeued task resumed ----------------------------------------------
LOG=$W/jobs/occloop-${JID}_$PAUSED_TASK.log
[[ -f "$LOG" ]] || fail "no log of task $PAUSED_TASK"
# Both attempts in one log (slurm-array.sh's --open-mode=append).
grep -q "DUE TO JOB REQUEUE" "$LOG" || fail "task $PAUSED_TASK's log does not show the requeue"
line=$(grep -E '^[0-9]+ runs executed' "$LOG" | tail -n 1 || true)
[[ "$line" =~ ^([0-9]+)\ runs\ executed,\ ([0-9]+)\ resumed ]] ||
  fail "task $PAUSED_TASK's log does not say it resumed: '${line:-no summary line}'"
executed=${BASH_REMATCH[1]}
resumed=${BASH_REMATCH[2]}
((resumed == done_before && executed > 0)) ||
  fail "task $PAUSED_TASK resumed $resumed and executed $executed runs; $done_before were done before the requeue"
echo "task $PAUSED_TASK after the requeue: $line"

# ---- merged == unsharded -----------------------------------------------------
[[ -f "$OUT/merged/summary.json" ]] || fail "the merge wrote no $OUT/merged/summary.json"
cmp "$W/unsharded/summary.json" "$OUT/merged/summary.json" ||
  fail "merged summary.json differs from the unsharded run's"
runs=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["runs_ok"])' "$OUT/merged/summary.json")
echo "PASS: $TASKS-task array (task $PAUSED_TASK requeued mid-way) merged to $runs runs, summary.json byte-identical to the unsharded run"
