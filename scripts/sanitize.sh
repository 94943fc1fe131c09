#!/usr/bin/env bash
# Builds the whole project with AddressSanitizer + UndefinedBehaviorSanitizer
# (-fsanitize=address,undefined -fno-sanitize-recover=all) in its own folder (build-asan/ by
# default, ccache when installed) and runs the whole test suite under them: any memory error,
# leak or undefined behaviour fails the test that hit it.
#
#   bash scripts/sanitize.sh             # configure, build, run every test
#   BTF_SANITIZE_BUILD=/tmp/asan JOBS=2 bash scripts/sanitize.sh
#   bash scripts/sanitize.sh -R rig_tests  # extra arguments go to ctest (a subset)
#
# The Python tests load the instrumented module into Debian's (uninstrumented) python3, so
# they run in a second pass with the sanitizer runtimes preloaded and leak checking off (the
# interpreter itself does not free everything at exit).
set -euo pipefail
cd "$(dirname "$0")/.."

build=${BTF_SANITIZE_BUILD:-build-asan}
jobs=${JOBS:-$(nproc)}
sanitize="-fsanitize=address,undefined -fno-sanitize-recover=all"
# -O1 keeps the build and the suite fast enough; frame pointers give whole stack traces.
cflags="$sanitize -fno-omit-frame-pointer -O1 -g1 -DNDEBUG"

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi

# Warnings are not errors here: the sanitizers make GCC's flow analysis see (false) things.
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=None -DBTF_WERROR=OFF -DBTF_TEST_TIMEOUT_SCALE=4 \
  -DCMAKE_CXX_FLAGS="$cflags" -DCMAKE_C_FLAGS="$cflags" \
  -DCMAKE_EXE_LINKER_FLAGS="$sanitize" -DCMAKE_SHARED_LINKER_FLAGS="$sanitize" \
  -DCMAKE_MODULE_LINKER_FLAGS="$sanitize" "${launcher[@]}" >/dev/null
cmake --build "$build" -j"$jobs"

common_asan="strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# Tests that bound memory use the sanitizer's own limits then (tests/bad_input_test.sh) or
# allow for its quarantine of freed blocks (tests/rig_link_test.cpp).
export BTF_SANITIZED=1
# The consumer-package test builds a program against the installed (instrumented) libraries.
export CXXFLAGS="$sanitize" LDFLAGS="$sanitize"

start=$(date +%s)
status=0
# First pass: every test but the Python and MPI ones, with leak checking.
ASAN_OPTIONS="detect_leaks=1:$common_asan" \
  ctest --test-dir "$build" -j"$jobs" --timeout 1200 --output-on-failure -E '^python:|mpirun' "$@" ||
  status=$?
# The MPI tests: OpenMPI does not free everything at MPI_Finalize (its plugins are unloaded
# by then, so their stacks cannot be suppressed by name): leak checking off, the rest on.
if [ $# -eq 0 ]; then
  ASAN_OPTIONS="detect_leaks=0:$common_asan" \
    ctest --test-dir "$build" -j"$jobs" --timeout 1200 --output-on-failure -R mpirun ||
    status=$?
fi
# Last pass: the Python tests, the runtimes preloaded into the interpreter.
if [ $# -eq 0 ] && ctest --test-dir "$build" -N -R '^python:' | grep -q 'Total Tests: [1-9]'; then
  preload="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libubsan.so)"
  LD_PRELOAD="$preload" ASAN_OPTIONS="detect_leaks=0:$common_asan" \
    ctest --test-dir "$build" -j"$jobs" --timeout 1200 --output-on-failure -R '^python:' ||
    status=$?
fi
echo "sanitize: suite finished in $(($(date +%s) - start)) s (exit $status)"
exit $status
