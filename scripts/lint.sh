#!/usr/bin/env bash
# Style and bug-prone checks of the C++ sources (.clang-format, .clang-tidy).
# Usage: scripts/lint.sh [--format-only | --tidy-only] [BUILD_DIR [PATTERN...]]
#   clang-format: every tracked .cpp/.h must be formatted (no file is changed; a diff is an error);
#   clang-tidy:   the tracked sources matching PATTERN (default: every library and CLI source),
#                 with BUILD_DIR/compile_commands.json [build]. CI runs it a second time on the MPI
#                 build for mpi/*.cpp (scripts/lint.sh --tidy-only build-mpi 'mpi/*.cpp').
# Exit 0 clean, 1 findings. Debian packages clang-format and clang-tidy (scripts/install_deps.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
format_only=0
tidy_only=0
if [ "${1:-}" = "--format-only" ]; then format_only=1; shift; fi
if [ "${1:-}" = "--tidy-only" ]; then tidy_only=1; shift; fi
build=${1:-build}
[ $# -gt 0 ] && shift
patterns=("$@")
[ ${#patterns[@]} -eq 0 ] && patterns=('core/*.cpp' 'physics_bullet/*.cpp' 'doe/*.cpp' 'optimize/*.cpp' 'identify/*.cpp' 'report/*.cpp' 'apps/*.cpp')
if [ $tidy_only -eq 0 ]; then
  mapfile -t files < <(git ls-files '*.cpp' '*.h')
  bad=()
  for f in "${files[@]}"; do
    clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
  done
  if [ ${#bad[@]} -gt 0 ]; then
    echo "lint: ${#bad[@]} file(s) not clang-formatted (run: clang-format -i FILE):" >&2
    printf '  %s\n' "${bad[@]}" >&2
    exit 1
  fi
  echo "lint: clang-format clean (${#files[@]} files)"
fi
[ $format_only -eq 1 ] && exit 0
[ -f "$build/compile_commands.json" ] || { echo "lint: $build/compile_commands.json missing (configure first)" >&2; exit 2; }
mapfile -t sources < <(git ls-files "${patterns[@]}")
[ ${#sources[@]} -gt 0 ] || { echo "lint: no tracked source matches ${patterns[*]}" >&2; exit 2; }
run-clang-tidy -quiet -p "$build" -j "$(nproc)" "${sources[@]}" > "$build/clang-tidy.log" 2>&1 || {
  grep -E "(warning|error):" "$build/clang-tidy.log" | sort -u | head -50 >&2
  echo "lint: clang-tidy found problems (full log: $build/clang-tidy.log)" >&2
  exit 1
}
echo "lint: clang-tidy clean (${#sources[@]} sources)"
