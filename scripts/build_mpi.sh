#!/usr/bin/env bash
# Configures and builds the MPI variant of the CLI (Release, -DSPRAWL_WITH_MPI=ON) into build-mpi/.
# Only the `sprawl` target: the GoogleTest suite is the same code and is run in build/; the MPI
# build's own test is `ctest --test-dir build-mpi -R mpi` (tests/mpi/mpi_study_test.sh).
# Usage: scripts/build_mpi.sh [extra cmake args]
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-mpi -DCMAKE_BUILD_TYPE=Release -DSPRAWL_WITH_MPI=ON -DSPRAWL_BUILD_BENCH=OFF "$@" >/dev/null
cmake --build build-mpi -j"$(nproc)" --target sprawl
