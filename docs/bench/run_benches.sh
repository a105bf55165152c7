#!/usr/bin/env bash
# Re-runs every benchmark whose numbers the README quotes, writing docs/bench/*.md / .json / .dat,
# and redraws the pictures (gnuplot; Debian: apt-get install gnuplot-nox).
# Usage, from anywhere:  bash docs/bench/run_benches.sh [BUILD_DIR]   (default: build)
# Each bench first waits (up to 10 min) for the 1-minute load average to fall below QUIET_LOAD
# (default 2.5) and prints the load average it ran under; each .md starts with its command.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="$(cd "${1:-$ROOT/build}" && pwd)/bin"
QUIET="${QUIET_LOAD:-2.5}"
cd "$ROOT/docs/bench"
"$BIN/bench_registration" --wait-quiet "$QUIET" --repeat 3 --method-budget 20 --md registration.md \
  --json registration.json --dat registration.dat >/dev/null
"$BIN/bench_registration" --wait-quiet "$QUIET" --plane-sweep --repeat 3 --md registration_plane_sweep.md >/dev/null
"$BIN/bench_real_pairs" --wait-quiet "$QUIET" --md real_pairs.md --json real_pairs.json >/dev/null
"$BIN/bench_kdtree" --wait-quiet "$QUIET" --md kdtree.md >/dev/null
"$BIN/bench_scaling" --md scaling.md >/dev/null
{ echo "Command: \`bench_classifier --scans 3\`"; echo; "$BIN/bench_classifier" --scans 3; } > classifier.md
for robot in kurt3d wheeled compact; do # 8 scans: the self-hit region is learned from them (>= 6)
  { echo "Command: \`bench_classifier --scans 8 --robot $robot\`"; echo; "$BIN/bench_classifier" --scans 8 --robot "$robot"; } \
    > "classifier_$robot.md"
done
gnuplot plot_registration.gp
echo "outputs in $ROOT/docs/bench"
