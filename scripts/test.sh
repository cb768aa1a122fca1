#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
cd "${RELUME_BUILD_DIR:-build}"
ctest --output-on-failure -j "$(nproc)" --timeout 900
