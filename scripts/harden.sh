#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Hardening checks, three instrumented builds with clang-14 (scripts/setup.sh
# installs it), each only what it runs (no benchmarks, no add-on staging):
#   asan  build/asan, AddressSanitizer + UndefinedBehaviorSanitizer: the C++
#         tests (ctest -L cpp, the fuzz corpora's replay tests among them);
#   tsan  build/tsan, ThreadSanitizer: the tests of the threaded paths (the
#         pool, deform on several threads, COR centers, automatic weights,
#         handles used from several threads);
#   fuzz  build/fuzz, libFuzzer + ASan + UBSan: every fuzz target for
#         SKINKIT_FUZZ_SECONDS (default 20), from a scratch copy of its
#         corpus and regressions (tests/fuzz stays as it is; a crash input is
#         kept in build/fuzz/artifacts/ to add to tests/fuzz/regressions/).
# Prints a summary per part; exits non-zero if any part failed.
# usage: scripts/harden.sh [asan] [tsan] [fuzz]    (default: all three)
# environment: SKINKIT_FUZZ_SECONDS (20), SKINKIT_HARDEN_JOBS (2: build jobs,
#              and fuzz targets run at once), SKINKIT_CXX (clang++-14)
set -uo pipefail
cd "$(dirname "$0")/.."

