#!/usr/bin/env bash
# Shared set-up for both README commands: install missing Debian packages, configure, build.
# Usage: source from run_demo.sh / run_tests.sh, or run alone: bash scripts/setup.sh [BUILD_DIR]
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-${1:-$ROOT/build}}"
# libpcl-dev: the library's dependency (with Eigen, FLANN, Boost); libceres-dev: the loop-closing pose
# graph (a private dependency of the library); libgtest-dev: the tests;
# pcl-tools: pcl_viewer, to look at the outputs; libopen3d-dev, libnanoflann-dev: peers that the
# benchmarks run beside ours (optional at configure time: without them the bench says so);
# lld: the linker (optional too: without it the default ld links, about 1 s slower a program).
PACKAGES=(build-essential cmake libpcl-dev libceres-dev libgtest-dev pcl-tools libopen3d-dev libnanoflann-dev lld)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] installing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

JOBS="${JOBS:-$(nproc)}"
echo "[setup] configuring and building in $BUILD_DIR (Release, $JOBS jobs)"
cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${CMAKE_EXTRA_ARGS:-} >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"
