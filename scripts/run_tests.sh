#!/usr/bin/env bash
# README command 2: set up (packages, configure, build) and run every test through ctest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
# Only what the tests need: the library, the tools and the tests (the benches and examples are
# no tests; .ci/run builds them in its own step). A user's CMAKE_EXTRA_ARGS come last and win.
CMAKE_EXTRA_ARGS="-DPCL_SEMANTIC_BUILD_BENCH=OFF -DPCL_SEMANTIC_BUILD_EXAMPLES=OFF ${CMAKE_EXTRA_ARGS:-}"
source "$ROOT/scripts/setup.sh"
cd "$BUILD_DIR"
ctest --output-on-failure -j "$(nproc)"
