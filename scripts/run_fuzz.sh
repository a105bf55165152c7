#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang and runs each for a bounded time.
# Usage: bash scripts/run_fuzz.sh [SECONDS_PER_TARGET]   (default 60; env FUZZ_BUILD_DIR, JOBS)
# Each target starts from its seed corpus in fuzz/corpus/<name>/ (which also holds every input
# that once crashed, so those are re-checked first). New corpus entries go to the build
# directory, never into the source tree. Exit status is non-zero if any target found a crash,
# a sanitizer report, an undocumented exception, a leak, a timeout or an out-of-memory input;
# the reproducer is saved as $FUZZ_BUILD_DIR/artifacts/<target>-crash-... and printed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SECONDS_PER_TARGET="${1:-60}"
BUILD="${FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
JOBS="${JOBS:-$(nproc)}"

need=()
command -v clang++ >/dev/null || need+=(clang)
ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1 || need+=(libclang-rt-dev)
if [ ${#need[@]} -gt 0 ]; then
  echo "[fuzz] installing Debian packages: ${need[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

echo "[fuzz] building the fuzz targets in $BUILD (clang, ASan + UBSan)"
cmake -S "$ROOT/fuzz" -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$BUILD" -j "$JOBS"

mkdir -p "$BUILD/artifacts"
failed=()
# target : largest input in bytes (the .3d/.pose/TUM parsers are line based, a few KB suffice).
# fuzz_load_scan runs our PCD header check in front of PCL's PCDReader: before that check it
# found PCL 1.13 allocating by a garbled header (seed garbled_fields_huge_allocation.pcd).
for spec in ${FUZZ_TARGETS:-fuzz_uos_scan:4096 fuzz_uos_pose:512 fuzz_tum_poses:4096 fuzz_load_scan:4096}; do
  target="${spec%%:*}"
  max_len="${spec##*:}"
  corpus_name="${target#fuzz_}"
  work_corpus="$BUILD/corpus/$corpus_name"
  mkdir -p "$work_corpus"
  echo "[fuzz] $target for ${SECONDS_PER_TARGET} s"
  log="$BUILD/$target.log"
  # -malloc_limit_mb: a parser asking for > 1 GB for a file of a few KB is a bug, not a big scan.
  # -seed=1: the same mutations in the same order on every run, so CI does not go red by luck.
  if "$BUILD/$target" -seed=1 -max_total_time="$SECONDS_PER_TARGET" -max_len="$max_len" -timeout=10 \
       -rss_limit_mb=2048 -malloc_limit_mb=1024 -dict="$ROOT/fuzz/tokens.dict" \
       -artifact_prefix="$BUILD/artifacts/$target-" -print_final_stats=1 \
       "$work_corpus" "$ROOT/fuzz/corpus/$corpus_name" >"$log" 2>&1; then
    grep -E "^stat::(number_of_executed_units|new_units_added)" "$log" | sed "s/^/[fuzz]   /"
  else
    echo "[fuzz] $target FAILED; its report:"
    grep -E "ERROR|SUMMARY|threw|Test unit written|Base64|^\s+#[0-9]+ .* in pcl_semantic" "$log" | head -30 | sed 's/^/    /'
    failed+=("$target")
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "[fuzz] crashes in: ${failed[*]} (reproducers in $BUILD/artifacts/, logs $BUILD/<target>.log)"
  exit 1
fi
echo "[fuzz] no crashes"
