#!/usr/bin/env bash
# The relume-cli contract: commands, exit codes, messages, outputs. Usage: test_cli.sh CLI WORKDIR
set -u
. "$(dirname "$0")/lib.sh" "$@"

expect 2 "usage" -- "$CLI"
expect 0 "relume-cli sample" -- "$CLI" --help
expect 0 "^relume-cli [0-9]" -- "$CLI" --version
expect 2 "unknown command" -- "$CLI" frobnicate
expect 2 "unknown option --bogus" -- "$CLI" encode x -o y --bogus
expect 2 "--k must be an integer" -- "$CLI" encode x -o y --k many
expect 2 "missing -o" -- "$CLI" encode x

expect 0 "wrote 20 images" -- "$CLI" sample "$W/s" --size 40 --theta 4 --phi 5
[ "$(head -n1 "$W/s/lights.lp")" = "20" ] && ok || bad "lights.lp does not start with 20"
expect 2 "--backdrop must be lit or dark" -- "$CLI" sample "$W/sd" --size 32 --backdrop black
expect 0 "wrote 4 images" -- "$CLI" sample "$W/sd" --size 32 --theta 2 --phi 2 --backdrop dark

expect 0 "PSNR +[0-9.]+ dB" -- "$CLI" encode "$W/s" -o "$W/s.relume"
[ -s "$W/s.relume" ] && ok || bad "no bundle written"
json=$("$CLI" encode "$W/s/lights.lp" -o "$W/s2.relume" --k 6 --rb 2.5 --no-sample-blocks --json)
psnr=$(sed -n 's/^  "psnr": \([0-9.]*\),*$/\1/p' <<<"$json")
if awk -v p="$psnr" 'BEGIN { exit !(p > 22) }'; then ok; else bad "json psnr '$psnr' not > 22: $json"; fi
grep -q '"ratio"' <<<"$json" && grep -q '"worst_tile"' <<<"$json" && ok || bad "json lacks fields"

