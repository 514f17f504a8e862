#!/usr/bin/env bash
# Configures and builds sprawl-sim (Release) into build/.
# Usage: scripts/build.sh [--target NAME]... [extra cmake configure args]
#   --target sprawl   builds only the CLI (what the README's first command needs);
#   no --target       builds everything: libraries, CLI, Python module, tests, benchmarks.
set -euo pipefail
cd "$(dirname "$0")/.."
targets=()
configure=()
while [ $# -gt 0 ]; do
  case "$1" in
    --target) [ $# -ge 2 ] || { echo "build.sh: --target needs a name" >&2; exit 2; }
              targets+=(--target "$2"); shift 2 ;;
    *) configure+=("$1"); shift ;;
  esac
done
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${configure[@]}" >/dev/null
cmake --build build -j"$(nproc)" "${targets[@]}"
