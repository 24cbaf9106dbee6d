#!/usr/bin/env bash
# A sparse OpenVDB grid (a fog of balls, about 2% of a 1024^3 box active) written by OpenVDB itself,
# described and rendered: what its bricks take on the device against what the box would take dense, the
# frame's time, and the whole process's time and peak memory (three runs). Writes out/bench/sparse-vdb.txt.
#   bench/sparse-vdb.sh [EDGE] [FRACTION]      (build first: scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/bench
mkdir -p "$out"
edge=${1:-1024}
fraction=${2:-0.02}
grid="$out/sparse-$edge.vdb"
scene="$out/sparse-$edge.json"
build/bench/volcast_make_sparse_vdb "$grid" "$edge" "$fraction" | tee "$out/sparse-vdb.txt.tmp"
cat > "$scene" <<JSON
{"volume": {"file": "sparse-$edge.vdb"},
 "transfer_function": {"points": [[0, 0, 0, 0, 0], [0.2, 0.9, 0.5, 0.2, 0.02], [0.7, 1, 0.9, 0.6, 0.3],
                                  [1, 1, 1, 1, 0.8]], "opacity_unit": 8},
 "camera": {"frame": "auto", "view": "iso"}, "render": {"width": 512, "height": 512},
 "output": {"path": "sparse-$edge.png"}}
JSON
build/volcast info "$grid" | head -4 | tee -a "$out/sparse-vdb.txt.tmp"
for run in 1 2 3; do
    /usr/bin/time -f "run $run: %e s in all, peak RSS %M KiB" build/volcast render -v "$scene" 2>&1 |
        grep -E "volume on the device|rendered|run $run" | tee -a "$out/sparse-vdb.txt.tmp"
done
mv "$out/sparse-vdb.txt.tmp" "$out/sparse-vdb.txt"
