#!/usr/bin/env bash
# The main job on the built-in sample scene: install what is missing, build, then
# generate -> encode -> report -> relight one image, and open the studio when a display exists.
# Output goes to out/sample/. SIZE, THETA and PHI override the scene (default 512, 30 x 40).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
BIN=${RELUME_BUILD_DIR:-build}/app
OUT=out/sample
SIZE=${SIZE:-512}; THETA=${THETA:-30}; PHI=${PHI:-40}
mkdir -p "$OUT"
echo "== generate: sample scene ${SIZE}x${SIZE}, ${THETA} x ${PHI} lights"
"$BIN/relume-cli" sample "$OUT/images" --size "$SIZE" --theta "$THETA" --phi "$PHI"
echo "== encode (the defaults: profile rd, quality 38, k up to 32) and report"
"$BIN/relume-cli" encode "$OUT/images" -o "$OUT/sample.relume"
"$BIN/relume-cli" info "$OUT/sample.relume"
echo "== relight: a light between grid samples, and two coloured lights"
"$BIN/relume-cli" relight "$OUT/sample.relume" -o "$OUT/relit.png" --light 0.45,0.35,0.82
"$BIN/relume-cli" relight "$OUT/sample.relume" -o "$OUT/relit-two.png" \
  --light -0.6,0.2,0.77,0.8,1,0.6,0.4 --light 0.5,-0.5,0.7,0.8,0.4,0.6,1
echo "results in $OUT/ (sample.relume, relit.png, relit-two.png)"
if [ -x "$BIN/studio/relume" ]; then
  if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
    "$BIN/studio/relume" --open "$OUT/sample.relume" &
  else
    echo "open the studio with: $BIN/studio/relume --open $OUT/sample.relume"
  fi
fi
