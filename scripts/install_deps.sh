#!/usr/bin/env bash
# Installs sprawl-sim's build and test dependencies from Debian 12 packages (idempotent).
# Run as root (or with sudo). Runs `apt-get update` once, only if a package is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libbullet-dev            # Bullet 3.24, with the double-precision (float64) build
  libeigen3-dev            # Eigen 3.4
  nlohmann-json3-dev
  libnlopt-cxx-dev         # NLopt
  libcli11-dev             # command-line arguments
  libsundials-dev          # SUNDIALS 6 CVODE: the BDF integrator (simulation.integrator = cvode_bdf)
  libboost-dev             # Boost.Math distributions (ANOVA p-values), header-only
  libgtest-dev libgmock-dev googletest
  libbenchmark-dev         # Google Benchmark for bench/
  gnuplot-nox              # figures (PNG/SVG)
  pybind11-dev python3-dev python3-numpy python3-pytest python3-pandas python3-matplotlib python3-scipy  # Python module (import sprawl), its tests and examples
  libjs-three              # three.js r111, inlined into the pages of sprawl view
  chromium                 # headless browser for the sprawl view browser test (tests/browser/)
  fonts-liberation         # a font for the page's text in those screenshots (not pulled in without recommends)
  libopenmpi-dev openmpi-bin  # the optional MPI build (-DSPRAWL_WITH_MPI=ON, scripts/build_mpi.sh)
  clang libclang-rt-14-dev    # libFuzzer, AddressSanitizer, UBSan for the fuzz targets (-DSPRAWL_FUZZ=ON, scripts/fuzz.sh)
  clang-format clang-tidy     # scripts/lint.sh: .clang-format and .clang-tidy, run by .ci/run
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages already installed"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install_deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
