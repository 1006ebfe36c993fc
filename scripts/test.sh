#!/usr/bin/env bash
# The fast test run (the README's test command): installs dependencies,
# builds (scripts/build.sh, warnings as errors) and runs the normal ctest
# suite, which also runs the index tests once more with the portable
# distance kernels forced (MOTIONDB_SIMD=portable). About 5 minutes on 2
# cores with a warm ccache. The sanitizer builds are separate
# (scripts/sanitize.sh); CI (.ci/run) runs both.
# Tests read real motion data from $MOTIONDB_DATA (default ../shared/data);
# with CI=true missing data is a failure instead of a skip.
#   MOTIONDB_BUILD_DIR       build folder (default build/; one configured
#                            by hand keeps its generator)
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
echo "test.sh: build $((built - start)) s, tests $((SECONDS - built)) s"
