#!/usr/bin/env bash
# The paper's findings reproduced in simulation, and what closed loop adds
# (docs/results.md). Runs every experiment from the committed code and writes
# docs/results.json (the numbers) and docs/results.md (tables and plots):
#
#   E1  semi-supervision by data scale (paper Table 5): fine-tuning on 20 %,
#       50 % and 100 % of the training scenes, from the pre-training and from
#       scratch, two seeds at 20 %;
#   E2  attribute projections (Table 4): pre-training on RGB; RGB + depth;
#       RGB + depth + semantics; each fine-tuned on the same 20 %;
#   E3  components (Table 6): Copy&Paste, and small's first fine-tuning epoch
#       (epoch1) without each of ego state, trajectory supervision and
#       pre-training;
#   E4  closed loop on scenarios/suites/default-3seeds.yaml: the shipped
#       PreWorld raw, + gate, + gate on ground-truth occupancy; epoch1 + gate,
#       + kinematic projection and gate; epoch1's trajectory over constant
#       velocity at margin 3 + gate; idm, idm+gate, constant-velocity,
#       constant-velocity+gate, the expert;
#   E5  open loop against closed loop: the rank correlation of open-loop L2
#       and collisions with the closed-loop driving score.
#
#   scripts/reproduce.sh [--check] [--step NAME]... [--list]
#
# Every step writes its own folder under $REPRO (runs/reproduce) and is skipped
# once done, so the script resumes where it stopped; a training step stops
# with a checkpoint after TIME_LIMIT seconds (default: none) and the next run
# continues it (`occloop train --resume`), on another machine from the resume
# point it leaves in models/ablations/partial/NAME.ckpt. What lasts is committed: a finished
# training leaves an inference copy in models/ablations/NAME.ckpt, a finished
# evaluation its extract in docs/results/{open,closed}/NAME.json (what the
# tables are made from: scripts/results.py); both are skipped while they are
# there, on any machine. Steps whose inputs are missing (a training not
# finished yet) are reported as pending; the tables show what is done and
# name what is pending. The exports (data/) are made when a step needs them.
#
# --check recomputes the cheap subset (the closed-loop planners without a
# model, seconds) and compares it with docs/results.json: exit 0 equal, 1 not.
#
# Environment: BUILD_DIR (build), DATA (data), REPRO (runs/reproduce), JOBS (2),
# TIME_LIMIT (seconds per training invocation).
set -euo pipefail
cd "$(dirname "$0")/.."
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}
B=${BUILD_DIR:-build}/apps/occloop
DATA=${DATA:-data}
REPRO=${REPRO:-runs/reproduce}
JOBS=${JOBS:-2}
PY=/usr/bin/python3
SUITE=scenarios/suites/default-3seeds.yaml
SMALL=model/configs/small.yaml
SHIPPED=models/preworld-small/preworld-small.ckpt  # epoch1's trajectory over constant velocity, margin 5 (MODEL_CARD.md)
EPOCH1=models/preworld-small/epoch1.ckpt            # small's first fine-tuning epoch, margin 3: the recipe of E1-E3
PRETRAIN=models/preworld-small/pretrain.ckpt
ABL=models/ablations
STORE=docs/results  # the committed extracts of the finished evaluations
MARGIN=3  # epoch1's occupancy decision margin (MODEL_CARD.md), for every trained variant

CHECK=0; LIST=0; ONLY=()
while [ $# -gt 0 ]; do
  case "$1" in
    --check) CHECK=1 ;;
    --list) LIST=1 ;;
    --step) ONLY+=("${2:?--step needs a name}"); shift ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    *) echo "reproduce: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
[ -x "$B" ] || { echo "reproduce: $B not built (make build)" >&2; exit 2; }
mkdir -p "$REPRO/logs" "$STORE/splits" "$ABL"

