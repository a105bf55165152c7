#!/usr/bin/env bash
# The README's mapping results: simulated 9-scan sequences (corridor and arena, seed 1) mapped
# with pcl_semantic_map in its main modes, and the converted KITTI pair without odometry;
# writes docs/bench/mapping.md (one row per run, from each run's report.json).
# Usage, from anywhere:  bash docs/bench/run_mapping.sh [BUILD_DIR]   (default: build)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="$(cd "${1:-$ROOT/build}" && pwd)/bin"
DATA="$ROOT/../shared/data"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
OUT="$ROOT/docs/bench/mapping.md"

row() { # row NAME SEQ FLAGS...: maps SEQ, prints one table row from its report.json
  local name="$1" seq="$2"
  shift 2
  "$BIN/pcl_semantic_map" "$seq" --out "$TMP/map" --quiet "$@" >/dev/null 2>"$TMP/err" || true
  python3 - "$name" "$TMP/map/report.json" "$*" <<'PY'
import json, sys
name, path, flags = sys.argv[1], sys.argv[2], sys.argv[3]
r = json.load(open(path))
scans = r["scans"]
conv = sum(1 for s in scans[1:] if s["converged"])
warn = sum(len(s["warnings"]) for s in scans)
ate = f'{r["ate_m"] * 100:.2f} cm / {r["rotation_error_deg"]:.3f}°' if "ate_m" in r else "—"
odo = f'{r["odometry_ate_m"] * 100:.1f} cm / {r["odometry_rotation_error_deg"]:.2f}°' if "odometry_ate_m" in r else "none"
print(f'| {name} | `{flags or "(defaults)"}` | {len(scans)} | {ate} | {odo} | {conv}/{len(scans) - 1} | {warn} | '
      f'{r["iterations"]} | {r["registration_ms"]:.0f} | {r["total_ms"]:.0f} |')
PY
}

for scene in corridor arena; do
  "$BIN/pcl_semantic_simulate" "$TMP/$scene" --scene "$scene" --scans 9 --seed 1 >/dev/null
  "$BIN/pcl_semantic_simulate" "$TMP/${scene}32" --scene "$scene" --scans 32 --seed 1 >/dev/null
done
"$BIN/pcl_semantic_convert" --format kitti "$DATA/kitti00_frames_94_95" "$TMP/kitti" >/dev/null

{
  echo "# Mapping results"
  echo
  echo 'Command: `bash docs/bench/run_mapping.sh` (sequences from `pcl_semantic_simulate SEQ --scene S --scans 9 --seed 1` (and `--scans 32`)'
  echo 'and `pcl_semantic_convert --format kitti ../shared/data/kitti00_frames_94_95 SEQ`; each row one'
  echo '`pcl_semantic_map SEQ --out OUT FLAGS`, numbers from its report.json).'
  echo
  echo "Machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at the start."
  echo
  echo "| sequence | flags | scans | trajectory error vs ground truth (RMSE) | odometry alone | converged | warnings | iterations | registration ms | total ms |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"
  for scene in corridor arena; do
    row "$scene" "$TMP/$scene"
    row "$scene" "$TMP/$scene" --metascan
    row "$scene" "$TMP/$scene" --reduce 0.1
    row "$scene" "$TMP/$scene" --metascan --reduce 0.1
    row "$scene" "$TMP/$scene" --global
    row "$scene" "$TMP/$scene" --paper
    row "$scene" "$TMP/$scene" --paper --metascan
    row "$scene" "$TMP/$scene" --metric point-to-point
    row "$scene" "$TMP/$scene" --metric point-to-point --metascan
  done
  for scene in corridor arena; do # 32 scans: does the map drift?
    row "$scene, 32 scans" "$TMP/${scene}32"
    row "$scene, 32 scans" "$TMP/${scene}32" --metascan
    row "$scene, 32 scans" "$TMP/${scene}32" --metascan --reduce 0.1
    row "$scene, 32 scans" "$TMP/${scene}32" --metric point-to-point --metascan
  done
  rm -f "$TMP/corridor/odometry.txt"
  row "corridor, odometry.txt removed" "$TMP/corridor"
  row "KITTI 00 frames 94-95 (no odometry)" "$TMP/kitti"
} > "$OUT"
echo "wrote $OUT"
