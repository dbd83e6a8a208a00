#!/usr/bin/env bash
# CI stage (after scripts/sanitize.sh, whose build holds the fuzzers): each libFuzzer target of
# test/fuzz/ runs for a bounded time ($CFR_FUZZ_SECONDS, default 120 s each) from the checked-in
# seed corpus and regression inputs, under AddressSanitizer and UndefinedBehaviorSanitizer. A crash
# fails the stage and leaves its input in build-sanitize/fuzz/<corpus>/crash-*: fix it and add the
# input to test/fuzz/regressions/<corpus>/, which ctest replays in every build.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${CFR_SANITIZE_BUILD_DIR:-$here/build-sanitize}
seconds=${CFR_FUZZ_SECONDS:-120}
# A fixed seed by default, so that a CI run is repeatable; set CFR_FUZZ_SEED=0 for a random one.
seed=${CFR_FUZZ_SEED:-1}
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# Leaks inside GDCM that we cannot fix, each named with its input there.
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$here/test/fuzz/lsan-suppressions.txt}
status=0
# Runs per target with the fixed seed and the seeds in a fixed order: the path CI walks is the same
# on every machine (each bound about 100 s here). CFR_FUZZ_RUNS=-1 lifts the bound for a hunt by hand.
for spec in "cfrPatternFileFuzzer pattern 2000000" "cfrPointsFileFuzzer points 3000000" "itkDicomHeaderFuzzer dicom 35000"; do
  read -r target corpus runs <<<"$spec"
  runs=${CFR_FUZZ_RUNS:-$runs}
  program="$build/bin/$target"
  [ -x "$program" ] || { echo "fuzz: $program is missing; run scripts/sanitize.sh first" >&2; exit 1; }
  work="$build/fuzz/$corpus"
  rm -rf "$work"
  mkdir -p "$work/found"
  echo "fuzz: $target for $runs runs or ${seconds} s from test/fuzz/corpus/$corpus (log: $work/log)"
  # The seeds as a list in byte order: libFuzzer takes a directory's files in the order the file
  # system lists them, so the same seed walked another path on another machine.
  # With the seeds made at build time (test/fuzz/CMakeLists.txt: the DICOM ones in every transfer syntax).
  generated=$(ls -d "$build/test/fuzz/seeds/$corpus" 2>/dev/null || true)
  find "$here/test/fuzz/corpus/$corpus" "$here/test/fuzz/regressions/$corpus" $generated -type f | LC_ALL=C sort | paste -sd, >"$work/seeds"
  # New inputs go to $work/found, never into the checked-in corpus.
  if ! "$program" -max_total_time="$seconds" -runs="$runs" -seed="$seed" -print_final_stats=1 -timeout=20 -rss_limit_mb=2560 \
    -artifact_prefix="$work/" -seed_inputs=@"$work/seeds" "$work/found" >"$work/log" 2>&1; then
    status=1
    tail -n 60 "$work/log"
    echo "fuzz: $target crashed; the input is $(ls "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-* 2>/dev/null | head -1)" >&2
  fi
  # The figures: executions, coverage (edges, features), corpus size.
  grep -E "^#[0-9]+ +DONE" "$work/log" | tail -n 1 || true
  grep -E "^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)" "$work/log" || true
done
exit $status
