#!/usr/bin/env bash
# The fast part of the suite under AddressSanitizer + UndefinedBehaviorSanitizer (gcc), in
# build-asan/: every library and GoogleTest binary instrumented, any report fails the run
# (halt_on_error, no recovery from UB). The slow explain/calibration cases, the Python module and
# the browser test are left to the normal build (they take minutes there and 3-5x that here).
# Usage: scripts/sanitize.sh [extra ctest args]
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_INTERPROCEDURAL_OPTIMIZATION=OFF -DSPRAWL_BUILD_BENCH=OFF -DSPRAWL_BUILD_PYTHON=OFF >/dev/null
cmake --build build-asan -j"$(nproc)"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" \
  -E "ExplainHidden|ExplainCli|Calibration|python_pytest|view_browser_test|timestep_verdict_slice" "$@"
