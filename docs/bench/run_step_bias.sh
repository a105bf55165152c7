#!/usr/bin/env bash
# Hannover1's systematic step errors with and without the elevation correction (both without
# loop closing, which would hide them), beside 3DTK's ICP-only; writes docs/bench/step_bias.md.
# Usage: bash docs/bench/run_step_bias.sh [BUILD_DIR]   (default: build of this checkout)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="$(cd "${1:-$ROOT/build}" && pwd)/bin"
DATA="$(cd "$ROOT/../shared/data/hannover1_001_065" && pwd)"
OUT="$ROOT/docs/bench/step_bias.md"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
"$BIN/pcl_semantic_convert" --format 3dtk "$DATA/scans" "$TMP/seq" > /dev/null
printf 'elevation_correction = false\n' > "$TMP/uncorrected.conf"
"$BIN/pcl_semantic_map" "$TMP/seq" --out "$TMP/uncorrected" --quiet --no-loop-closing --config "$TMP/uncorrected.conf" > /dev/null 2>&1
"$BIN/pcl_semantic_map" "$TMP/seq" --out "$TMP/corrected" --quiet --no-loop-closing > /dev/null 2> "$TMP/err"
{
  echo "# Hannover1 001-065: mean signed error of a step against 3DTK's GraphSLAM"
  echo
  echo "Command: \`bash docs/bench/run_step_bias.sh\` at commit $(git -C "$ROOT" rev-parse --short HEAD):"
  echo
  echo "    pcl_semantic_convert --format 3dtk ../shared/data/hannover1_001_065/scans SEQ"
  echo "    pcl_semantic_map SEQ --out UNCORRECTED --quiet --no-loop-closing --config uncorrected.conf   # elevation_correction = false"
  echo "    pcl_semantic_map SEQ --out CORRECTED --quiet --no-loop-closing"
  echo "    python3 docs/bench/step_bias.py reference_3dtk_graphslam.txt ..."
  echo
  echo "Step i: scan i-1 to scan i; its error: the reference step's inverse times the estimated step"
  echo "(frame of scan i-1: x forward, z up). A pitch error every step makes a map climb."
  echo "The corrected run's note: \`$(grep 'elevation offset' "$TMP/err" | sed 's/^pcl_semantic_map: note: //')\`"
  echo
  python3 "$ROOT/docs/bench/step_bias.py" "$DATA/reference_3dtk_graphslam.txt" \
    "pcl_semantic_map --no-loop-closing, elevation_correction = false=$TMP/uncorrected/poses.txt" \
    "pcl_semantic_map --no-loop-closing (elevation corrected: the default)=$TMP/corrected/poses.txt" \
    "3DTK slam6D ICP only (reference_3dtk_icp_only.txt)=$DATA/reference_3dtk_icp_only.txt"
} > "$OUT"
echo "wrote $OUT"
