#!/usr/bin/env bash
# Runs a suite as a Slurm array job: one shard per array task, then merges.
#
#   jid=$(sbatch --parsable --array=0-7 scripts/slurm-array.sh scenarios/suites/default.yaml expert runs/default)
#   sbatch --dependency=afterany:$jid --wrap \
#     "build/apps/occloop merge runs/default/shard-* --out runs/default/merged"
#
# Each task runs `occloop run SUITE --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT
# -j $SLURM_CPUS_PER_TASK --resume`, so a requeued task continues where it
# stopped. The shard folders must be on a shared file system; the network and
# expert-log cache (OUT/.cache) is shared by all tasks (writes are atomic).
#SBATCH --job-name=occloop
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=2G
#SBATCH --time=02:00:00
#SBATCH --output=occloop-%A_%a.log
set -euo pipefail

SUITE=${1:?usage: slurm-array.sh SUITE PLANNER OUT}
PLANNER=${2:-expert}
OUT=${3:-runs/$(basename "$SUITE" .yaml)}
OCCLOOP=${OCCLOOP:-build/apps/occloop}
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}

INDEX=${SLURM_ARRAY_TASK_ID:?not running inside a Slurm array task}
COUNT=${SLURM_ARRAY_TASK_COUNT:-$(( ${SLURM_ARRAY_TASK_MAX:?} - ${SLURM_ARRAY_TASK_MIN:-0} + 1 ))}
JOBS=${SLURM_CPUS_PER_TASK:-1}

mkdir -p "$OUT"
# A shard with failed runs exits 1; the results are written either way.
"$OCCLOOP" run "$SUITE" --planner "$PLANNER" -j "$JOBS" --shard "$INDEX/$COUNT" \
  --out "$OUT/shard-$INDEX" --cache "$OUT/.cache" --resume || status=$?

exit "${status:-0}"
