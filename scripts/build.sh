#!/usr/bin/env bash
# Configures and builds every target (or $MOTIONDB_TARGETS) in build/
# ($MOTIONDB_BUILD_DIR) with warnings as errors (-DMOTIONDB_WERROR=ON: this
# is the dev and CI build; a plain `cmake` build does not fail on warnings).
# A new folder gets Ninja (else CMake's default generator) and
# RelWithDebInfo; a folder configured before, by hand or by this script,
# keeps its generator and build type. ccache is used when installed.
# Extra arguments go to the configure step, e.g. -DMOTIONDB_SANITIZE=ON.
#   MOTIONDB_JOBS     parallel jobs (default: nproc)
#   MOTIONDB_TARGETS  targets to build, space-separated (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${MOTIONDB_BUILD_DIR:-build}
JOBS=${MOTIONDB_JOBS:-$(nproc 2>/dev/null || echo 2)}

configure=(-DMOTIONDB_WERROR=ON)
if command -v ccache >/dev/null 2>&1; then
  configure+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # Paths relative to the checkout, so clones in other folders (CI's fresh
  # clone) reuse each other's cache.
  export CCACHE_BASEDIR="$PWD"
  # -g puts the build dir in the hash unless told otherwise; clones share.
  export CCACHE_NOHASHDIR=true
fi

# CMake refuses a -G that differs from the one a folder was made with.
cache="$BUILD_DIR/CMakeCache.txt"
generator=""
[[ -f "$cache" ]] && generator=$(sed -n 's/^CMAKE_GENERATOR:INTERNAL=//p' "$cache")
if [[ -n "$generator" ]]; then
  configure+=(-G "$generator")
else
  command -v ninja >/dev/null 2>&1 && configure+=(-G Ninja)
  configure+=(-DCMAKE_BUILD_TYPE=RelWithDebInfo)
fi

cmake -S . -B "$BUILD_DIR" "${configure[@]}" "$@"
targets=()
for t in ${MOTIONDB_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$BUILD_DIR" -j "$JOBS" "${targets[@]}"
