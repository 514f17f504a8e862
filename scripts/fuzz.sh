#!/usr/bin/env bash
# Fuzzes every reader with libFuzzer + AddressSanitizer + UBSan (issue 15, fuzz/).
#   scripts/fuzz.sh SECONDS     total time, split evenly over the targets (CI: 120)
#   scripts/fuzz.sh 3600        a longer campaign: the same command
# Builds build-fuzz/ with clang (-DSPRAWL_FUZZ=ON), seeds each target's working corpus with
# data/ and the reproducers in fuzz/corpus/<target>/, and fails (exit 1) on a crash, an
# exception other than sprawl::InputError, a leak, a sanitizer report, an input that takes
# more than 10 s (a hang) or more than 2 GB. Findings are in build-fuzz/artifacts/.
set -euo pipefail
total="${1:?usage: scripts/fuzz.sh SECONDS}"
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$here/build-fuzz"
targets=(design set_value measured experiments trajectory_csv study optimizer_spec calibration_spec results)

CC=clang CXX=clang++ cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSPRAWL_FUZZ=ON \
  -DSPRAWL_BUILD_TESTS=OFF -DSPRAWL_BUILD_BENCH=OFF -DSPRAWL_BUILD_PYTHON=OFF \
  ${CMAKE_CXX_COMPILER_LAUNCHER:+-DCMAKE_CXX_COMPILER_LAUNCHER=$CMAKE_CXX_COMPILER_LAUNCHER} >/dev/null
cmake --build "$build" -j"${JOBS:-2}" --target fuzz_all

seeds_of() {
  case "$1" in
    design) echo "$here/data/designs" ;;
    measured) echo "$here/data/measured" ;;
    study) echo "$here/data/studies $here/data/calibration" ;;
    optimizer_spec) echo "$here/data/optimize" ;;
    calibration_spec) echo "$here/data/calibration" ;;
    *) echo "" ;;
  esac
}

per=$(( total / ${#targets[@]} ))
[ "$per" -ge 1 ] || per=1
mkdir -p "$build/artifacts"
failed=()
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  for d in $(seeds_of "$t") "$here/fuzz/corpus/$t"; do
    [ -d "$d" ] && find "$d" -maxdepth 1 -type f \( -name '*.json' -o -name '*.csv' -o -name '*.txt' \) -size -1048576c \
      -exec cp -n {} "$corpus/" \;
  done
  echo "fuzz.sh: $t for ${per} s ($(ls "$corpus" | wc -l) seeds)"
  # cwd = the repository, so that relative base.design paths of the seeds resolve.
  if ! (cd "$here" && ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1 \
        "$build/fuzz/fuzz_$t" -max_total_time="$per" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
        -artifact_prefix="$build/artifacts/$t-" -print_final_stats=1 "$corpus" >"$build/fuzz_$t.log" 2>&1); then
    failed+=("$t")
    tail -40 "$build/fuzz_$t.log"
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: FAILED: ${failed[*]} (logs build-fuzz/fuzz_<target>.log, inputs build-fuzz/artifacts/)"
  exit 1
fi
echo "fuzz.sh: all ${#targets[@]} targets ran ${per} s each without a finding"
