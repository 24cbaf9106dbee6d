#!/usr/bin/env bash
# Speed against error of DVR's ways of marching (steps 4 .. 0.25 x post / pre-integrated x fast / exact
# reconstruction) on the head, the lit and cut demo, and a narrow TF spike, against the CPU reference.
# Writes out/bench/speed-error.csv, a Markdown table (speed-error.md) and a log-log plot of frame time
# against RGBA RMSE (speed-error.png; matplotlib from PyPI in bench/.venv, which this script creates).
#   bench/speed-error.sh [--size N] [--frames N]      (build first: scripts/build.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
out=out/bench
mkdir -p "$out"
build/bench/volcast_speed_error "$@" | tee "$out/speed-error.csv.tmp"
mv "$out/speed-error.csv.tmp" "$out/speed-error.csv"
if [ ! -x bench/.venv/bin/python ]; then
    python3 -m venv bench/.venv
    bench/.venv/bin/pip install -q matplotlib==3.8.4
fi
bench/.venv/bin/python - "$out" <<'PY'
import csv, sys, collections
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
out = sys.argv[1]
rows = list(csv.DictReader(open(f"{out}/speed-error.csv")))
by_scene = collections.OrderedDict()
for r in rows:
    by_scene.setdefault(r["scene"], []).append(r)
with open(f"{out}/speed-error.md", "w") as md:
    for scene, rs in by_scene.items():
        md.write(f"\n### {scene}\n\n| classification | reconstruction | step | ms | RGBA RMSE | max |\n|---|---|---|---|---|---|\n")
        for r in rs:
            md.write(f"| {r['classification']} | {r['reconstruction']} | {r['step']} | {r['ms']} | {r['rmse']} | {r['max']} |\n")
fig, axes = plt.subplots(1, len(by_scene), figsize=(5 * len(by_scene), 4.2), squeeze=False)
for ax, (scene, rs) in zip(axes[0], by_scene.items()):
    series = collections.OrderedDict()
    for r in rs:
        series.setdefault((r["classification"], r["reconstruction"]), []).append(r)
    for (c, rec), pts in series.items():
        ax.loglog([float(p["ms"]) for p in pts], [float(p["rmse"]) for p in pts], "o-" if rec == "fast" else "s--",
                  label=f"{c}, {rec}")
        for p in pts:
            ax.annotate(p["step"], (float(p["ms"]), float(p["rmse"])), fontsize=7, alpha=0.7)
    ax.set_title(scene)
    ax.set_xlabel("ms per frame (dispatch, median)")
    ax.set_ylabel("RGBA RMSE against the exact integral")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(f"{out}/speed-error.png", dpi=110)
print(f"wrote {out}/speed-error.md and {out}/speed-error.png")
PY
