#!/usr/bin/env bash
# Configures and builds volcast (Ninja, two jobs): Release in build/, or with --sanitize an
# AddressSanitizer + UndefinedBehaviorSanitizer build of the program and its tests in build-asan/.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = --sanitize ]; then
  # -O1 -g1: what the sanitizers need (line numbers in their reports), in half the compile time of -O2 -g.
  # Only what the sanitizer pass runs (scripts/test.sh): the program, and the unit, reference and golden
  # tests; the end-to-end tests are the Release build's, run against this build's binary, and the fuzz
  # targets' past findings are replayed under the sanitizers by scripts/fuzz.sh.
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DVOLCAST_BUILD_BENCH=OFF -DVOLCAST_GPU_TESTS=OFF \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" >/dev/null
  cmake --build build-asan -j2 --target volcast volcast_unit_tests volcast_reference_tests volcast_golden_tests
  exit
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j2