parts=("$@")
[ ${#parts[@]} -eq 0 ] && parts=(asan tsan fuzz)
jobs=${SKINKIT_HARDEN_JOBS:-2}
seconds=${SKINKIT_FUZZ_SECONDS:-20}
cxx=${SKINKIT_CXX:-clang++-14}
if ! command -v "$cxx" > /dev/null; then
  echo "harden: $cxx not found (scripts/setup.sh installs clang-14 and libclang-rt-14-dev)"
  exit 1
fi

# Debug: assertions on (Eigen's, glm's); the sanitizer flags add -O1 -g.
common=(-DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER="$cxx" -DSKINKIT_BUILD_BENCHMARKS=OFF
        -DSKINKIT_STAGE_ADDON=OFF)
# Every report is fatal and names its stack; huge allocations fail as
# std::bad_alloc (the library's OUT_OF_MEMORY), as they would unsanitized.
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:allocator_may_return_null=1"
ASAN_OPTIONS+=":strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"

summary=()
failed=0
passed=0

# configure DIR LOG CMAKE_ARGS...
configure() {
  local dir=$1 log=$2
  shift 2
  mkdir -p "$dir"
  if ! cmake -S . -B "$dir" "${common[@]}" "$@" > "$log" 2>&1; then
    tail -n 30 "$log"
    return 1
  fi
}

# build DIR LOG [TARGETS...] (none: the default ones)
build() {
  local dir=$1 log=$2
  shift 2
  local cmd=(cmake --build "$dir" -j"$jobs")
  [ $# -gt 0 ] && cmd+=(--target "$@")
  if ! "${prefix[@]}" "${cmd[@]}" >> "$log" 2>&1; then
    grep -E "error|Error" "$log" | head -n 30
    return 1
  fi
}
prefix=()

# ThreadSanitizer of LLVM 14 needs the address layout it knows: on kernels
# with more mmap randomization it fails to start, so run without ASLR where
# the machine lets us.
no_aslr=()
if setarch "$(uname -m)" -R true 2> /dev/null; then no_aslr=(setarch "$(uname -m)" -R); fi

part_asan() {
  local t0=$SECONDS
  echo "=== asan: build/asan (AddressSanitizer + UndefinedBehaviorSanitizer), ctest -L cpp"
  if ! configure build/asan build/asan-build.log -DSKINKIT_SANITIZE=address,undefined ||
     ! build build/asan build/asan-build.log; then
    summary+=("asan: FAILED to build (build/asan-build.log), $((SECONDS - t0)) s")
    return 1
  fi
  local built=$SECONDS
  ctest --test-dir build/asan -L cpp -j"$jobs" --no-tests=error --output-on-failure \
    > build/asan/harden-ctest.log 2>&1
  local rc=$?
  grep -E "tests passed|tests failed|\(Failed\)|\(SEGFAULT\)|\(Subprocess aborted\)|\(Timeout\)" \
    build/asan/harden-ctest.log
  [ $rc -ne 0 ] && tail -n 60 build/asan/harden-ctest.log
  local result
  result=$(grep -E "tests passed" build/asan/harden-ctest.log | tail -n 1)
  summary+=("asan: ${result:-no result} (build $((built - t0)) s, tests $((SECONDS - built)) s)")
  return $rc
}

part_tsan() {
  local t0=$SECONDS
  echo "=== tsan: build/tsan (ThreadSanitizer), the threaded tests"
  # (The build runs the test program too, to list its tests.)
  prefix=("${no_aslr[@]}")
  if ! configure build/tsan build/tsan-build.log -DSKINKIT_SANITIZE=thread ||
     ! build build/tsan build/tsan-build.log skinkit_cpp_tests; then
    prefix=()
    summary+=("tsan: FAILED to build (build/tsan-build.log), $((SECONDS - t0)) s")
    return 1
  fi
  prefix=()
  local built=$SECONDS
  local threaded='^(Concurrency|Parallel)\.|^Cor\.OneAndTwoThreads|^Methods\.EveryInstructionSet'
  threaded+='|^CApi\.ErrorMessageIsThreadLocal'
  "${no_aslr[@]}" ctest --test-dir build/tsan -R "$threaded" -j"$jobs" --no-tests=error \
    --output-on-failure > build/tsan/harden-ctest.log 2>&1
  local rc=$?
  grep -E "tests passed|tests failed|\(Failed\)|\(SEGFAULT\)|\(Subprocess aborted\)|\(Timeout\)" \
    build/tsan/harden-ctest.log
  [ $rc -ne 0 ] && tail -n 80 build/tsan/harden-ctest.log
  local result
  result=$(grep -E "tests passed" build/tsan/harden-ctest.log | tail -n 1)
  summary+=("tsan: ${result:-no result} (build $((built - t0)) s, tests $((SECONDS - built)) s)")
  return $rc
}

# fuzz_one TARGET SCRATCH: writes SCRATCH/TARGET.log and .rc
fuzz_one() {
  local target=$1 scratch=$2
  mkdir -p "$scratch/$target" "$scratch/artifacts"
  local dir
  for dir in tests/fuzz/corpus/$target tests/fuzz/regressions/$target; do
    [ -d "$dir" ] && find "$dir" -maxdepth 1 -type f ! -name '.*' -exec cp {} "$scratch/$target/" \;
  done
  local program=$PWD/build/fuzz/tests/fuzz/$target
  (cd "$scratch" && "$program" -max_total_time="$seconds" \
     -timeout=10 -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1 \
     -artifact_prefix="$scratch/artifacts/$target-" "$target") > "$scratch/$target.log" 2>&1
  echo $? > "$scratch/$target.rc"
}

part_fuzz() {
  local t0=$SECONDS
  echo "=== fuzz: build/fuzz (libFuzzer + ASan + UBSan), ${seconds} s per target"
  if ! configure build/fuzz build/fuzz-build.log -DSKINKIT_SANITIZE=address,undefined \
      -DSKINKIT_FUZZ=ON; then
    summary+=("fuzz: FAILED to configure (build/fuzz-build.log)")
    return 1
  fi
  local targets
  mapfile -t targets < <(cmake --build build/fuzz --target help |
                         sed -n 's/^\.\.\. \(fuzz_[a-z_]*\)$/\1/p' | sort)
  if [ ${#targets[@]} -eq 0 ] || ! build build/fuzz build/fuzz-build.log "${targets[@]}"; then
    summary+=("fuzz: FAILED to build (build/fuzz-build.log), $((SECONDS - t0)) s")
    return 1
  fi
  local built=$SECONDS
  local scratch
  scratch=$(mktemp -d "${TMPDIR:-/tmp}/skinkit-fuzz.XXXXXX")
  local running=0 target
  for target in "${targets[@]}"; do
    fuzz_one "$target" "$scratch" &
    running=$((running + 1))
    if [ $running -ge "$jobs" ]; then wait -n; running=$((running - 1)); fi
  done
  wait
  local rc=0 line execs cov
  rm -rf build/fuzz/artifacts
  for target in "${targets[@]}"; do
    local trc
    trc=$(cat "$scratch/$target.rc")
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$scratch/$target.log")
    line=$(grep -E "^#[0-9]+.*cov: " "$scratch/$target.log" | tail -n 1)
    cov=$(echo "$line" | grep -oE "cov: [0-9]+ ft: [0-9]+ corp: [0-9]+/[0-9a-zA-Z]+")
    if [ "$trc" -eq 0 ]; then
      echo "$target: ${execs:-?} execs, $cov"
      summary+=("fuzz $target: ${execs:-?} execs, $cov")
    else
      rc=1
      echo "$target: FAILED (exit $trc) after ${execs:-?} execs; its log:"
      grep -vE "^#[0-9]+" "$scratch/$target.log" | tail -n 60
      mkdir -p build/fuzz/artifacts
      cp "$scratch"/artifacts/"$target"-* build/fuzz/artifacts/ 2> /dev/null
      summary+=("fuzz $target: FAILED after ${execs:-?} execs (input in build/fuzz/artifacts/)")
    fi
  done
  rm -rf "$scratch"
  summary+=("fuzz: build $((built - t0)) s, runs $((SECONDS - built)) s")
  return $rc
}

for part in "${parts[@]}"; do
  case $part in
    asan | tsan | fuzz) ;;
    *) echo "harden: unknown part '$part' (asan, tsan, fuzz)"; exit 2 ;;
  esac
  if "part_$part"; then passed=$((passed + 1)); else failed=$((failed + 1)); fi
done

echo "=== harden summary"
for line in "${summary[@]}"; do echo "  $line"; done
echo "harden: $passed passed, $failed failed"
[ $failed -eq 0 ]
