#!/usr/bin/env bash
# Installs the Debian packages SimulCap-C++ builds against, only those that are missing
# (so a second run takes well under a second), then configures build/ with Ninja.
# Usage: scripts/setup.sh [--no-configure]   (as root, or with sudo available)
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libceres-dev libcgal-dev libopenmesh-dev libopencv-dev libopenexr-dev
  libopenvdb-dev libboost-iostreams-dev libtinygltf-dev libstb-dev nlohmann-json3-dev
  libtbb-dev libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-numpy
  make
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null; then SUDO=sudo; else
      echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; fi
  fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [ "${1:-}" != "--no-configure" ]; then
  BUILD_DIR=${SIMULCAP_BUILD_DIR:-build}
  if [ ! -f "$BUILD_DIR/build.ninja" ]; then
    cmake -S . -B "$BUILD_DIR" -G Ninja ${SIMULCAP_CMAKE_ARGS:-} >/dev/null
  fi
fi
