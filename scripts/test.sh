#!/usr/bin/env bash
# Installs what is missing, builds everything and runs the whole test suite with ctest.
# Exits non-zero on any failure. SIMULCAP_BUILD_DIR (default build) picks the build
# folder, SIMULCAP_CMAKE_ARGS adds configure options (e.g. -DSIMULCAP_SANITIZE=ON).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${SIMULCAP_BUILD_DIR:-build}
export SIMULCAP_BUILD_DIR=$BUILD_DIR

scripts/setup.sh
jobs=$(nproc)
echo "test: building in $BUILD_DIR with $jobs jobs" >&2
cmake --build "$BUILD_DIR" -j "$jobs"
ctest --test-dir "$BUILD_DIR" -j "$jobs" --output-on-failure --timeout 600
