#!/usr/bin/env bash
# Regenerates the pictures in docs/images from the real samples in ../shared/data and a
# simulated sequence. Usage: bash docs/make_pictures.sh [BUILD_DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:-$ROOT/build}/bin"
DATA="$ROOT/../shared/data"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
IMG="$ROOT/docs/images"
mkdir -p "$IMG"

# The robot under the room scans' scanner (see bench_real_pairs): its points are labelled artefact.
ROOM_ROBOT="-0.6,-0.9,-1.0,0.6,0.7,0.0"
# Fig. 3 analogue: labelled single scans (PCL room scan: yawing scanner; 3DTK: pitching scanner).
"$BIN/pcl_semantic_convert" --format profiles "$DATA/pcl_room_scans" "$TMP/room" >/dev/null
"$BIN/pcl_semantic_convert" --format 3dtk "$DATA/3dtk_dat" "$TMP/3dtk" >/dev/null
"$BIN/pcl_semantic_classify" "$TMP/room/scan000.pcd" "$TMP/room0.pcd" --robot-box "$ROOM_ROBOT"
"$BIN/pcl_semantic_classify" "$TMP/room/scan001.pcd" "$TMP/room1.pcd" --robot-box "$ROOM_ROBOT" >/dev/null
"$BIN/pcl_semantic_classify" "$TMP/3dtk/scan000.pcd" "$TMP/3dtk0.pcd"
"$BIN/pcl_semantic_render" "$TMP/room0.pcd" "$IMG/room_scan1_labels_side.png" --view side --max-pixels 1200
"$BIN/pcl_semantic_render" "$TMP/room0.pcd" "$IMG/room_scan1_labels_top.png" --view top --max-pixels 1200
"$BIN/pcl_semantic_render" "$TMP/3dtk0.pcd" "$IMG/3dtk_scan000_labels_side.png" --view side --max-pixels 1200
"$BIN/pcl_semantic_render" "$TMP/3dtk0.pcd" "$IMG/3dtk_scan000_labels_top.png" --view top --max-pixels 1200

# Before / after registration of room_scan2 onto room_scan1 from PCL's NDT tutorial guess.
printf '%s\n' "0.769139 -0.639082 0 1.79387" "0.639082 0.769139 0 0.720047" "0 0 1 0" "0 0 0 1" > "$TMP/guess.txt"
printf '%s\n' "schedule = 0:0.5,15:0.05" "max_iterations = 100" > "$TMP/room_pair.conf"
"$BIN/pcl_semantic_register" "$TMP/room1.pcd" "$TMP/room0.pcd" --guess "$TMP/guess.txt" \
  --config "$TMP/room_pair.conf" --out "$TMP/room1_after.pcd" --out-initial "$TMP/room1_before.pcd" || true
"$BIN/pcl_semantic_render" "$TMP/room0.pcd" "$TMP/room1_before.pcd" "$IMG/room_pair_before.png" --colour-per-file --max-pixels 1000
"$BIN/pcl_semantic_render" "$TMP/room0.pcd" "$TMP/room1_after.pcd" "$IMG/room_pair_after.png" --colour-per-file --max-pixels 1000

# Fig. 6 / 9 analogue: a simulated corridor map and its floor plan; the 3DTK samples mapped.
"$BIN/pcl_semantic_simulate" "$TMP/seq" --scans 9 --seed 1 >/dev/null
"$BIN/pcl_semantic_map" "$TMP/seq" --out "$TMP/map" --metascan --quiet
cp "$TMP/map/map_top.png" "$IMG/corridor_map_top.png"
cp "$TMP/map/floorplan.png" "$IMG/corridor_floorplan.png"
"$BIN/pcl_semantic_map" "$TMP/3dtk" --out "$TMP/3dtk_map" --quiet || true
cp "$TMP/3dtk_map/map_top.png" "$IMG/3dtk_map_top.png"
echo "pictures in $IMG"