PENDING=()
wanted() {  # wanted NAME: whether --step selects it (all steps without --step)
  [ ${#ONLY[@]} -eq 0 ] && return 0
  local s; for s in "${ONLY[@]}"; do [ "$s" = "$1" ] && return 0; done
  return 1
}
# step NAME CMD...: runs CMD once (marker $REPRO/NAME/.done; for an evaluation,
# open/* or closed/*, its committed extract $STORE/NAME.json), its output in $REPRO/logs/NAME.log.
step() {
  local name=$1; shift
  if [ "$LIST" = 1 ]; then echo "$name"; return 0; fi
  wanted "$name" || return 0
  local evaluation=0
  case "$name" in open/*|closed/*) evaluation=1 ;; esac
  [ $evaluation = 1 ] && [ -f "$STORE/$name.json" ] && return 0
  [ $evaluation = 0 ] && [ -f "$REPRO/$name/.done" ] && return 0
  echo "reproduce: $name" >&2
  mkdir -p "$REPRO/$name" "$(dirname "$REPRO/logs/$name.log")"
  local rc=0
  "$@" >> "$REPRO/logs/$name.log" 2>&1 || rc=$?
  if [ $rc -eq 0 ] && [ $evaluation = 1 ]; then
    "$PY" scripts/results.py --extract "$REPRO/$name" "$DATA/default" "$STORE/$name.json" >> "$REPRO/logs/$name.log" 2>&1 || rc=$?
  fi
  if [ $rc -eq 0 ]; then
    touch "$REPRO/$name/.done"
  elif [ $rc -eq 3 ]; then
    PENDING+=("$name (stopped by TIME_LIMIT; run again to continue)")
  else
    echo "reproduce: $name failed (exit $rc); see $REPRO/logs/$name.log" >&2
    PENDING+=("$name (failed)")
  fi
}

# --- data: the exports at the model's resolution, made when a step needs them --
. scripts/config-sizes.sh
RES=$(config_resolution "$SMALL")
export_of() {  # export_of SUITE: makes $DATA/SUITE (scenarios/suites/SUITE.yaml) unless it is there
  [ -f "$DATA/$1/v1.0-$1/sample.json" ] ||
    "$B" gen "scenarios/suites/$1.yaml" --out "$DATA/$1" --resolution "$RES" -j "$JOBS"
}

# --- E4: closed loop, planners without a model (also the --check subset) ------
closed() { "$B" run "$SUITE" -j "$JOBS" --out "$REPRO/$1" --resume "${@:2}"; }
for p in idm idm+gate constant-velocity constant-velocity+gate expert; do
  if [ "$CHECK" = 1 ]; then
    rm -rf "$REPRO/check/$p"; mkdir -p "$REPRO/check"
    "$B" run "$SUITE" -j "$JOBS" --out "$REPRO/check/$p" --planner "$p" > /dev/null 2>&1 ||
      { echo "reproduce --check: the $p run failed" >&2; exit 1; }
  else
    step "closed/$p" closed "closed/$p" --planner "$p"
  fi
done
if [ "$CHECK" = 1 ]; then exec "$PY" scripts/results.py --check "$REPRO/check" docs/results.json; fi

# --- evaluations -------------------------------------------------------------
# Every model: open loop on the held-out export, closed loop behind the gate.
openloop() {
  export_of default
  "$B" openloop --dataroot "$DATA/default" --version v1.0-default --split all --model "$2" --copy-paste \
    --constant-velocity -j "$JOBS" --out "$REPRO/$1" --resume
}
evaluate() {  # evaluate NAME SPEC
  step "open/$1" openloop "open/$1" "preworld:$2"
  step "closed/model-$1" closed "closed/model-$1" --model "preworld:$2"
}
# E4: the shipped model behind the gate, raw, and with the gate on ground-truth occupancy.
evaluate shipped "$SHIPPED"
step closed/model-shipped-nogate closed closed/model-shipped-nogate --model "preworld:$SHIPPED" --no-gate
step closed/model-shipped-oracle-occupancy closed closed/model-shipped-oracle-occupancy --model "preworld:$SHIPPED" \
  --perception oracle-occupancy
# E1, E3, E4: small's first fine-tuning epoch; behind the gate, and re-timed onto the gate's kinematic limits.
evaluate epoch1 "$EPOCH1"
step closed/model-epoch1-projected closed closed/model-epoch1-projected --model "preworld:$EPOCH1" \
  --planner-config models/preworld-small/project-candidate.yaml
GRID=$(config_output_grid "$SMALL")
ceiling() { export_of default && "$B" openloop "$@"; }
step open/ceiling ceiling --dataroot "$DATA/default" --version v1.0-default --split all --model "oracle:$GRID" \
  -j "$JOBS" --out "$REPRO/open/ceiling" --resume
# E3 / E5: the committed variants of epoch1.
evaluate noego "models/preworld-small/noego-finetune.ckpt,free_logit_margin=$MARGIN"
evaluate epoch1-margin0 "$EPOCH1,free_logit_margin=0"
evaluate finetune-4ep "models/preworld-small/finetune.ckpt,free_logit_margin=$MARGIN"
# E4 / E5: epoch1's trajectory branch retrained over the constant-velocity prior, at epoch1's margin (MODEL_CARD).
evaluate cvprior models/preworld-small/cvprior.ckpt

# --- trainings (E1, E2, E3) --------------------------------------------------
# The scene subsets: a seeded shuffle of the training tree's scenes.
split() {  # split PCT SEED -> prints the split file
  local f="$STORE/splits/train-$1pct-s$2.txt"
  [ -f "$f" ] || export_of train >&2
  [ -f "$f" ] || "$PY" - "$DATA/train/v1.0-train/scene.json" "$1" "$2" > "$f" <<'EOF'
import json, random, sys
names = sorted(s["name"] for s in json.load(open(sys.argv[1])))
random.Random(int(sys.argv[3])).shuffle(names)
print("\n".join(sorted(names[: max(1, round(len(names) * int(sys.argv[2]) / 100))])))
EOF
  echo "$f"
}
# train_variant NAME STAGE CONFIG INIT SPLIT SEED: trains one epoch (epoch1's
# schedule: epoch 1 of small's, the same forecast steps) into
# $REPRO/train/NAME.ckpt, then writes the inference copy $ABL/NAME.ckpt.
train_variant() {
  local name=$1 stage=$2 config=$3 init=$4 split=$5 seed=$6
  [ -f "$ABL/$name.ckpt" ] && return 0
  mkdir -p "$REPRO/train"
  local args=(train --config "$config" --stage "$stage" --data "$DATA/train" --out "$REPRO/train/$name.ckpt"
              --resume --epochs 1 --seed "$seed")
  [ -n "$init" ] && args+=(--init "$init")
  [ -n "$split" ] && args+=(--split "$split")
  [ -n "${TIME_LIMIT:-}" ] && args+=(--time-limit "$TIME_LIMIT")
  export_of train
  # A training another machine stopped goes on from its committed resume point.
  [ ! -f "$REPRO/train/$name.ckpt" ] && [ -f "$ABL/partial/$name.ckpt" ] && cp "$ABL/partial/$name.ckpt" "$REPRO/train/$name.ckpt"
  "$B" "${args[@]}"
  local info; info=$("$B" checkpoint "$REPRO/train/$name.ckpt")
  if [[ $info == *"written within epoch"* ]]; then
    mkdir -p "$ABL/partial"
    cp "$REPRO/train/$name.ckpt" "$ABL/partial/$name.ckpt.tmp" && mv "$ABL/partial/$name.ckpt.tmp" "$ABL/partial/$name.ckpt"
    echo "reproduce: $name stopped by TIME_LIMIT; its resume point is $ABL/partial/$name.ckpt (commit it); run again to continue" >&2
    return 3
  fi
  rm -f "$ABL/partial/$name.ckpt"
  if [ "$stage" = finetune ]; then
    "$B" checkpoint "$REPRO/train/$name.ckpt" --set "occ_head.free_logit_margin=$MARGIN" --out "$ABL/$name.ckpt"
  else  # the weights without the optimizer state (which only a resumed pre-training needs)
    "$B" checkpoint "$REPRO/train/$name.ckpt" --set train.threads=1 --out "$ABL/$name.ckpt"
  fi
}
# A config that is small's but for the given keys, written once.
variant_config() {  # variant_config NAME 'python dict {"section.key": value}'
  local f="$REPRO/configs/$1.yaml"
  mkdir -p "$REPRO/configs"
  [ -f "$f" ] || "$PY" - "$SMALL" "$1" "$2" > "$f" <<'EOF'
import ast, sys, yaml
config = yaml.safe_load(open(sys.argv[1]))
config["name"] = sys.argv[2]
for key, value in ast.literal_eval(sys.argv[3]).items():
    *path, last = key.split(".")
    node = config
    for p in path:
        node = node.setdefault(p, {})
    node[last] = value
print(f"# {sys.argv[1]} with {sys.argv[3]} (scripts/reproduce.sh)")
print(yaml.safe_dump(config, sort_keys=False), end="")
EOF
  echo "$f"
}

# ft NAME INIT PCT SEED [OVERRIDES]: a fine-tuning variant (OVERRIDES: of small.yaml, for variant_config).
ft_run() {
  local s="" config=$SMALL
  [ "$3" != 100 ] && s=$(split "$3" "$4")
  [ -n "${5:-}" ] && config=$(variant_config "$1" "$5")
  train_variant "$1" finetune "$config" "$2" "$s" "$4"
}
ft() {  # trains, then evaluates as soon as the training is done
  step "train/$1" ft_run "$@"
  if [ -f "$ABL/$1.ckpt" ]; then evaluate "$1" "$ABL/$1.ckpt"; fi
}
pt_run() { train_variant "$1" pretrain "$(variant_config "$1" "$2")" "" "" 0; }  # pt_run NAME OVERRIDES
# E1: data scale, with and without the pre-training (100 % with it is epoch1).
ft ft-pre-20pct-s0 "$PRETRAIN" 20 0
ft ft-scratch-20pct-s0 "" 20 0
ft ft-pre-20pct-s1 "$PRETRAIN" 20 1
ft ft-scratch-20pct-s1 "" 20 1
ft ft-pre-50pct-s0 "$PRETRAIN" 50 0
ft ft-scratch-50pct-s0 "" 50 0
ft ft-scratch-100pct-s0 "" 100 0        # also E3's "without pre-training"
# E3: without trajectory supervision (without ego state: small-noego, below).
ft ft-notraj-100pct-s0 "$PRETRAIN" 100 0 "{'loss.trajectory': 0}"
# E2: pre-training on fewer attributes, each fine-tuned on the same 20 % (RGB + depth + semantics: ft-pre-20pct-s0).
step train/pt-rgb pt_run pt-rgb "{'loss.silog': 0, 'loss.semantic': 0}"
step train/pt-rgbd pt_run pt-rgbd "{'loss.semantic': 0}"
[ -f "$ABL/pt-rgb.ckpt" ] && ft ft-ptrgb-20pct-s0 "$ABL/pt-rgb.ckpt" 20 0
[ -f "$ABL/pt-rgbd.ckpt" ] && ft ft-ptrgbd-20pct-s0 "$ABL/pt-rgbd.ckpt" 20 0

# The trained variants (E1-E3), once their trainings are done.
for c in "$ABL"/*.ckpt; do
  n=$(basename "$c" .ckpt)
  case "$n" in ft-*) [ -f "$c" ] && evaluate "$n" "$c" ;; esac
done

[ "$LIST" = 1 ] && exit 0
"$PY" scripts/results.py "$STORE" docs/results.json docs/results.md
for p in "${PENDING[@]}"; do echo "reproduce: pending: $p" >&2; done
