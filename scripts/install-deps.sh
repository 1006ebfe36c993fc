#!/usr/bin/env bash
# Installs the Debian/Ubuntu packages MotionDB builds and tests with.
# Idempotent: when every package is already installed it makes no apt calls
# (fast, works offline). Runs as root, or through sudo otherwise.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libflann-dev liblz4-dev libeigen3-dev libsqlite3-dev
  libgtest-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libssl-dev
  python3-grpcio python3-protobuf python3-numpy python3-matplotlib python3-venv
  python3-setuptools
  libcpp-httplib-dev libjs-three chromium
)

missing=()
for pkg in "${PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$pkg" 2>/dev/null || true)
  if [[ "$status" != "installed" ]]; then
    missing+=("$pkg")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

if [[ $(id -u) -eq 0 ]]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1; then
  SUDO=(sudo)
else
  echo "install-deps: missing packages (${missing[*]}) and not root; sudo not found" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update
"${SUDO[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