# The default: profile rd, one quality knob, stored values, the ratio against the input files.
expect 0 "codec +rd, quality 38.0, stored domain, k up to 19, block 16" -- "$CLI" info "$W/s.relume"
expect 0 "profile rd, quality 38.0, k up to 19" -- "$CLI" encode "$W/s" -o "$W/x.relume"
expect 0 "files +[0-9.]+:1 against the input files" -- "$CLI" encode "$W/s" -o "$W/x.relume"
expect 0 '"profile": "rd"' -- "$CLI" encode "$W/s" -o "$W/x.relume" --quality 44 --json
expect 0 "log domain" -- "$CLI" encode "$W/s" -o "$W/x.relume" --domain log
expect 2 "--quality must be a number from 0 to 100" -- "$CLI" encode "$W/s" -o "$W/x.relume" --quality 200
expect 2 "--profile must be rd or paper" -- "$CLI" encode "$W/s" -o "$W/x.relume" --profile x265
expect 2 "--domain must be stored, linear or log" -- "$CLI" encode "$W/s" -o "$W/x.relume" --domain srgb
small=$("$CLI" encode "$W/s" -o "$W/q30.relume" --quality 30 --json | sed -n 's/^    "bytes": \([0-9]*\),*$/\1/p' | sed -n 2p)
large=$("$CLI" encode "$W/s" -o "$W/q46.relume" --quality 46 --json | sed -n 's/^    "bytes": \([0-9]*\),*$/\1/p' | sed -n 2p)
[ -n "$small" ] && [ -n "$large" ] && [ "$small" -lt "$large" ] && ok || bad "quality 30 gave $small bytes, 46 gave $large"
expect 0 "rate control to 36.00 dB: [0-9]+ trial encodes, chose quality" -- "$CLI" encode "$W/s" -o "$W/x.relume" --target-psnr 36
# The method as published: --profile paper (k 9 fixed, the rates given, linear radiance).
expect 0 "codec +paper, k 9, block 16" -- bash -c "'$CLI' encode '$W/s' -o '$W/p.relume' --profile paper >/dev/null && '$CLI' info '$W/p.relume'"
expect 0 "profile paper, k 9 \(fixed rank\), R_B 3.00, R_A 4.00, mean 3.00 bits" -- "$CLI" encode "$W/s" -o "$W/x.relume" --profile paper
expect 0 "fixed rank" -- "$CLI" encode "$W/s" -o "$W/fixed.relume" --rank fixed --profile paper
expect 0 "profile rd, quality 38.0" -- "$CLI" encode "$W/s" -o "$W/nosb.relume" --no-sample-blocks
expect 2 "--rank must be adaptive or fixed" -- "$CLI" encode "$W/s" -o "$W/x.relume" --rank some
# The paper profile's rate split: balanced with an adaptive rank, manual with --rank fixed (what
# --profile paper brings) or when asked.
P="--profile paper"
expect 0 "rates coded +R_B [0-9.]+, R_A [0-9.]+, mean [0-9.]+ bits \(balanced split\)" -- "$CLI" encode "$W/s" -o "$W/x.relume" $P --rank adaptive
expect 0 "rates coded +R_B 3.00, R_A 4.00, mean 3.00 bits \(manual split\)" -- "$CLI" encode "$W/s" -o "$W/x.relume" $P
expect 0 "rates coded +R_B 2.50, R_A 4.00, mean 3.00 bits \(manual split\)" -- "$CLI" encode "$W/s" -o "$W/x.relume" $P --rank adaptive --split manual --rb 2.5
expect 0 '"split": "balanced"' -- "$CLI" encode "$W/s" -o "$W/x.relume" $P --split balanced --json
expect 2 "--split must be balanced or manual" -- "$CLI" encode "$W/s" -o "$W/x.relume" --split even
expect 2 "not both" -- "$CLI" encode "$W/s" -o "$W/x.relume" --target-psnr 30 --target-size 10K
size=$(stat -c %s "$W/s.relume"); target=$((size * 8 / 10))
expect 0 "rate control under $target bytes: [0-9]+ trial encodes" -- "$CLI" encode "$W/s" -o "$W/sized.relume" --target-size "$target"
got=$(stat -c %s "$W/sized.relume")
[ "$got" -le "$target" ] && [ "$got" -ge $((target * 97 / 100)) ] && ok || bad "--target-size gave $got bytes for $target"
expect 0 '"k": 6' -- "$CLI" info "$W/s2.relume" --json
expect 0 "decoded 20 images" -- "$CLI" decode "$W/s.relume" -o "$W/dec"
[ -s "$W/dec/img_000_000.png" ] && [ -s "$W/dec/lights.lp" ] && ok || bad "decode outputs missing"
expect 0 "PSNR +[0-9.]+ dB" -- "$CLI" eval "$W/s" "$W/s.relume"
# eval of a decoded stack against its own bundle is near-lossless (same 8-bit images).
expect 0 "PSNR +(99|[5-9][0-9])" -- "$CLI" eval "$W/dec" "$W/s.relume"
expect 0 "relit" -- "$CLI" relight "$W/s.relume" -o "$W/relit.png" --light 0.3,0.2,0.9 \
  --light -0.5,0,0.8,0.5,1,0.5,0.5
[ -s "$W/relit.png" ] && ok || bad "no relit image"
expect 2 "zero vector" -- "$CLI" relight "$W/s.relume" -o "$W/r.png" --light 0,0,0

# Bad input: each names the file (and line) and writes nothing.
mkdir -p "$W/broken" && cp "$W"/s/*.png "$W/broken/" && sed '3s/img_000_001/missing_file/' "$W/s/lights.lp" >"$W/broken/lights.lp"
expect 1 "missing_file.*" -- "$CLI" encode "$W/broken" -o "$W/broken.relume"
[ ! -e "$W/broken.relume" ] && ok || bad "a failed encode left an output file"
ls "$W" | grep -q '\.tmp' && bad "temporary file left behind" || ok
expect 1 "lights.lp" -- "$CLI" encode "$W/nothing/lights.lp" -o "$W/x.relume"
head -c 1000 "$W/s.relume" >"$W/cut.relume"
expect 1 "cut.relume: .*truncated" -- "$CLI" info "$W/cut.relume"
expect 1 "cut.relume" -- "$CLI" decode "$W/cut.relume" -o "$W/cutdec"
echo "not a bundle" >"$W/text.relume"
expect 1 "not a Relume bundle" -- "$CLI" relight "$W/text.relume" -o "$W/r.png" --light 0,0,1
"$CLI" sample "$W/small" --size 24 --theta 4 --phi 5 >/dev/null
expect 1 "does not match" -- "$CLI" eval "$W/small" "$W/s.relume"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
