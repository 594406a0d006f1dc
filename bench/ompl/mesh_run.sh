#!/bin/bash
# hrrtc's BiRRT and OMPL RRTConnect + FCL side by side on the mesh scenes,
# seeds 1..N (default 10), one process per run, alternating planners per
# seed so that load changes hit both alike; then FCL's checks per second on
# the configurations `cargo bench -p hrrtc-core --bench core -- meshes`
# wrote, and python-fcl's re-check of every path (raw and shortcut for
# hrrtc, OMPL's as returned) at a tenth of the step. JSON lines on stdout.
#   bench/ompl/mesh_run.sh [N] [LIMIT_S] [SCENES...]   (from the repository root)
set -e
N=${1:-10}; LIMIT=${2:-60}; shift 2 || shift $#
SCENES=${*:-peg_in_hole ring_puzzle}
B=${BUILD_DIR:-/tmp/ompl-build}
OUT=${OUT_DIR:-target/mesh-run}
PY=${HRRTC_PYTHON:-target/pyenv/bin/python}
mkdir -p "$OUT"
cmake -S bench/ompl -B "$B" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$B" -j2 >/dev/null
cargo build --release 2>/dev/null
echo "# $(date -u +%FT%TZ) $(uptime)"
for s in $SCENES; do
  ARGS=$(python3 bench/ompl/scene_args.py scenes/$s.toml)
  for seed in $(seq 1 "$N"); do
    ./target/release/hrrtc plan --scene scenes/$s.toml --seed $seed --time-limit "$LIMIT" --json \
      --output "$OUT/$s-hrrtc-$seed.json" --raw-output "$OUT/$s-hrrtc-$seed-raw.json" || true
    "$B/mesh_rrtconnect" $ARGS --seed $seed --time-limit "$LIMIT" --path-out "$OUT/$s-ompl-$seed.json"
  done
  echo "# $(date -u +%FT%TZ) $(uptime)"
  for k in uniform route; do
    f=target/mesh-configs/$s-$k.txt
    [ -f "$f" ] && "$B/mesh_rrtconnect" $ARGS --checks "$f"
  done
  ls "$OUT"/$s-*.json >/dev/null 2>&1 && "$PY" tests/fcl_recheck.py scenes/$s.toml "$OUT"/$s-*.json
done
echo "# $(date -u +%FT%TZ) $(uptime)"
