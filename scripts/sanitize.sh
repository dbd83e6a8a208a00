#!/usr/bin/env bash
# CI stage: the library, tools and tests built with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer (every report fatal: -fno-sanitize-recover=undefined) into
# build-sanitize/ (or $CFR_SANITIZE_BUILD_DIR), and the whole ctest run under them. The same build
# holds the libFuzzer targets of test/fuzz/ (scripts/fuzz.sh runs them): everything is compiled
# with libFuzzer's coverage instrumentation, so one build serves both stages.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${CFR_SANITIZE_BUILD_DIR:-$here/build-sanitize}
bash "$here/scripts/setup.sh"
sanitizers="-fsanitize=address,undefined -fno-sanitize-recover=undefined"
flags="-O1 -g -fno-omit-frame-pointer $sanitizers -fsanitize=fuzzer-no-link"
mkdir -p "$build"
echo "sanitize: configuring and building into $build (log: $build/build.log)"
{
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="$flags" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$sanitizers" -DCMAKE_SHARED_LINKER_FLAGS="$sanitizers" \
    -DCFR_BUILD_BENCHMARKS=OFF -DCFR_BUILD_EXAMPLES=OFF -DCFR_BUILD_FUZZERS=ON &&
    cmake --build "$build" -j"$(nproc)"
} >"$build/build.log" 2>&1 || { tail -n 60 "$build/build.log" >&2; echo "sanitize: the build failed (log above)" >&2; exit 1; }
cd "$build"
# Leaks count too; the reports name the stack of each fault.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
echo "sanitize: the whole ctest under AddressSanitizer and UndefinedBehaviorSanitizer"
ctest --output-on-failure -j"$(nproc)"
