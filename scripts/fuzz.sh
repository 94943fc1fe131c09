#!/usr/bin/env bash
# Builds btfkit's libFuzzer harnesses (fuzz/) with Debian's clang, AddressSanitizer and
# UndefinedBehaviorSanitizer in their own build folder (build-fuzz/), and runs each for
# SECONDS (default 60). Inputs that crash, hang or run out of memory are kept in
# fuzz/regressions/<harness>/, which the normal test suite replays (ctest -R fuzz_regressions).
#   scripts/fuzz.sh [SECONDS] [HARNESS...]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
harnesses=("$@")
[ ${#harnesses[@]} -gt 0 ] || harnesses=(rig_yaml sampling_yaml schedule_yaml surface_yaml
                                       dataset_manifest journal ttex image grbl_line)

if ! command -v clang++ >/dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  echo "fuzz: installing clang and its sanitizer runtimes"
  [ "$(id -u)" -eq 0 ] && SUDO= || SUDO=sudo
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends clang libclang-rt-dev
fi

build=build-fuzz
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$flags" "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" \
  -DBTF_FUZZ=ON -DBTF_BUILD_TESTS=OFF -DBTF_BUILD_BENCH=OFF -DBTF_BUILD_PYTHON=OFF \
  "${launcher[@]}" >/dev/null
ninja -C "$build" -j"${FUZZ_JOBS:-2}" "${harnesses[@]/#/fuzz_}"

export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Leaks are not findings here: OpenImageIO keeps per-thread error strings and caches for the
# process' lifetime, which LeakSanitizer would report at every exit.
export ASAN_OPTIONS=detect_leaks=0
findings=0
for h in "${harnesses[@]}"; do
  seeds=fuzz/corpus/$h regressions=fuzz/regressions/$h work=$build/corpus/$h
  mkdir -p "$work" "$regressions"
  before=$(ls "$regressions" | wc -l)
  echo "fuzz: $h for ${seconds}s"
  set +e
  "$build/fuzz/fuzz_$h" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -malloc_limit_mb=2048 -detect_leaks=0 -print_final_stats=1 \
    -artifact_prefix="$regressions/" "$work" "$seeds" "$regressions" >"$build/fuzz-$h.log" 2>&1
  rc=$?
  set -e
  after=$(ls "$regressions" | wc -l)
  stats=$(grep -E "stat::number_of_executed_units" "$build/fuzz-$h.log" | awk '{print $2}')
  if [ "$rc" -ne 0 ] || [ "$after" -ne "$before" ]; then
    findings=$((findings + 1))
    echo "fuzz: $h: FINDING (exit $rc; $((after - before)) new input(s) in $regressions; log $build/fuzz-$h.log)"
    grep -m3 -E "ERROR: |runtime error|Timeout|out-of-memory|uncaught|deadly" "$build/fuzz-$h.log" || true
  else
    echo "fuzz: $h: no finding in ${stats:-?} runs"
  fi
done
echo "fuzz: $findings harness(es) with findings"
[ "$findings" -eq 0 ]
