#!/usr/bin/env bash
# Stands in for occloop (scripts/slurm-array.sh's $OCCLOOP) in
# slurm_array_test.sh. In array task $PAUSE_TASK's first attempt it runs the
# real binary ($OCCLOOP_REAL), and as soon as the shard has its first
# result.json it stops it (SIGSTOP to its process group, workers included)
# and writes the process id to $PAUSE_MARKER: the task is then mid-way, and
# the test requeues it with `scontrol requeue`. Everywhere else, and in the
# requeued attempt ($SLURM_RESTART_COUNT > 0), it is the real binary.
set -euo pipefail

if [[ "${SLURM_ARRAY_TASK_ID:-}" != "${PAUSE_TASK:?}" || "${SLURM_RESTART_COUNT:-0}" != 0 ]]; then
  exec "${OCCLOOP_REAL:?}" "$@"
fi

out=""
prev=""
for arg in "$@"; do
  [[ "$prev" == --out ]] && out=$arg
  prev=$arg
done
: "${out:?no --out among the arguments}"

set -m  # the background job gets a process group of its own (pgid = pid)
"$OCCLOOP_REAL" "$@" &
pid=$!
while kill -0 "$pid" 2>/dev/null; do
  if compgen -G "$out/scenarios/*/result.json" >/dev/null; then
    kill -STOP -- "-$pid"
    echo "$pid" >"${PAUSE_MARKER:?}.tmp"
    mv "${PAUSE_MARKER}.tmp" "$PAUSE_MARKER"
    while :; do sleep 1; done  # until the requeue kills the task
  fi
  sleep 0.01
done
echo "pause_first_attempt: occloop finished before its first result could be seen" >&2
exit 3
