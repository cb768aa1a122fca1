#!/usr/bin/env bash
# Configures (once) and builds Relume in build/ (Release, Ninja). Incremental: unchanged sources
# are not rebuilt. Extra CMake options may be given as arguments (applied whenever given).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${RELUME_BUILD_DIR:-build}
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
elif [ $# -gt 0 ]; then
  cmake -S . -B "$BUILD_DIR" "$@" >/dev/null # options given again apply to a configured tree
fi
cmake --build "$BUILD_DIR" -j "$(nproc)"
