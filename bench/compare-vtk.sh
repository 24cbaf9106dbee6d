#!/usr/bin/env bash
# volcast against VTK's fixed-point CPU and GPU volume mappers, time against error on the same machine:
# the suite scenes of bench/compare/, each against the CPU reference's exact image (bench/compare_vtk.py
# says how VTK is set up to render the same contract). VTK, numpy, matplotlib and OpenEXR come from PyPI
# into bench/.venv-vtk, which this script creates; VTK renders offscreen through OSMesa (Debian
# libosmesa6), no X server.
#   bench/compare-vtk.sh [--quick] [--scene NAME]... [--frames N] [--sweeps N]    (build first)
# Writes out/bench/compare-vtk/compare-vtk.{md,csv,png}; references are cached there by scene text.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x build/volcast ] || [ ! -x build/bench/volcast_reference_image ]; then
    echo "compare-vtk: build first (scripts/build.sh)" >&2
    exit 2
fi
if ! ldconfig -p | grep libOSMesa > /dev/null; then   # not -q: an early exit would fail ldconfig (pipefail)
    echo "compare-vtk: VTK renders offscreen through OSMesa: apt-get install libosmesa6" >&2
    exit 2
fi
venv=bench/.venv-vtk
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import vtk, OpenEXR, matplotlib" 2> /dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q vtk==9.7.2 numpy==2.4.6 matplotlib==3.8.4 OpenEXR==3.5.3
fi
exec "$venv/bin/python" bench/compare_vtk.py "$@"
