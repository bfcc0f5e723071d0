#!/usr/bin/env bash
# Benchmarks (`make bench` runs `scripts/bench.sh BUILD_DIR`):
#   1. every Google Benchmark program under BUILD_DIR/bench (bench_*);
#   2. one full suite with the expert (default: scenarios/suites/default.yaml):
#      a cold -j N run (fills the network cache), then warm -j 1 and -j 2 runs,
#      each under /usr/bin/time -v: wall time, scenario-seconds simulated per
#      wall second, peak resident memory (the largest single process: the
#      parent or one worker), and the -j 2 speed-up over -j 1;
#   3. the closed loop with the shipped model over bench/runner/model_loop.yaml:
#      per-decision medians of each stage and simulated s per wall s (below).
# Environment: BENCH_SUITE, BENCH_OUT (default runs/bench), BENCH_SKIP_MICRO=1,
# BENCH_MODEL (a checkpoint), BENCH_LOOP_REPS (3).
set -euo pipefail

BUILD_DIR=${1:-build}
SUITE=${BENCH_SUITE:-scenarios/suites/default.yaml}
OUT=${BENCH_OUT:-runs/bench}
export SUMO_HOME=${SUMO_HOME:-/usr/share/sumo}
OCCLOOP="$BUILD_DIR/apps/occloop"
[ -x "$OCCLOOP" ] || { echo "bench.sh: $OCCLOOP not built (run: cmake --build $BUILD_DIR)" >&2; exit 2; }

if [ "${BENCH_SKIP_MICRO:-0}" != 1 ] && [ -d "$BUILD_DIR/bench" ]; then
  while IFS= read -r prog; do
    echo "== $prog"
    "$prog"
  done < <(find "$BUILD_DIR/bench" -type f -executable -name 'bench_*' | sort)
fi

rm -rf "$OUT"
mkdir -p "$OUT"
CACHE="$OUT/.cache"

# run_suite NAME JOBS: one expert batch into $OUT/NAME; prints its figures.
run_suite() {
  local name=$1 jobs=$2
  /usr/bin/time -v -o "$OUT/$name.time" \
    "$OCCLOOP" run "$SUITE" --planner expert -j "$jobs" --out "$OUT/$name" --cache "$CACHE" \
    > "$OUT/$name.log" 2>&1 || { echo "bench.sh: $name failed, see $OUT/$name.log" >&2; tail -5 "$OUT/$name.log" >&2; }
  local wall sim rss
  wall=$(python3 -c "import json;print('%.2f'%json.load(open('$OUT/$name/timing.json'))['wall_s'])")
  sim=$(python3 -c "import json;print('%.1f'%json.load(open('$OUT/$name/timing.json'))['simulated_s'])")
  rss=$(awk -F: '/Maximum resident set size/ {gsub(/ /,"",$2); printf "%.0f", $2/1024}' "$OUT/$name.time")
  printf '%-10s -j %-2s wall %8s s  simulated %8s s  %6.1f scenario-s/wall-s  peak RSS %5s MiB\n' \
    "$name" "$jobs" "$wall" "$sim" "$(python3 -c "print($sim/$wall)")" "$rss"
  echo "$wall" > "$OUT/$name.wall"
}

echo "== suite $SUITE, planner expert ($(nproc) cores)"
run_suite cold "$(nproc)"
run_suite j1 1
run_suite j2 2
python3 -c "print('-j 2 speed-up over -j 1: %.2fx' % ($(cat "$OUT/j1.wall") / $(cat "$OUT/j2.wall")))"
if cmp -s "$OUT/j1/summary.json" "$OUT/j2/summary.json"; then
  echo "summary.json of -j 1 and -j 2: byte-identical"
else
  echo "summary.json of -j 1 and -j 2 DIFFER" >&2
  exit 1
fi

# 3. The closed loop with the shipped model (BENCH_MODEL, default
#    models/preworld-small/preworld-small.ckpt) over one fixed scenario
#    (bench/runner/model_loop.yaml), -j 1, BENCH_LOOP_REPS times (3): per
#    decision, the median over all decisions of the run of the model's
#    latency, rendering, ground-truth voxelisation (with mask_camera), the
#    planner (gate and fallback included), the means of the online scores and
#    of SUMO + tracker, and everything else (the rest of the loop's wall time
#    per decision: the scene, observation copies, logging); then
#    simulated s per wall s. The figures printed are the medians over the repetitions.
MODEL_CKPT=${BENCH_MODEL:-models/preworld-small/preworld-small.ckpt}
if [ -f "$MODEL_CKPT" ]; then
  echo "== closed loop, bench/runner/model_loop.yaml, preworld:$MODEL_CKPT + gate, -j 1"
  for r in $(seq 1 "${BENCH_LOOP_REPS:-3}"); do
    "$OCCLOOP" run bench/runner/model_loop.yaml --model "preworld:$MODEL_CKPT" -j 1 --out "$OUT/loop-$r" \
      --cache "$CACHE" > "$OUT/loop-$r.log" 2>&1 || { echo "bench.sh: loop run $r failed, see $OUT/loop-$r.log" >&2; exit 1; }
  done
  python3 - "$OUT" "${BENCH_LOOP_REPS:-3}" <<'PY'
import glob, json, statistics, sys
out, reps = sys.argv[1], int(sys.argv[2])
rows = []
for r in range(1, reps + 1):
    steps = [json.loads(l) for f in glob.glob(f"{out}/loop-{r}/scenarios/*/steps.jsonl") for l in open(f)]
    dec = [s for s in steps if "model" in s]
    timing = json.load(open(glob.glob(f"{out}/loop-{r}/scenarios/*/timing.json")[0]))
    stage = {
        "model": [s["model"]["latency_ms"] for s in dec],
        "render": [s["sensors"]["render_ms"] for s in dec],
        "ground truth": [s["sensors"]["voxelise_ms"] for s in dec],
        "planner": [s["decision"]["planning_time_ms"] for s in dec],
    }
    med = {k: statistics.median(v) for k, v in stage.items()}
    # timing.json's means: the online scores, and SUMO + tracker over a decision's 5 steps.
    med["online scores (mean)"] = timing["score"]["mean_ms"]
    med["SUMO + tracker (mean)"] = timing["sim"]["mean_ms"] * timing["steps"] / max(1, len(dec))
    per_decision_ms = 1e3 * timing["wall_s"] / max(1, len(dec))
    med["everything else"] = per_decision_ms - sum(med.values())
    med["decision (wall / decisions)"] = per_decision_ms
    med["simulated s per wall s"] = timing["simulated_s"] / timing["wall_s"]
    rows.append(med)
for k in rows[0]:
    v = statistics.median(r[k] for r in rows)
    unit = "" if k.startswith("simulated") else " ms"
    print(f"  {k:28s} {v:8.2f}{unit}")
PY
else
  echo "== closed loop with a model: skipped ($MODEL_CKPT not found; BENCH_MODEL=CKPT)"
fi
