#!/usr/bin/env bash
# Benchmarks (`make bench` runs `scripts/bench.sh BUILD_DIR`):
#   1. every Google Benchmark program under BUILD_DIR/bench (bench_*);
#   2. one full suite with the expert (default: scenarios/suites/default.yaml):
#      a cold -j N run (fills the network cache), then warm -j 1 and -j 2 runs,
#      each under /usr/bin/time -v: wall time, scenario-seconds simulated per
#      wall second, peak resident memory (the largest single process: the
#      parent or one worker), and the -j 2 speed-up over -j 1.
# Environment: BENCH_SUITE, BENCH_OUT (default runs/bench), BENCH_SKIP_MICRO=1.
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
