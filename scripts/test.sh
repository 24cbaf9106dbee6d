#!/usr/bin/env bash
# Installs, builds and runs every test (unit, CPU reference, GPU under the validation layer, hard cases,
# end-to-end), then fuzzes the parsers and loaders for 15 s each (scripts/fuzz.sh).
#   scripts/test.sh              the tests on the Release build
#   scripts/test.sh --sanitize   then the unit, reference, golden and end-to-end tests again on an
#                                AddressSanitizer + UndefinedBehaviorSanitizer build of the program
#                                (build-asan/, clang; the end-to-end tests run against its binary), the
#                                build the fuzzing uses too
# CI (CI=true) always adds the sanitizer pass.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=${CI:+1}
for arg in "$@"; do
  case "$arg" in
    --sanitize) sanitize=1 ;;
    *) echo "test.sh: unknown argument $arg (usage: scripts/test.sh [--sanitize])" >&2; exit 2 ;;
  esac
done
scripts/install-deps.sh
scripts/build.sh
# The Slurm end-to-end test renders through a real single-node cluster on this machine.
scripts/slurm/local-cluster.sh start
ctest --test-dir build --output-on-failure -j2
if [ -n "$sanitize" ]; then
  scripts/build.sh --sanitize
  # Any error stops the test that met it. Leaks are checked where only our code allocates (unit and
  # reference tests); the end-to-end runs load the Vulkan driver and the validation layer, whose
  # allocations outlive their unloading at exit and show as leaks in no module LeakSanitizer can name.
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  # Each suite in one process: a process per test spent 69 s of the pass starting the sanitized runtime,
  # against 9 s for the three suites' own work.
  for suite in volcast_unit_tests volcast_reference_tests volcast_golden_tests; do
    ASAN_OPTIONS=abort_on_error=1:detect_leaks=1 "build-asan/tests/$suite" --gtest_brief=1
  done
  # Seven end-to-end tests are left to the Release pass: their time is many frames through host paths the
  # others cover (every named view, every preset, the one-line render in every mode, the scene command's
  # renders, orbit shards, the Slurm array, a sequence whose volume file goes away), 68 + 75 s of the
  # sanitizer pass's 380.
  heavy='^Cli\.(NamedViewsEqualScenesWithTheEquivalentExplicitCamera|EveryPresetShowsSomethingOnItsKindOfData|OneLineRenderFramesTheWholeHeadInEveryMode|SceneCommandPrintsTheSceneTheOneLineRenderUses|OrbitSequencesRenderEveryFrameAndShardsMatchOneRun|SlurmJobArrayFramesEqualOneProcessBitForBit|AVolumeRemovedOrTruncatedMidSequenceDoesNotMatter)$'
  # The end-to-end tests are the Release build's, run against the sanitized binary. They must run the
  # binary VOLCAST_TEST_CLI names, or this pass would check the Release one again: with /bin/false one fails.
  if VOLCAST_TEST_CLI=/bin/false build/tests/volcast_e2e_tests --gtest_filter=Cli.MalformedJsonNamesLineAndColumn \
      >/dev/null 2>&1; then
    echo "test.sh: the end-to-end tests ignore VOLCAST_TEST_CLI" >&2
    exit 1
  fi
  VOLCAST_TEST_CLI="$PWD/build-asan/volcast" ASAN_OPTIONS=abort_on_error=1:detect_leaks=0 \
    ctest --test-dir build --output-on-failure -j2 -L e2e -E "$heavy"
fi
# Every parser and loader under libFuzzer for a bounded time (the sanitized build's targets, built by the
# pass above or here); any finding fails the run.
scripts/fuzz.sh 15
