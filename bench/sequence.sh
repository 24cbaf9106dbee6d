#!/usr/bin/env bash
# The cost of a frame sequence against its dispatches: renders a scene's frames (default: the 36-frame
# head orbit) with each volcast binary given, alternating binaries run by run so the machine's drift
# falls on all alike, and prints per run the wall time, the summed GPU dispatch time, their ratio and
# frames/s; then the medians per binary.
#   bench/sequence.sh [-n RUNS] [-s SCENE] BINARY [BINARY...]
set -euo pipefail
runs=3
scene="$(dirname "$0")/../scenes/head-orbit.json"
while getopts "n:s:" opt; do
    case $opt in
        n) runs=$OPTARG ;;
        s) scene=$OPTARG ;;
        *) exit 2 ;;
    esac
done
shift $((OPTIND - 1))
[ $# -ge 1 ] || set -- "$(dirname "$0")/../build/volcast"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for ((r = 1; r <= runs; r++)); do
    for bin in "$@"; do
        start=$(date +%s.%N)
        "$bin" render -q "$scene" -o "$work/frame_%04d.exr" --stats "$work/stats.jsonl" >/dev/null
        end=$(date +%s.%N)
        python3 - "$bin" "$start" "$end" "$work/stats.jsonl" <<'PY' | tee -a "$work/runs.tsv"
import json, sys
bin, start, end, stats = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
lines = [json.loads(l) for l in open(stats)]
wall = end - start
dispatch = sum(l["dispatch_ms"] for l in lines) / 1000
print(f"{bin}\t{len(lines)} frames\twall {wall:.2f} s\tdispatch {dispatch:.2f} s\t"
      f"wall/dispatch {wall / dispatch:.3f}\t{len(lines) / wall:.2f} frames/s")
PY
        rm -f "$work"/frame_*.exr
    done
done
python3 - "$work/runs.tsv" <<'PY'
import collections, statistics, sys
by = collections.defaultdict(list)
for line in open(sys.argv[1]):
    f = line.rstrip("\n").split("\t")
    by[f[0]].append((float(f[2].split()[1]), float(f[3].split()[1]), float(f[4].split()[1]), float(f[5].split()[0])))
for bin, rows in by.items():
    med = [statistics.median(r[i] for r in rows) for i in range(4)]
    print(f"median {bin}: wall {med[0]:.2f} s, dispatch {med[1]:.2f} s, wall/dispatch {med[2]:.3f}, "
          f"{med[3]:.2f} frames/s ({len(rows)} runs)")
PY
