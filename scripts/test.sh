#!/usr/bin/env bash
# Installs, builds and runs every test (unit, CPU reference, GPU under the validation layer, end-to-end).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
ctest --test-dir build --output-on-failure -j2
