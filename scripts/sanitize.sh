#!/usr/bin/env bash
# The test suite under a sanitizer:
#   scripts/sanitize.sh address   AddressSanitizer + UndefinedBehaviorSanitizer,
#                                 every test (build-asan/)
#   scripts/sanitize.sh thread    ThreadSanitizer, the tests of the code that
#                                 runs threads: open-loop scoring with -j
#                                 (openloop/evaluate.cc) and the
#                                 voxeliser (render/voxeliser.cc) (build-tsan/)
# Any report fails the test that raised it (halt_on_error). Suppressions for
# libraries occloop does not build (libtorch, OSMesa/llvmpipe) live in
# tests/sanitizers/.
set -euo pipefail
cd "$(dirname "$0")/.."
KIND=${1:-address}
JOBS=${JOBS:-$(nproc)}
case "$KIND" in
  address)
    B=build-asan
    FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
    export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0:suppressions=$PWD/tests/sanitizers/asan.supp"
    export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0"
    export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$PWD/tests/sanitizers/ubsan.supp"
    SELECT=()
    TARGETS=()
    ;;
  thread)
    B=build-tsan
    FLAGS="-fsanitize=thread -fno-omit-frame-pointer"
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tests/sanitizers/tsan.supp"
    SELECT=(-R "OpenLoop|Voxeliser")
    TARGETS=(--target occloop render_test openloop_test)
    ;;
  *) echo "sanitize: expected address or thread, got '$KIND'" >&2; exit 2 ;;
esac
# Warnings are not errors here: with instrumentation GCC 12 reports
# maybe-uninitialized inside libstdc++ and c10 headers that the Release build
# (where they are errors) does not.
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOCCLOOP_WERROR=OFF -DCMAKE_CXX_FLAGS="$FLAGS" \
  -DCMAKE_EXE_LINKER_FLAGS="$FLAGS" -DCMAKE_SHARED_LINKER_FLAGS="$FLAGS" >/dev/null
cmake --build "$B" -j "$JOBS" "${TARGETS[@]}"
ctest --test-dir "$B" --output-on-failure -j "$JOBS" -LE fuzz "${SELECT[@]}"
