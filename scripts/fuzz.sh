#!/usr/bin/env bash
# Fuzzes every parser and loader with libFuzzer (clang, AddressSanitizer + UndefinedBehaviorSanitizer):
# the scene parser, --set overrides, the output-name, --frames and --shard parsers, the NIfTI loader, the
# volume registry with the raw loader, the OpenVDB loader, and the transfer-function tables (tests/fuzz/*.cpp).
#   scripts/fuzz.sh [SECONDS]   each target for SECONDS (default 30), two at a time; exit 1 on a finding
# Each starts from its seed corpus (tests/fuzz/corpus/<target>, plus scenes/ for the scene parser and the
# target's past findings in tests/fuzz/regressions/<target>). A finding is saved under
# build-asan/fuzz/findings/; copy it into tests/fuzz/regressions/<target>/ with the fix, and ctest replays it
# from then on (fuzz.replay.<target>).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
targets=(scene override frame_pattern nifti volume_file vdb_file transfer_function)

# The sanitized build (scripts/build.sh --sanitize: clang, fuzzer-no-link, AddressSanitizer and
# UndefinedBehaviorSanitizer on everything) holds the targets; its log is shown only when it fails.
build_log=$(mktemp)
trap 'rm -f "$build_log"' EXIT
if ! scripts/build.sh --sanitize "${targets[@]/#/volcast_fuzz_}" >"$build_log" 2>&1; then
  cat "$build_log"
  exit 1
fi

mkdir -p build-asan/fuzz/findings
export ASAN_OPTIONS=abort_on_error=1:detect_leaks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
run_target() {
  local t=$1 work=build-asan/fuzz/corpus/$1 log=build-asan/fuzz/$1.log
  mkdir -p "$work"
  local seeds=(tests/fuzz/corpus/"$t")
  [ -d tests/fuzz/regressions/"$t" ] && seeds+=(tests/fuzz/regressions/"$t")
  [ "$t" = scene ] && seeds+=(scenes)
  # -timeout: one input taking 10 s is a hang; -rss_limit_mb: an input that makes a loader allocate past
  # what it declares is a finding too.
  if build-asan/tests/fuzz/volcast_fuzz_"$t" "$work" "${seeds[@]}" -max_total_time="$seconds" -timeout=10 \
      -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 -artifact_prefix=build-asan/fuzz/findings/"$t"- \
      >"$log" 2>&1; then
    local runs corpus
    # The last count is the fuzzer's own: a loader's forked children print theirs when they die.
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    corpus=$(find "$work" -type f | wc -l)
    echo "fuzz $t: $runs executions in ${seconds}s, corpus $corpus inputs, no finding"
  else
    echo "fuzz $t: FINDING (log: $log)"
    grep -E "ERROR|fuzz:|SUMMARY|Test unit written" "$log" | head -20
    return 1
  fi
}
failed=0
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  pids=()
  for t in "${targets[@]:i:2}"; do
    run_target "$t" & pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p" || failed=1; done
done
exit $failed
