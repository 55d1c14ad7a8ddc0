#!/usr/bin/env bash
# Runs the whole test suite: unit and data tests (Release), the live server's load
# and fault tests, the browser test, the same unit and data tests under ASan+UBSan,
# and the bounded fuzzing runs. Installs what it needs first. Every step gates: the
# first failure stops the run with a non-zero exit.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --test
jobs="${JOBS:-$(nproc)}"

echo "== Release build and tests"
scripts/build_web.sh
scripts/build.sh release
ctest --test-dir build/release -j "$jobs" --output-on-failure --timeout 900

echo "== Installed package: a consumer project builds and runs against it (find_package(rescuemap))"
scripts/test_consumer.sh build/release

echo "== Live server: load and fault tests (bounded, loopback only)"
scripts/test_server_load.sh build/release

echo "== Browser viewer tests"
scripts/test_e2e.sh

echo "== ASan + UBSan build (clang) and the same tests under the sanitizers"
scripts/build.sh asan
# Four whole-sequence data tests (hannover1 and bunny mapped end to end) are left
# out here: under ASan they took 122, 80, 79 and 41 s of the 763 s, and the code
# they run (mapper, metascan, ICP, relaxation, dump playback) is the code the
# synthetic mapper tests and the shorter data tests run under the sanitizers too.
# They still run, and gate, in the Release pass above.
asan_skip='^(MapCommand\.HannoverSubsetOutputsAndDumpPlaybackIsBitIdentical'
asan_skip+='|MapperData\.HannoverSubsetMetascanAcceptsEveryScan'
asan_skip+='|MapperData\.BunnyMetascanRelaxedWithinHalfDegree'
asan_skip+='|MapperData\.BunnyMetascanWithinSixTenthsDegreeAndTwoMillimetres'
# Whole simulator runs mapped twice (4 min under ASan); the bag readers run under ASan in test_bag.
asan_skip+='|BagCommand\.SpinningStyleBagMapsLikeTheFilesWithRealStamps|BagCommand\.NoddingScannerBagMapsLikeTheRawLog'
# A simulated run written as three bags and mapped four times with the GICP defaults (286 s under ASan in
# CI); the bag writers and readers run under ASan in test_bag and the other BagCommand tests.
asan_skip+='|BagCommandSimulate\.SimulateWritesBagsThatMapLikeTheRawLog'
# hannover1 000-214 mapped end to end with the default settings and loop closing (about 40 s in Release).
asan_skip+='|EvalCommand\.Hannover214LoopsCloseOnTheRevisits|EvalCommand\.HannoverEveryThirdScanKeepsTheMapGrowingAfterALongStep|EvalCommand\.HannoverEveryFourthScanCrossesAShortfallByTheBridge'
# hannover1 000-065 mapped twice with the adaptive defaults (79 s under ASan); its CPU-time bound is a
# Release figure. The mapper code it runs is in the synthetic mapper tests under the sanitizers too.
asan_skip+='|AdaptiveData\.HannoverPrefixWithDefaultsIsAsConsistentAsPairwiseAndTheProfile'
# Three simulated laps mapped twice, with and without loop closing (about 40 s in Release).
asan_skip+='|MapperSimLaps\.LoopClosingPullsThreeLapsOfDriftBackOntoTheRevisits)$'
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/asan -j "$jobs" --output-on-failure --timeout 900 -E "$asan_skip"

echo "== Bounded fuzzing of every parser (FUZZ_SECONDS per target, default 30, two at a time)"
FUZZ_SECONDS="${FUZZ_SECONDS:-30}" timeout 900 scripts/fuzz.sh

echo "== All test steps passed"
