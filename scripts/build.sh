#!/usr/bin/env bash
# Configures and builds volcast (Ninja, two jobs): Release in build/, or with --sanitize an
# AddressSanitizer + UndefinedBehaviorSanitizer build of the program and its tests in build-asan/.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = --sanitize ]; then
  # -O1 -g1: what the sanitizers need (line numbers in their reports), in half the compile time of -O2 -g;
  # no benchmarks and no GPU or hard-case tests, which the sanitizer passes do not run.
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DVOLCAST_BUILD_BENCH=OFF -DVOLCAST_GPU_TESTS=OFF \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" >/dev/null
  cmake --build build-asan -j2
  exit
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j2
