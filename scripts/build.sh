#!/usr/bin/env bash
# Configures and builds volcast (Ninja, two jobs): Release in build/, or with --sanitize [TARGET...] an
# AddressSanitizer + UndefinedBehaviorSanitizer build of the program, its tests and the fuzz targets in
# build-asan/.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = --sanitize ]; then
  shift
  # One sanitized build serves the sanitizer pass and the fuzzing (scripts/fuzz.sh): clang, whose
  # -fsanitize=fuzzer-no-link instruments everything for libFuzzer as well; a second build of the same
  # sources for the fuzz targets alone cost the CI run 95 s of its two cores.
  # -O1 -g1: what the sanitizers need (line numbers in their reports), in half the compile time of -O2 -g.
  # By default only what the sanitizer pass runs (scripts/test.sh): the program, the unit, reference and
  # golden tests and the fuzz targets; the end-to-end tests are the Release build's, run against this
  # build's binary. With TARGET arguments, those alone (scripts/fuzz.sh builds its targets so).
  targets=("$@")
  [ ${#targets[@]} -gt 0 ] || targets=(volcast volcast_unit_tests volcast_reference_tests volcast_golden_tests
    volcast_fuzz_{scene,override,frame_pattern,nifti,volume_file,vdb_file,transfer_function})
  # A build-asan/ configured by another compiler (gcc, before this build was clang's) cannot be switched.
  if [ -f build-asan/CMakeCache.txt ] && ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++-14$' build-asan/CMakeCache.txt; then
    rm -rf build-asan
  fi
  CC=clang-14 CXX=clang++-14 cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DVOLCAST_BUILD_BENCH=OFF -DVOLCAST_GPU_TESTS=OFF -DVOLCAST_FUZZ=ON \
    -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" >/dev/null
  cmake --build build-asan -j2 --target "${targets[@]}"
  exit
fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j2
