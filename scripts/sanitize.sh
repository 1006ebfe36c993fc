#!/usr/bin/env bash
# Runs the tests under sanitizers (.ci/run calls this after scripts/test.sh;
# slow, so not part of test.sh). Both builds go through scripts/build.sh:
#   asan: the whole ctest suite built with -DMOTIONDB_SANITIZE=ON
#         (AddressSanitizer + LeakSanitizer + UBSan, no benchmarks) in
#         $MOTIONDB_ASAN_BUILD_DIR (default build-asan/);
#   tsan: built with -DMOTIONDB_TSAN=ON in $MOTIONDB_TSAN_BUILD_DIR (default
#         build-tsan/): first tsan_race_canary, a deliberate race in a gRPC
#         handler of ours, which TSan must report under tsan.supp (else the
#         run fails: a suppression would be hiding our code); then every
#         server test (the HTTP gateway's over TCP) and the index's thread
#         tests (MotionStore, the trees, the catalog).
# Any report fails the run: ASan and UBSan halt on the first error (the
# build has -fno-sanitize-recover=all), TSan exits non-zero on a race.
# tsan.supp's header states what it may suppress: interceptors called from
# Debian's uninstrumented gRPC/protobuf/abseil, and races whose top frame is
# those libraries' inline header code; our own code is never suppressed.
#
#   scripts/sanitize.sh                   both
#   scripts/sanitize.sh asan              one of them (or: tsan)
#   scripts/sanitize.sh tsan --repeat N   the TSan tests N times in a row
#                                         (one build); stops at the first
#                                         failing run, prints a summary
#   MOTIONDB_TEST_TIMEOUT                 per-test timeout in s (default 600)
set -euo pipefail
cd "$(dirname "$0")/.."

ASAN_DIR=${MOTIONDB_ASAN_BUILD_DIR:-build-asan}
TSAN_DIR=${MOTIONDB_TSAN_BUILD_DIR:-build-tsan}
JOBS=${MOTIONDB_JOBS:-$(nproc 2>/dev/null || echo 2)}
TIMEOUT=${MOTIONDB_TEST_TIMEOUT:-600}

# build.sh: ccache, -Werror, and the folder's own generator when it exists.
build() {  # DIR TARGETS OPTION...
  local dir=$1 targets=$2
  shift 2
  MOTIONDB_BUILD_DIR="$dir" MOTIONDB_TARGETS="$targets" MOTIONDB_JOBS="$JOBS" \
    scripts/build.sh -DMOTIONDB_BUILD_BENCH=OFF "$@"
}

run_asan() {
  local t0=$SECONDS
  build "$ASAN_DIR" "" -DMOTIONDB_SANITIZE=ON -DMOTIONDB_TSAN=OFF
  local t1=$SECONDS
  # Exported so the servers and CLIs the integration tests start inherit it.
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_init_order=1:check_initialization_order=1:detect_stack_use_after_return=0"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
  ctest --test-dir "$ASAN_DIR" --output-on-failure -j "$JOBS" --timeout "$TIMEOUT"
  echo "sanitize.sh: asan build $((t1 - t0)) s, tests $((SECONDS - t1)) s"
}

# The index tests that use threads; the rest of index_tests has no threads
# and runs under ASan.
TSAN_INDEX_TESTS='*Concurrency*:*Concurrent*:MotionStoreTest.StatsWhileIngesting:MotionStoreTest.FitRunnerRunsTheFitElsewhere:MotionStoreTest.OpenReportsProgressUpToTheTotal'

# The canary must make TSan report a race in its handler, in every mode.
tsan_canary() {
  local mode out rc
  for mode in sync callback message; do
    set +e
    out=$("$TSAN_DIR/tsan_race_canary" "$mode" 2>&1)
    rc=$?
    set -e
    # halt_on_error: the first report ends the run, so it must be the canary's.
    if [[ $rc -eq 0 ]] ||
       ! grep -Eq 'SUMMARY: ThreadSanitizer: data race .*(tsan_race_canary\.cc:[0-9]+ in .*Bump|motiondb\.pb\.h:[0-9]+ in .*motions)' \
         <<<"$out" || ! grep -Eq '#[0-9]+ (.*::)?Bump .*tsan_race_canary\.cc' <<<"$out"; then
      echo "$out" >&2
      echo "sanitize.sh: TSan did not report the canary's race ($mode handler, exit $rc):" \
           "tsan.supp or the build hides races in our handlers" >&2
      return 1
    fi
  done
}

# Explicit returns: `set -e` does not act inside a function called by `if`.
tsan_once() {
  tsan_canary || return 1
  timeout "$TIMEOUT" "$TSAN_DIR/server_tests" --gtest_brief=1 || return 1
  timeout "$TIMEOUT" "$TSAN_DIR/index_tests" --gtest_brief=1 \
    --gtest_filter="$TSAN_INDEX_TESTS" || return 1
}

run_tsan() {  # [REPEAT]
  local repeat=${1:-1} t0=$SECONDS run
  build "$TSAN_DIR" "server_tests index_tests tsan_race_canary" \
    -DMOTIONDB_TSAN=ON -DMOTIONDB_SANITIZE=OFF
  local t1=$SECONDS
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tsan.supp"
  for ((run = 1; run <= repeat; run++)); do
    local r0=$SECONDS
    if ! tsan_once; then
      echo "sanitize.sh: tsan run $run of $repeat FAILED after $((SECONDS - r0)) s" >&2
      return 1
    fi
    [[ $repeat -gt 1 ]] && echo "sanitize.sh: tsan run $run of $repeat passed in $((SECONDS - r0)) s"
  done
  echo "sanitize.sh: tsan build $((t1 - t0)) s, tests $((SECONDS - t1)) s" \
       "($repeat run(s) in a row passed)"
}

repeat=1
args=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --repeat) repeat=${2:?--repeat needs a count}; shift 2 ;;
    --repeat=*) repeat=${1#--repeat=}; shift ;;
    *) args+=("$1"); shift ;;
  esac
done
if ! [[ "$repeat" =~ ^[1-9][0-9]*$ ]]; then
  echo "sanitize.sh: --repeat must be a positive count (got '$repeat')" >&2
  exit 2
fi
which=("${args[@]+"${args[@]}"}")
[ ${#which[@]} -eq 0 ] && which=(asan tsan)

for w in "${which[@]}"; do
  case "$w" in
    asan) run_asan ;;
    tsan) run_tsan "$repeat" ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    *) echo "sanitize.sh: unknown sanitizer '$w' (asan or tsan)" >&2; exit 2 ;;
  esac
done
