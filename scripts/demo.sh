#!/usr/bin/env bash
# The main job from a fresh Debian 12 machine: install, build, render the bundled demo (the Colin27 head).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
image=$(build/volcast render scenes/head.json)
build/volcast render -q scenes/head.json -o out/head.png >/dev/null
echo "volcast: demo rendered to $(realpath "$image") and $(realpath out/head.png)"
