#!/usr/bin/env bash
# The real sequences of ../shared/data mapped with the project's tools at their defaults, each
# beside the shared references; writes docs/bench/sequences.md: per sequence the command lines
# it ran, then one row per method from build/bin/evaluate_sequence (poses matched by order).
# Usage, from anywhere:
#   bash docs/bench/run_sequences.sh [--map-args "FLAGS" [--label NAME]]... [--out FILE]
#   --map-args FLAGS  one more pcl_semantic_map row per sequence, with these extra flags
#                     (repeatable); --label NAME right after it names the row
#                     (default: "pcl_semantic_map FLAGS")
#   --out FILE        the output (default docs/bench/sequences.md)
#   BIN_DIR           the tools' folder (default: build/bin of this checkout)
#   QUIET_LOAD        first waits (up to 10 min) for the 1-minute load average to fall below
#                     it (default 2.5): the map's time per scan is a wall time
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="$(cd "${BIN_DIR:-$ROOT/build/bin}" && pwd)"
DATA="$(cd "$ROOT/../shared/data" && pwd)"
OUT="$ROOT/docs/bench/sequences.md"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

VARIANT_FLAGS=() VARIANT_LABELS=() ARGS_SHOWN=""
while (($#)); do
  case "$1" in
    --map-args) VARIANT_FLAGS+=("${2:?--map-args needs FLAGS}"); VARIANT_LABELS+=("pcl_semantic_map $2")
      ARGS_SHOWN+=" --map-args '$2'"; shift 2 ;;
    --label) ((${#VARIANT_FLAGS[@]})) || { echo "--label names the --map-args before it" >&2; exit 2; }
      VARIANT_LABELS[-1]="${2:?--label needs NAME}"; ARGS_SHOWN+=" --label '$2'"; shift 2 ;;
    --out) OUT="$(realpath -m "${2:?--out needs FILE}")"; shift 2 ;;
    -h|--help) sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "unknown argument: $1 (see --help)" >&2; exit 2 ;;
  esac
done

COMMANDS="$TMP/commands" ROWS="$TMP/rows"
HEADER='| method | scans | path m | ATE m | loop end m / deg | median step mm | max step mm (index) | steps > 10 cm | drift % | map s / scan |'
RULE='|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|'

shown() { # the command line as the output file shows it: tools by name, data and temporaries by role
  local line="$*"
  line="${line//$BIN\//}"
  line="${line//$DATA/../shared/data}"
  echo "${line//$SCRATCH\//}"
}

run() { # run CMD...: runs and records a command; its stderr stays in $TMP/err
  echo "    $(shown "$@")" >> "$COMMANDS"
  "$@" > /dev/null 2> "$TMP/err"
}

error_of() { # the last line of the failed command's stderr without "tool: error: ", fit for a table cell
  tail -n 1 "$TMP/err" | sed "s/^[a-z_]*: error: //; s#$DATA#../shared/data#g; s#$SCRATCH/##g; s/|/\\\\|/g"
}

failed_row() { # failed_row LABEL WHAT: a row with the reason in place of the figures
  echo "| $1 | $2: $(error_of) | | | | | | | | |" >> "$ROWS"
}

eval_row() { # eval_row LABEL ESTIMATED REFERENCE TIME_CELL: the evaluator's row and the map's time
  local cells
  shown "$BIN/evaluate_sequence" "$2" "$3" >> "$TMP/evaluations"
  if ! cells="$("$BIN/evaluate_sequence" "$2" "$3" --md --name "$1" 2> "$TMP/err" | tail -n 1)"; then
    failed_row "$1" "evaluation failed"
    return
  fi
  echo "$cells $4 |" >> "$ROWS"
}

map_row() { # map_row LABEL SEQ REFERENCE [FLAGS]: maps SEQ, times it, evaluates poses.txt
  local label="$1" seq="$2" ref="$3" out="$SCRATCH/OUT$((++MAP_RUNS))" start end scans
  scans=$(find "$seq" -maxdepth 1 -name 'scan*.pcd' ! -name '*_labels.pcd' | wc -l)
  start=$(date +%s.%N)
  # shellcheck disable=SC2086 # FLAGS are meant to split into words
  if ! run "$BIN/pcl_semantic_map" "$seq" --out "$out" --quiet ${4:-}; then
    failed_row "$label" "map failed"
    return
  fi
  end=$(date +%s.%N)
  eval_row "$label" "$out/poses.txt" "$ref" "$(echo "($end - $start) / $scans" | bc -l | xargs printf '%.2f')"
}

map_rows() { # map_rows SEQ REFERENCE: the defaults' row and one per --map-args
  map_row "pcl_semantic_map (defaults)" "$1" "$2"
  for i in "${!VARIANT_FLAGS[@]}"; do
    map_row "${VARIANT_LABELS[$i]}" "$1" "$2" "${VARIANT_FLAGS[$i]}"
  done
}

measured_block() { # SOURCE.txt's own side-by-side figures, quoted: that line and the ones indented under it
  awk 'function indent() { return match($0, /[^ ]/) - 1 }
       /Measured side by side/ { p = 1; start = indent(); print; next }
       p && indent() <= start { exit }
       p' "$1" | sed 's/^/    /'
}

kiss_icp_row() { # the KISS-ICP figures SOURCE.txt quotes, as a row (not re-run here)
  local text drift steps median ms
  text="$(awk '/KISS-ICP/{p=1} p && /pcl_semantic_map at/{exit} p' "$1" | tr -s ' \n' ' ')"
  drift="$(grep -oP 'drift \K[0-9.]+' <<< "$text" || echo '?')"
  steps="$(grep -q 'no step > 10 cm' <<< "$text" && echo 0 || grep -oP '\K[0-9]+(?= steps > 10 cm)' <<< "$text" || echo '?')"
  median="$(grep -oP 'median step error \K[0-9.]+' <<< "$text" || echo '?')"
  ms="$(grep -oP '[0-9.]+(?= ms a frame)' <<< "$text" || echo '?')"
  [[ "$ms" == '?' ]] || ms="$(printf '%.3f' "$(echo "$ms / 1000" | bc -l)")"
  echo "| KISS-ICP (from SOURCE.txt, not re-run) | 60 | | | | $median | | $steps | $drift | $ms |" >> "$ROWS"
}

section() { # section TITLE SOURCE_TXT: the sequence's commands, table and quoted figures
  echo "## $1"
  echo
  echo "Commands:"
  echo
  cat "$COMMANDS" 2>/dev/null
  sed 's/^/    /' "$TMP/evaluations" 2>/dev/null
  echo
  echo "$HEADER"
  echo "$RULE"
  cat "$ROWS"
  echo
  echo "From \`$(shown "$2")\`:"
  echo
  measured_block "$2"
  echo
  rm -f "$COMMANDS" "$ROWS" "$TMP/evaluations"
}

lidar_walk() {
  local dir="$DATA/lidar_walk_060_119"
  SCRATCH="$TMP/lidar_walk" MAP_RUNS=0
  mkdir "$SCRATCH"
  # pcl_semantic_map reads the folder as it is: scanNNN.pcd, no odometry.txt (reference_balm.txt
  # is not a name it looks for, so nothing of the reference reaches the mapper).
  map_rows "$dir" "$dir/reference_balm.txt"
  kiss_icp_row "$dir/SOURCE.txt"
  section "lidar_walk_060_119 (60 unorganized lidar scans, no odometry; reference: reference_balm.txt)" "$dir/SOURCE.txt"
}

hannover1() {
  SCRATCH="$TMP/hannover1" MAP_RUNS=0
  mkdir "$SCRATCH"
  local dir="$DATA/hannover1_001_065" seq="$SCRATCH/SEQ"
  local ref="$dir/reference_3dtk_graphslam.txt"
  if run "$BIN/pcl_semantic_convert" --format 3dtk "$dir/scans" "$seq"; then
    map_rows "$seq" "$ref"
    eval_row "odometry (converted odometry.txt)" "$seq/odometry.txt" "$ref" "—"
  else
    failed_row "pcl_semantic_map (defaults)" "convert failed"
    echo "| odometry (converted odometry.txt) | no odometry.txt: convert failed | | | | | | | | |" >> "$ROWS"
  fi
  eval_row "3DTK slam6D ICP only (reference_3dtk_icp_only.txt)" "$dir/reference_3dtk_icp_only.txt" "$ref" "—"
  section "hannover1_001_065 (65 3DTK scans with odometry; reference: reference_3dtk_graphslam.txt)" "$dir/SOURCE.txt"
}

commit() { # the checkout's commit, marked when the working tree differs from it
  local hash
  hash="$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  git -C "$ROOT" diff --quiet HEAD 2>/dev/null || hash="$hash + uncommitted changes"
  echo "$hash"
}

wait_for_quiet() { # as the benches' --wait-quiet: other builds share the machine
  local waited=0
  while (($(echo "$(cut -d' ' -f1 /proc/loadavg) >= ${QUIET_LOAD:-2.5}" | bc) && waited < 600)); do
    sleep 10
    waited=$((waited + 10))
  done
}

wait_for_quiet
SCRATCH="$TMP" MAP_RUNS=0 # each sequence has a scratch folder of its own: SEQ, OUT1, OUT2, ...
{
  echo "# Real sequences against the shared references"
  echo
  echo "Command: \`bash docs/bench/run_sequences.sh$ARGS_SHOWN\`"
  echo "at commit $(commit); machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at the start."
  echo
  echo "Poses are matched by order. ATE: RMSE of the positions with both trajectories expressed"
  echo "relative to their first pose (scan 0 left out). Loop end: first⁻¹·last against the"
  echo "reference's. Step i: the relative pose from scan i-1 to scan i, its error against the"
  echo "reference's. Path: the reference's (sum of its steps). Drift: the last pose's position error"
  echo "over the path. map s / scan: wall time of the pcl_semantic_map call over the scans."
  echo "SEQ, OUT1, OUT2, ...: temporary folders."
  echo
  lidar_walk
  hannover1
} > "$TMP/out.md"
mv "$TMP/out.md" "$OUT"
echo "wrote $OUT"
