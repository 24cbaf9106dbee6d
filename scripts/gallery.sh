#!/usr/bin/env bash
# The README's gallery: one 256x256 PNG per bundled scene (frame 0 of an animation) into docs/gallery/,
# rendered by the volcast built in build/. Run after a change that alters what a scene shows.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
volcast="${VOLCAST:-$root/build/volcast}"
out="$root/docs/gallery"
mkdir -p "$out"
for scene in "$root"/scenes/*.json; do
    name="$(basename "$scene" .json)"
    [[ "$name" == head ]] && continue  # the demo picture, at its own size
    "$volcast" render -q "$scene" --frames 0 -o "$out/$name.png" --set render.width=256 render.height=256 \
        --unset render.aovs 2>/dev/null ||
        "$volcast" render -q "$scene" --frames 0 -o "$out/$name.png" --set render.width=256 render.height=256
done
