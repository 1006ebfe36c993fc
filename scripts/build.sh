#!/usr/bin/env bash
# Configures (Ninja, RelWithDebInfo) into build/ and builds every target.
# ccache is used automatically when installed (CMakeLists.txt picks it up).
# Extra arguments go to the configure step, e.g. -DMOTIONDB_SANITIZE=ON.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${MOTIONDB_BUILD_DIR:-build}
JOBS=${MOTIONDB_JOBS:-$(nproc 2>/dev/null || echo 2)}

launcher=()
if command -v ccache >/dev/null 2>&1; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # Paths relative to the checkout, so clones in other folders (CI's fresh
  # clone) reuse each other's cache.
  export CCACHE_BASEDIR="$PWD"
  # -g puts the build dir in the hash unless told otherwise; clones share.
  export CCACHE_NOHASHDIR=true
fi

cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "${launcher[@]}" "$@"
cmake --build "$BUILD_DIR" -j "$JOBS"
