#!/usr/bin/env bash
# Runs a suite as a Slurm array job: one shard per array task, then merges.
#
#   jid=$(sbatch --parsable --array=0-7 scripts/slurm-array.sh scenarios/suites/default.yaml expert runs/default)
#   sbatch --dependency=afterany:$jid --wrap \
#     "build/apps/occloop merge runs/default/shard-* --out runs/default/merged"
#
# Each task runs `occloop run SUITE --shard $INDEX/$COUNT -j $SLURM_CPUS_PER_TASK
# --resume` (INDEX its place in the array, COUNT the array's size), so a
# requeued task continues where it stopped: its log (appended to, not
# truncated) ends with "N runs executed, M resumed". The shard folders must be
# on a shared file system; the network and expert-log cache (OUT/.cache) is
# shared by all tasks (writes are atomic). Options given to sbatch override
# the #SBATCH lines below (e.g. --cpus-per-task=1 --mem-per-cpu=1G on small
# nodes). Tested against a real single-node Slurm by
# tests/slurm/slurm_array_test.sh (ctest -L slurm).
#SBATCH --job-name=occloop
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=2G
#SBATCH --time=02:00:00
#SBATCH --output=occloop-%A_%a.log
#SBATCH --open-mode=append
set -euo pipefail

SUITE=${1:?usage: slurm-array.sh SUITE PLANNER OUT}
PLANNER=${2:-expert}
OUT=${3:-runs/$(basename "$SUITE" .yaml)}
OCCLOOP=${OCCLOOP:-build/apps/occloop}
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}

# Shard i of N is the i-th task of a contiguous array (--array=0-7, 1-8 or
# 0-7%2; not 0-7:2 or 0,3,5, which would leave shards unrun).
TASK=${SLURM_ARRAY_TASK_ID:?not running inside a Slurm array task}
MIN=${SLURM_ARRAY_TASK_MIN:?}
COUNT=$(( ${SLURM_ARRAY_TASK_MAX:?} - MIN + 1 ))
if [ "${SLURM_ARRAY_TASK_COUNT:-$COUNT}" != "$COUNT" ]; then
  echo "slurm-array.sh: the array must be contiguous (tasks $MIN-$SLURM_ARRAY_TASK_MAX, $SLURM_ARRAY_TASK_COUNT of them)" >&2
  exit 2
fi
INDEX=$(( TASK - MIN ))
JOBS=${SLURM_CPUS_PER_TASK:-1}

mkdir -p "$OUT"
# A shard with failed runs exits 1; the results are written either way.
"$OCCLOOP" run "$SUITE" --planner "$PLANNER" -j "$JOBS" --shard "$INDEX/$COUNT" \
  --out "$OUT/shard-$INDEX" --cache "$OUT/.cache" --resume || status=$?

exit "${status:-0}"
