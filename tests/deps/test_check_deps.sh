#!/usr/bin/env bash
# The install list is complete, and the check that says so can fail: on the real list it passes; on
# lists that each lack one needed package (a tool CMake's package config insists on, the shader compiler,
# a test's command) it fails, exit 1, naming that package.
#   test_check_deps.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
source_dir=$1 build_dir=$2
check="$source_dir/scripts/check-deps.sh"
real="$source_dir/scripts/debian-packages.txt"
fixtures=$(mktemp -d)
trap 'rm -rf "$fixtures"' EXIT
failures=0

if ! output=$("$check" --packages "$real" --build "$build_dir" 2>&1); then
  echo "FAIL: the real install list is incomplete:"; echo "$output"; failures=$((failures + 1))
else
  echo "ok: $output"
fi

for package in openimageio-tools glslang-tools parallel; do
  fixture="$fixtures/without-$package.txt"
  grep -vx "$package" "$real" > "$fixture"
  output=$("$check" --packages "$fixture" --build "$build_dir" 2>&1)
  code=$?
  if [ $code -ne 1 ] || ! grep -q "package $package is missing" <<<"$output"; then
    echo "FAIL: a list without $package gave exit $code and did not name it:"; echo "$output"
    failures=$((failures + 1))
  else
    echo "ok: without $package: $(grep "package $package" <<<"$output")"
  fi
done
[ $failures -eq 0 ]
