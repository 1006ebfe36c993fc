#!/usr/bin/env bash
# Installs dependencies, builds, and runs the whole test suite with ctest,
# then again under sanitizers (scripts/sanitize.sh: the whole suite with
# ASan + UBSan in build-asan/, server_tests with TSan in build-tsan/).
# Tests read real motion data from $MOTIONDB_DATA (default ../shared/data);
# with CI=true missing data is a failure instead of a skip.
#   MOTIONDB_BUILD_DIR       normal build (default build/)
#   MOTIONDB_ASAN_BUILD_DIR  (default build-asan/), MOTIONDB_TSAN_BUILD_DIR
#                            (default build-tsan/)
#   MOTIONDB_SANITIZERS      "asan tsan" (default), "asan", "tsan" or "none"
#   MOTIONDB_TEST_TIMEOUT    per-test timeout in s (default 600)
set -euo pipefail
cd "$(dirname "$0")/.."

start=$SECONDS
scripts/install-deps.sh
scripts/build.sh
built=$SECONDS

BUILD_DIR=${MOTIONDB_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j2 \
  --timeout "${MOTIONDB_TEST_TIMEOUT:-600}"
tested=$SECONDS
echo "test.sh: build $((built - start)) s, tests $((tested - built)) s"

sanitizers=${MOTIONDB_SANITIZERS:-asan tsan}
if [ "$sanitizers" != "none" ]; then
  # shellcheck disable=SC2086  # a list of words on purpose
  scripts/sanitize.sh $sanitizers
fi
echo "test.sh: total $((SECONDS - start)) s"
