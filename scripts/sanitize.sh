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
# strict_string_checks only for the Qt-free suites: libxkbcommon-x11 (loaded by Qt's xcb
# platform under Xvfb) calls strndup on a buffer that is not NUL-terminated, legal but flagged.
STRICT=strict_string_checks=1:
[ "${RELUME_SANITIZE_UI:-OFF}" = ON ] && STRICT=
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:${STRICT}check_initialization_order=1:detect_stack_use_after_return=1:max_allocation_size_mb=4096:allocator_may_return_null=1:print_summary=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# Leaks inside the system's libraries, not Relume's: OpenImageIO keeps the text of an
# ImageInput's last error in storage it never frees (31 bytes per failed read); D-Bus (Qt's
# platform services) keeps its connection buffers until exit.
SUPP_FILE=$(cd "$BUILD_DIR" && pwd)/lsan.supp
cat >"$SUPP_FILE" <<'SUPP'
leak:OpenImageIO_v2_4::ImageInput::geterror
leak:libdbus-1.so
SUPP
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$SUPP_FILE:print_suppressions=0}
# The bench's wall-time goal is a Release-build goal; the sanitizers slow it down 3-5x.
export RELUME_BENCH_MAX_SECONDS=${RELUME_BENCH_MAX_SECONDS:-900}
cd "$BUILD_DIR"
if [ "${RELUME_SANITIZE_UI:-OFF}" != ON ]; then
  ctest --output-on-failure -j "$JOBS" --timeout 1800 "$@"
  exit
fi
# With the studio: the OpenGL suites load Mesa's driver, which is unloaded before the leak check
# runs, so its allocations show as leaks from "<unknown module>": leak checking is off for those
# two suites only (address and undefined-behaviour errors still fail them). Serial: each GL suite
# starts its own Xvfb.
status=0
ctest --output-on-failure --timeout 1800 -E '^ui_(gl|app_screenshot_gl)$' "$@" || status=1
ASAN_OPTIONS=${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0} \
  ctest --output-on-failure --timeout 1800 -R '^ui_(gl|app_screenshot_gl)$' || status=1
exit $status
