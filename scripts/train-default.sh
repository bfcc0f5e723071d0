#!/usr/bin/env bash
# Reproduces the shipped PreWorld-small (models/preworld-small/) from nothing:
#   gen (train suite -> training tree, default suite -> held-out tree)
#   -> pretrain (2D labels, small's one epoch)
#   -> finetune (3D labels: the first epoch of small's schedule, FINETUNE_EPOCHS;
#      its occupancy decision margin calibrated into epoch1.ckpt)
#   -> trajectory (the trajectory branch alone retrained from epoch1 over the
#      constant-velocity prior, model/configs/small-cvprior.yaml)
#   -> calibrate (the occupancy decision margin occ_head.free_logit_margin:
#      the one of MARGINS with the best closed-loop driving score on the
#      validation suite, scenarios/suites/val.yaml, written into
#      preworld-small.ckpt)
#   -> eval (open loop against Copy&Paste and the output grid's ceiling,
#      closed loop on the default suite).
# Each stage resumes where a previous run of this script stopped (checkpoints
# after every epoch and every 10 minutes; `occloop train --resume`), so it may
# span sessions.
#
#   scripts/train-default.sh [--stage gen|pretrain|finetune|trajectory|calibrate|eval|all]
#
# Environment: BUILD_DIR (build), DATA (data), OUT (models/preworld-small),
# RUNS (runs), JOBS (2), CONFIG (model/configs/small.yaml), TRAJ_CONFIG
# (model/configs/small-cvprior.yaml), PRETRAIN_EPOCHS (the config's when
# unset), FINETUNE_EPOCHS (1), TIME_LIMIT (seconds per training stage: stop
# with a checkpoint, run again to continue), MARGINS ("0 1 2 3 4 5 6 7 8",
# logits).
set -euo pipefail
cd "$(dirname "$0")/.."
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}
B=${BUILD_DIR:-build}/apps/occloop
DATA=${DATA:-data}
OUT=${OUT:-models/preworld-small}
RUNS=${RUNS:-runs}
JOBS=${JOBS:-2}
CONFIG=${CONFIG:-model/configs/small.yaml}
TRAJ_CONFIG=${TRAJ_CONFIG:-model/configs/small-cvprior.yaml}
STAGE=all
if [ "${1:-}" = "--stage" ]; then STAGE=${2:?--stage needs a value}; fi
case "$STAGE" in gen|pretrain|finetune|trajectory|calibrate|eval|all) ;; *) echo "train-default: unknown stage '$STAGE'" >&2; exit 2 ;; esac
[ -x "$B" ] || { echo "train-default: $B not built (make build)" >&2; exit 2; }
mkdir -p "$OUT" "$RUNS"
. scripts/config-sizes.sh
RES=$(config_resolution "$CONFIG")
run() { echo "+ $*" >&2; /usr/bin/time -f "  wall %e s, max RSS %M KiB" "$@"; }

if [ "$STAGE" = gen ] || [ "$STAGE" = all ]; then
  [ -f "$DATA/train/v1.0-train/sample.json" ] || run "$B" gen scenarios/suites/train.yaml --out "$DATA/train" --resolution "$RES" -j "$JOBS"
  [ -f "$DATA/default/v1.0-default/sample.json" ] || run "$B" gen scenarios/suites/default.yaml --out "$DATA/default" --resolution "$RES" -j "$JOBS"
fi
LOG="$RUNS/train-default.log"
# A stage that a time limit stopped (its checkpoint written within an epoch) ends the script: run it again to continue.
stopped() {  # stopped WHAT CKPT
  if "$B" checkpoint "$2" | grep -q "written within epoch"; then
    echo "train-default: $1 stopped by TIME_LIMIT; run again to continue" >&2; exit 0
  fi
}
if [ "$STAGE" = pretrain ] || [ "$STAGE" = all ]; then
  run "$B" train --config "$CONFIG" --stage pretrain --data "$DATA/train" --out "$OUT/pretrain.ckpt" --resume \
    ${PRETRAIN_EPOCHS:+--epochs "$PRETRAIN_EPOCHS"} ${TIME_LIMIT:+--time-limit "$TIME_LIMIT"} | tee "$LOG"
  stopped pre-training "$OUT/pretrain.ckpt"
