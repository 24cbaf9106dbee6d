#!/usr/bin/env bash
# Installs, builds and runs every test (unit, CPU reference, GPU under the validation layer, end-to-end).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
# The Slurm end-to-end test renders through a real single-node cluster on this machine.
scripts/slurm/local-cluster.sh start
ctest --test-dir build --output-on-failure -j2
