#!/usr/bin/env bash
# Runs the tests under sanitizers (scripts/test.sh calls this after the
# normal suite; CI therefore runs it too):
#   asan: the whole ctest suite built with -DMOTIONDB_SANITIZE=ON
#         (AddressSanitizer + LeakSanitizer + UBSan, no benchmarks) in
#         $MOTIONDB_ASAN_BUILD_DIR (default build-asan/);
#   tsan: server_tests built with -DMOTIONDB_TSAN=ON in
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

launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  export CCACHE_BASEDIR="$PWD"
  # -g puts the build dir in the hash unless told otherwise; clones share.
  export CCACHE_NOHASHDIR=true
fi

configure() {  # DIR OPTION...
  local dir=$1
  shift
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "${launcher[@]}" -DMOTIONDB_BUILD_BENCH=OFF "$@" >/dev/null
}

run_asan() {
  local t0=$SECONDS
  configure "$ASAN_DIR" -DMOTIONDB_SANITIZE=ON -DMOTIONDB_TSAN=OFF
  cmake --build "$ASAN_DIR" -j "$JOBS"
  local t1=$SECONDS
  # Exported so the servers and CLIs the integration tests start inherit it.
  export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_init_order=1:check_initialization_order=1:detect_stack_use_after_return=0"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
  ctest --test-dir "$ASAN_DIR" --output-on-failure -j "$JOBS" --timeout "$TIMEOUT"
  echo "sanitize.sh: asan build $((t1 - t0)) s, tests $((SECONDS - t1)) s"
}

run_tsan() {
  local t0=$SECONDS
  configure "$TSAN_DIR" -DMOTIONDB_TSAN=ON -DMOTIONDB_SANITIZE=OFF
  cmake --build "$TSAN_DIR" -j "$JOBS" --target server_tests
  local t1=$SECONDS
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tsan.supp"
  # The binary itself, not ctest: the other test binaries are not built here.
  timeout "$TIMEOUT" "$TSAN_DIR/server_tests" --gtest_brief=1
  echo "sanitize.sh: tsan build $((t1 - t0)) s, tests $((SECONDS - t1)) s"
}

for w in "${which[@]}"; do
  case "$w" in
    asan) run_asan ;;
    tsan) run_tsan ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "sanitize.sh: unknown sanitizer '$w' (asan or tsan)" >&2; exit 2 ;;
  esac
done
