#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
# Warnings are errors here (the tree builds -Wall -Wextra clean); a plain build only warns.
scripts/build.sh -DRELUME_WERROR=ON
cd "${RELUME_BUILD_DIR:-build}"
# One at a time: the GL suites each start their own Xvfb (xvfb-run -a races when parallel).
ctest --output-on-failure --timeout 900
