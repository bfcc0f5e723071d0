#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz for FUZZ_SECONDS (default 600)
# each, then merges the inputs that found new coverage into the committed
# corpus (tests/fuzz/corpus/<target>). Crashes, leaks and timeouts are written
# to build/fuzz/ (crash-*, leak-*, timeout-*) and make the script exit 1.
#   scripts/fuzz.sh [target ...]       (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${FUZZ_SECONDS:-600}
B=${FUZZ_BUILD_DIR:-build/fuzz}
ALL="scenario suite nuscenes_tables npz prediction summary checkpoint"
TARGETS=${*:-$ALL}
cmake -S tests/fuzz -B "$B" -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >/dev/null
cmake --build "$B"
status=0
for t in $TARGETS; do
  scratch="$B/scratch/$t"
  rm -rf "$scratch" && mkdir -p "$scratch"
  log="$B/fuzz_$t.log"
  if ! "$B/fuzz_$t" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$B/" "$scratch" "tests/fuzz/corpus/$t" >"$log" 2>&1; then
    echo "fuzz: $t FAILED (see $log)"; status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | awk '{print $2}')
  "$B/fuzz_$t" -merge=1 "tests/fuzz/corpus/$t" "$scratch" >>"$log" 2>&1
  echo "fuzz: $t: ${runs:-?} executions in ${SECONDS_EACH} s, corpus $(ls "tests/fuzz/corpus/$t" | wc -l) files"
done
exit $status
