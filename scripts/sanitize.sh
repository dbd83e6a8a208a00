#!/usr/bin/env bash
# CI stage: the library, tools and tests built with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer (every report fatal: -fno-sanitize-recover=undefined) into
# build-sanitize/ (or $CFR_SANITIZE_BUILD_DIR), and the ctest run under them (but the heavy label). The same build
# holds the libFuzzer targets of test/fuzz/ (scripts/fuzz.sh runs them), so one build serves both
# stages. -O2 -g without NDEBUG: assertions stay on.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${CFR_SANITIZE_BUILD_DIR:-$here/build-sanitize}
bash "$here/scripts/setup.sh" clang-14 libclang-rt-14-dev
mkdir -p "$build"

# Debian's ITK generated its compiler detection for g++ only ("Unsupported compiler" for clang).
# Clang gets that header with every C++ feature it lists switched on (clang 14 has them all),
# included ahead of ITK's own, whose include guard then skips it.
itk=$(ls -d /usr/include/ITK-5.* | head -n 1)
compat="$build/itk_compiler_detection_clang.h"
features=$(grep -o 'define ITK_COMPILER_CXX_[A-Z0-9_]* 1' "$itk/compilers/ITK_COMPILER_INFO_GNU_CXX.h" | sort -u | sed 's/^/#    /')
awk -v features="$features" '/# *error Unsupported compiler/ { print features; next } { print }' \
  "$itk/itk_compiler_detection.h" >"$compat"

sanitizers="-fsanitize=address,undefined -fno-sanitize-recover=undefined"
flags="-fno-omit-frame-pointer $sanitizers"
echo "sanitize: configuring and building into $build (log: $build/build.log)"
{
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="-include $compat $flags" \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g" \
    -DCMAKE_EXE_LINKER_FLAGS="$sanitizers" -DCMAKE_SHARED_LINKER_FLAGS="$sanitizers" \
    -DCFR_BUILD_BENCHMARKS=OFF -DCFR_BUILD_EXAMPLES=OFF -DCFR_BUILD_FUZZERS=ON &&
    cmake --build "$build" -j"$(nproc)"
} >"$build/build.log" 2>&1 || { tail -n 60 "$build/build.log" >&2; echo "sanitize: the build failed (log above)" >&2; exit 1; }
cd "$build"
# Leaks count too; the reports name the stack of each fault.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$here/test/fuzz/lsan-suppressions.txt}
# A test that hangs fails after 20 minutes instead of the run.
# The CLI tests labelled "heavy" (400-slice Leksell phantoms, many-blob frameless volumes: minutes
# of CPU each, 10-20x that here) and their core counterpart for frameless stacks (31 s with gcc,
# 600 s here) run in test.sh's build only; the code they drive runs here through lighter tests.
heavy_core='^Search\.FramelessStacksOfManyBlobsAreNoFrameWithinTheBudget$'
echo "sanitize: the ctest but the tests labelled heavy ($(ctest -N -L heavy | grep -c 'Test *#') of them) and $heavy_core, under AddressSanitizer and UndefinedBehaviorSanitizer"
ctest --output-on-failure -j"$(nproc)" --timeout 1200 -LE heavy -E "$heavy_core"
