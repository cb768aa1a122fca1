#!/usr/bin/env bash
# relume-cli export: exit codes, messages, outputs. Usage: test_export.sh CLI WORKDIR
set -u
. "$(dirname "$0")/lib.sh" "$@"

# A bad bundle path: one line naming the file, exit 1, nothing written.
expect 1 "no_such\.relume" -- "$CLI" export "$W/no_such.relume" --format openlime -o "$W/out"
[ ! -e "$W/out/info.json" ] && ok || bad "info.json written for a missing bundle"
printf 'not a bundle' > "$W/garbage.relume"
expect 1 "garbage\.relume" -- "$CLI" export "$W/garbage.relume" --format ptm -o "$W/g.ptm"
[ ! -e "$W/g.ptm" ] && ok || bad ".ptm written for a corrupt bundle"
expect 2 "--format must be openlime or ptm" -- "$CLI" export x --format rti -o y
expect 2 "multiples of 3" -- "$CLI" export x --format openlime -o y --planes 10
expect 2 "missing -o" -- "$CLI" export x

"$CLI" sample "$W/s" --size 32 --theta 3 --phi 6 > /dev/null && "$CLI" encode "$W/s" -o "$W/s.relume" --no-eval > /dev/null || bad "sample/encode failed"
json=$("$CLI" export "$W/s.relume" --format openlime -o "$W/web" --json --verify)
model=$(sed -n 's/^  "model_psnr": \([0-9.]*\),*$/\1/p' <<<"$json")
files=$(sed -n 's/^  "export_psnr": \([0-9.]*\),*$/\1/p' <<<"$json")
if awk -v m="$model" -v f="$files" 'BEGIN { exit !(f > 20 && f > m - 1) }'; then ok; else bad "export psnr '$files' vs model '$model': $json"; fi
[ -s "$W/web/info.json" ] && [ -s "$W/web/plane_0.jpg" ] && [ -s "$W/web/plane_6.jpg" ] && ok || bad "directory incomplete"
grep -q '"type": "bilinear"' "$W/web/info.json" && grep -q '"colorspace": "mrgb"' "$W/web/info.json" && ok || bad "info.json type/colorspace"
expect 0 "Deep Zoom" -- "$CLI" export "$W/s.relume" --format openlime -o "$W/dz" --model hsh --tiles deepzoom --tile-size 16
[ -s "$W/dz/plane_8.dzi" ] && [ -s "$W/dz/plane_8_files/0/0_0.jpg" ] && ok || bad "no Deep Zoom pyramid"
expect 0 "PTM 1.2 LRGB" -- "$CLI" export "$W/s.relume" --format ptm -o "$W/s.ptm"
[ "$(head -c 24 "$W/s.ptm" | tr '\n' ' ')" = "PTM_1.2 PTM_FORMAT_LRGB " ] && ok || bad "ptm header"

echo "export contract: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
