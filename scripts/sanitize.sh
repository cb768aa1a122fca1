#!/usr/bin/env bash
# Builds every test suite with AddressSanitizer and UndefinedBehaviorSanitizer (build-asan/,
# RelWithDebInfo, RELUME_SANITIZE=ON) and runs it with ctest. A sanitizer report (memory error,
# leak, undefined behaviour) makes the test that triggered it fail.
#   scripts/sanitize.sh                              # core, CLI, hardening and package tests
#   RELUME_SANITIZE_UI=ON scripts/sanitize.sh        # also the studio and its tests (slower)
#   JOBS=2 scripts/sanitize.sh -R Hardening          # extra arguments go to ctest
# Under the sanitizers the suite runs some 3-5x slower than a Release build.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${RELUME_ASAN_BUILD_DIR:-build-asan}
JOBS=${JOBS:-$(nproc)}
scripts/install-deps.sh
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRELUME_SANITIZE=ON \
    -DRELUME_BUILD_UI="${RELUME_SANITIZE_UI:-OFF}"
fi
cmake --build "$BUILD_DIR" -j "$JOBS"

# Allocations above 4 GiB fail (std::bad_alloc) instead of being served: no test needs one, and
# a reader that believes an absurd size must not take the machine's memory.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=1:max_allocation_size_mb=4096:allocator_may_return_null=1:print_summary=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# Leaks inside the system's libraries, not Relume's: OpenImageIO keeps the text of an
# ImageInput's last error in storage it never frees (31 bytes per failed read).
SUPP_FILE=$(cd "$BUILD_DIR" && pwd)/lsan.supp
cat >"$SUPP_FILE" <<'SUPP'
leak:OpenImageIO_v2_4::ImageInput::geterror
SUPP
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$SUPP_FILE:print_suppressions=0}
# The bench's wall-time goal is a Release-build goal; the sanitizers slow it down 3-5x.
export RELUME_BENCH_MAX_SECONDS=${RELUME_BENCH_MAX_SECONDS:-900}
cd "$BUILD_DIR"
ctest --output-on-failure -j "$JOBS" --timeout 1800 "$@"
