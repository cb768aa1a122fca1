#!/usr/bin/env bash
# Runs every fuzz target for a bounded time on its seed corpus and prints executions, coverage
# and any crash. Usage: tests/fuzz/run_fuzzers.sh BUILD_DIR [SECONDS_EACH] [TARGET...]
# BUILD_DIR is configured with -DCMAKE_CXX_COMPILER=clang++ -DRELUME_FUZZ=ON (see
# tests/fuzz/CMakeLists.txt). New corpus entries go to BUILD_DIR/tests/fuzz/work/<target>/,
# crashes to BUILD_DIR/tests/fuzz/artifacts/<target>/. To keep one as a regression input:
#   BUILD_DIR/tests/fuzz/<target> -minimize_crash=1 -max_total_time=60 CRASH_FILE
# then copy the smallest minimized-from-* file to tests/data/regress/ with the extension of its
# format (.relume, .lp, .plane, .coef; see tests/data/regress/README.md).
set -u
BUILD=${1:?usage: run_fuzzers.sh BUILD_DIR [SECONDS_EACH] [TARGET...]}
SECONDS_EACH=${2:-120}
shift $(($# >= 2 ? 2 : 1))
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(fuzz_bundle fuzz_plane fuzz_coefficients fuzz_light_file)
SRC=$(cd "$(dirname "$0")" && pwd)
F=$BUILD/tests/fuzz
status=0
for t in "${TARGETS[@]}"; do
  [ -x "$F/$t" ] || { echo "$t: not built (cmake --build $BUILD --target relume_fuzzers)"; status=1; continue; }
  case $t in
    fuzz_bundle) seeds=$F/seeds/bundle dict=$SRC/bundle.dict ;;
    fuzz_light_file) seeds=$SRC/corpus/light_file dict=$SRC/light_file.dict ;;
    fuzz_plane) seeds=$F/seeds/plane dict= ;;
    fuzz_coefficients) seeds=$F/seeds/coefficients dict= ;;
  esac
  mkdir -p "$F/work/$t" "$F/artifacts/$t"
  log=$F/artifacts/$t.log
  "$F/$t" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 \
    -print_final_stats=1 -artifact_prefix="$F/artifacts/$t/" ${dict:+-dict="$dict"} \
    "$F/work/$t" "$seeds" >"$log" 2>&1
  rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -n1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\/[0-9A-Za-z]*\).*/\1/p' <<<"$last")
  crashes=$(find "$F/artifacts/$t" -type f | wc -l)
  echo "$t: rc $rc, $execs executions in ${SECONDS_EACH} s, coverage $cov edges, $ft features, corpus $corp, $crashes crash file(s) (log $log)"
  [ "$rc" -eq 0 ] && [ "$crashes" -eq 0 ] || status=1
done
exit $status