fi
# calibrate SRC DST: the margin of MARGINS with the best val driving score, written into DST.
calibrate() {
  local src=$1 dst=$2 best="" best_score=-1 m dir score
  for m in ${MARGINS:-0 1 2 3 4 5 6 7 8}; do
    dir="$RUNS/calibrate-$(basename "$dst" .ckpt)-margin-$m"
    [ -f "$dir/summary.json" ] || run "$B" run scenarios/suites/val.yaml \
      --model "preworld:$src,free_logit_margin=$m" -j "$JOBS" --out "$dir" >/dev/null || true
    score=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["metrics"]["driving_score"]["mean"])' "$dir/summary.json")
    echo "calibrate $(basename "$dst"): free_logit_margin $m: val driving score $score" >&2
    if python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) > float(sys.argv[2]) else 1)' "$score" "$best_score"; then
      best=$m; best_score=$score
    fi
  done
  run "$B" checkpoint "$src" --set "occ_head.free_logit_margin=$best" --out "$dst"
  echo "calibrate: $dst has free_logit_margin $best (val driving score $best_score)" >&2
}
if [ "$STAGE" = finetune ] || [ "$STAGE" = all ]; then
  # The run's own checkpoint is finetune-epoch1.ckpt (resumable, mid-epoch
  # too); epoch1.ckpt is its inference copy with a calibrated margin. (The
  # committed finetune.ckpt is small's whole 4-epoch schedule, not shipped:
  # MODEL_CARD.md.)
  run "$B" train --config "$CONFIG" --stage finetune --init "$OUT/pretrain.ckpt" --data "$DATA/train" \
    --out "$OUT/finetune-epoch1.ckpt" --resume --epochs "${FINETUNE_EPOCHS:-1}" \
    ${TIME_LIMIT:+--time-limit "$TIME_LIMIT"} | tee "$LOG"
  stopped fine-tuning "$OUT/finetune-epoch1.ckpt"
  calibrate "$OUT/finetune-epoch1.ckpt" "$OUT/epoch1.ckpt"
fi
if [ "$STAGE" = trajectory ] || [ "$STAGE" = all ]; then
  run "$B" train --config "$TRAJ_CONFIG" --stage finetune --init "$OUT/epoch1.ckpt" --data "$DATA/train" \
    --out "$OUT/cvprior-finetune.ckpt" --resume ${TIME_LIMIT:+--time-limit "$TIME_LIMIT"} | tee "$LOG"
  stopped "trajectory training" "$OUT/cvprior-finetune.ckpt"
fi
if [ "$STAGE" = calibrate ] || [ "$STAGE" = all ]; then
  calibrate "$OUT/cvprior-finetune.ckpt" "$OUT/preworld-small.ckpt"
fi
if [ "$STAGE" = eval ] || [ "$STAGE" = all ]; then
  GRID=$(config_output_grid "$CONFIG")
  M="preworld:$OUT/preworld-small.ckpt"
  run "$B" openloop --dataroot "$DATA/default" --version v1.0-default --split all --model "oracle:$GRID" \
    --out "$RUNS/openloop-ceiling" -j "$JOBS"
  run "$B" openloop --dataroot "$DATA/default" --version v1.0-default --split all --model "$M" --copy-paste --constant-velocity \
    --out "$RUNS/openloop-small" -j "$JOBS"
  run "$B" run scenarios/suites/default.yaml --model "$M" -j "$JOBS" --out "$RUNS/closedloop-small"
  run "$B" run scenarios/suites/default.yaml --model "$M" --no-gate -j "$JOBS" --out "$RUNS/closedloop-small-nogate"
  run "$B" run scenarios/suites/default.yaml --planner idm+gate -j "$JOBS" --out "$RUNS/closedloop-idm-gate"
  run "$B" run scenarios/suites/default.yaml --planner expert -j "$JOBS" --out "$RUNS/closedloop-expert"
fi
