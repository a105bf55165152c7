#!/usr/bin/env bash
# README command 1: set up (packages, configure, build), then the main job on built-in data:
# simulate a 9-scan corridor sequence with ground truth and map it.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
source "$ROOT/scripts/setup.sh"
OUT="${OUT:-$ROOT/out/demo}"
rm -rf "$OUT/sequence"
"$BUILD_DIR/bin/pcl_semantic_simulate" "$OUT/sequence" --scene corridor --scans 9 --seed 1
"$BUILD_DIR/bin/pcl_semantic_map" "$OUT/sequence" --out "$OUT/map" --metascan
echo
echo "Map: pcl_viewer $OUT/map/map.pcd   pictures: $OUT/map/map_top.png $OUT/map/floorplan.png"
echo "Poses: $OUT/map/poses.txt   report: $OUT/map/report.json"
