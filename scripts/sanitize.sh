#!/usr/bin/env bash
# Runs the tests under sanitizers (.ci/run calls this after scripts/test.sh;
# slow, so not part of test.sh). Both builds go through scripts/build.sh:
#   asan: the whole ctest suite built with -DMOTIONDB_SANITIZE=ON
#         (AddressSanitizer + LeakSanitizer + UBSan, no benchmarks) in
#         $MOTIONDB_ASAN_BUILD_DIR (default build-asan/);
#   tsan: server_tests (all but the HTTP gateway's) built with -DMOTIONDB_TSAN=ON in
#         $MOTIONDB_TSAN_BUILD_DIR (default build-tsan/).
# Any report fails the run: ASan and UBSan halt on the first error (the
# build has -fno-sanitize-recover=all), TSan exits non-zero on a race.
# tsan.supp only names races inside Debian's gRPC/protobuf/abseil, which
# are not built with TSan; our own code is never suppressed.
#
#   scripts/sanitize.sh            both
#   scripts/sanitize.sh asan       one of them (or: tsan)
#   MOTIONDB_TEST_TIMEOUT          per-test timeout in s (default 600)
set -euo pipefail
cd "$(dirname "$0")/.."

ASAN_DIR=${MOTIONDB_ASAN_BUILD_DIR:-build-asan}
TSAN_DIR=${MOTIONDB_TSAN_BUILD_DIR:-build-tsan}
JOBS=${MOTIONDB_JOBS:-$(nproc 2>/dev/null || echo 2)}
TIMEOUT=${MOTIONDB_TEST_TIMEOUT:-600}

which=("$@")
[ ${#which[@]} -eq 0 ] && which=(asan tsan)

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

run_tsan() {
  local t0=$SECONDS
  build "$TSAN_DIR" server_tests -DMOTIONDB_TSAN=ON -DMOTIONDB_SANITIZE=OFF
  local t1=$SECONDS
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tsan.supp"
  # The binary itself, not ctest: the other test binaries are not built here.
  # Not the --http gateway's tests: the gateway calls the service over
  # gRPC's in-process transport, which hands message bytes between threads
  # inside uninstrumented gRPC core with no socket between them, so TSan
  # reports the parse of every reply (measured: ReadTag/VarintParse in the
  # generated protobuf code). They run under ASan and in the normal suite.
  timeout "$TIMEOUT" "$TSAN_DIR/server_tests" --gtest_brief=1 --gtest_filter='-HttpGatewayTest.*'
  echo "sanitize.sh: tsan build $((t1 - t0)) s, tests $((SECONDS - t1)) s"
}

for w in "${which[@]}"; do
  case "$w" in
    asan) run_asan ;;
    tsan) run_tsan ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "sanitize.sh: unknown sanitizer '$w' (asan or tsan)" >&2; exit 2 ;;
  esac
done
