#!/usr/bin/env bash
# Installs dependencies, builds, and runs the whole test suite with ctest.
# Tests read real motion data from $MOTIONDB_DATA (default ../shared/data);
# with CI=true missing data is a failure instead of a skip.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
scripts/build.sh

BUILD_DIR=${MOTIONDB_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j2 \
  --timeout "${MOTIONDB_TEST_TIMEOUT:-600}"
