#!/usr/bin/env bash
# relume-cli and the tiled bundle: encode --tile / --memory (out of core, identical at any budget
# and thread count), relight and decode --region (only the tiles needed are read), info.
# Usage: test_tiled.sh CLI WORKDIR
set -u
. "$(dirname "$0")/lib.sh" "$@"

expect 0 "wrote 12 images of 384x384" -- "$CLI" sample "$W/s" --size 384 --theta 3 --phi 4
# The 8-bit stack: 384 * 384 * 3 * 12 = 5.3 MB. The tight encode works in 1000 KiB: under a fifth.
expect 2 "--tile must be a multiple of the block" -- "$CLI" encode "$W/s" -o "$W/x.relume" --tile 40
expect 2 "--memory must be a byte count" -- "$CLI" encode "$W/s" -o "$W/x.relume" --tile 32 --memory lots
expect 2 "do not go with --tile" -- "$CLI" encode "$W/s" -o "$W/x.relume" --tile 32 --target-psnr 40
expect 2 "needs profile rd" -- "$CLI" encode "$W/s" -o "$W/x.relume" --tile 32 --profile paper
expect 2 "too small for 12 images in tiles of 32 px" -- \
  "$CLI" encode "$W/s" -o "$W/x.relume" --tile 32 --memory 100K
[ ! -e "$W/x.relume" ] && ok || bad "a refused encode wrote $W/x.relume"

O="--tile 32 --overview 24 --k 8"
out=$("$CLI" encode "$W/s" -o "$W/u.relume" $O --memory 0 2>&1) && ok || bad "unbounded encode: $out"
grep -q "memory       unbounded" <<<"$out" && ok || bad "unbounded encode says: $out"
grep -q "^tiled        12 x 12 tiles of 32 px, overview 24x24 (1/16)" <<<"$out" && ok || bad "tiling: $out"
grep -q "PSNR         not evaluated" <<<"$out" && ok || bad "evaluation not said skipped: $out"
peakU=$(sed -n 's/.*peak RSS \([0-9.]*\) MiB.*/\1/p' <<<"$out")
out=$("$CLI" encode "$W/s" -o "$W/t.relume" $O --memory 1000K --threads 1 2>&1) && ok || bad "tight encode: $out"
grep -qE "memory       budget 1.0 MiB, planned [0-9.]+ MiB, [0-9]+ band passes \([0-9]+ column groups\)" <<<"$out" \
  && ok || bad "tight encode's memory line: $out"
peakT=$(sed -n 's/.*peak RSS \([0-9.]*\) MiB.*/\1/p' <<<"$out")
echo "peak RSS: unbounded ${peakU} MiB, --memory 1000K ${peakT} MiB (both include the program itself)"
awk -v t="$peakT" -v u="$peakU" 'BEGIN { exit !(t + 0 > 0 && t + 0 < u + 0) }' && ok \
  || bad "the bounded encode's peak RSS ($peakT MiB) is not below the unbounded one's ($peakU MiB)"
expect 0 "" -- "$CLI" encode "$W/s" -o "$W/r.relume" $O --memory 64M --threads 2
cmp -s "$W/u.relume" "$W/t.relume" && ok || bad "--memory 1000K --threads 1 differs from --memory 0"
cmp -s "$W/u.relume" "$W/r.relume" && ok || bad "--memory 64M --threads 2 differs from --memory 0"

B=$W/u.relume
expect 0 "format version 2 \(tiled\)" -- "$CLI" info "$B"
expect 0 "^tiles        12 x 12 of 32 px \(144 tiles\)" -- "$CLI" info "$B"
expect 0 "^overview     24x24 \(1/16 of each side\)" -- "$CLI" info "$B"
expect 0 '"tiled": true' -- "$CLI" info "$B" --json
"$CLI" info "$B" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); assert d["version"] == 2 and d["tiling"]["tiles_x"] == 12 and d["header"]["images"] == 12' \
  && ok || bad "info --json of a tiled bundle is not the JSON expected"

# A region of 4 tiles reads the header, the index and those 4 tiles only.
size=$(stat -c %s "$B")
out=$("$CLI" relight "$B" -o "$W/r.png" --light 0.3,0.2,0.9 --region 40,40,40,30 2>&1) && ok || bad "relight --region: $out"
grep -qE "^relit .*r.png under 1 light\(s\): 40x30, .*read [0-9]+ of $size bytes \(4 of 144 tiles\)" <<<"$out" \
  && ok || bad "relight --region says: $out"
read_bytes=$(sed -n 's/.*read \([0-9]*\) of.*/\1/p' <<<"$out")
[ "$read_bytes" -lt $((size / 10)) ] && ok || bad "relight --region read $read_bytes of $size bytes"
expect 0 "^decoded 12 images of 20x16 .*\(1 of 144 tiles\)" -- \
  "$CLI" decode "$B" -o "$W/d" --region 100,100,20,16
python3 - "$W/d" <<'PY' && ok || bad "decode --region wrote no 20x16 images"
import sys, struct, glob
files = sorted(glob.glob(sys.argv[1] + "/*.png"))
assert len(files) == 12, files
for f in files:
    with open(f, "rb") as fh:
        head = fh.read(24)
    w, h = struct.unpack(">II", head[16:24])
    assert (w, h) == (20, 16), (f, w, h)
PY
# The whole image of a tiled bundle; a plain bundle takes --region too.
expect 0 "relit .*: 384x384" -- "$CLI" relight "$B" -o "$W/all.png" --light 0,0,1
expect 0 "" -- "$CLI" encode "$W/s" -o "$W/p.relume" --k 8 --no-eval
expect 0 "PSNR         not evaluated \(--no-eval\)" -- "$CLI" encode "$W/s" -o "$W/p2.relume" --k 8 --no-eval
"$CLI" encode "$W/s" -o "$W/p3.relume" --k 8 --no-eval --json | grep -q '"evaluated": false' && ok \
  || bad "encode --no-eval --json does not say evaluated false"
expect 0 "relit .*: 40x30" -- "$CLI" relight "$W/p.relume" -o "$W/pr.png" --light 0,0,1 --region 40,40,40,30
expect 2 "lies outside the 384x384 image" -- "$CLI" relight "$B" -o "$W/x.png" --light 0,0,1 --region 400,0,10,10
expect 2 "--region must be X,Y,W,H" -- "$CLI" relight "$B" -o "$W/x.png" --light 0,0,1 --region 1,2,3
# eval joins every tile: within 1.5 dB of the untiled bundle at the same settings.
pt=$("$CLI" eval "$W/s" "$B" | sed -n 's/^PSNR *\([0-9.]*\) dB.*/\1/p')
pp=$("$CLI" eval "$W/s" "$W/p.relume" | sed -n 's/^PSNR *\([0-9.]*\) dB.*/\1/p')
echo "eval: tiled (32 px tiles) $pt dB, untiled $pp dB"
awk -v t="$pt" -v p="$pp" 'BEGIN { exit !(t + 0 > 25 && t + 1.5 > p + 0) }' && ok \
  || bad "eval of the tiled bundle: $pt dB against $pp dB untiled"

# export: a PTM written tile by tile, that RTIViewer's layout holds (9 bytes a pixel after the
# header); OpenLIME refused by name, writing nothing.
expect 0 "PTM 1.2 LRGB, 384x384, 12 lights" -- "$CLI" export "$B" --format ptm -o "$W/t.ptm"
python3 - "$W/t.ptm" <<'PY' && ok || bad "export of a tiled bundle wrote no 384x384 PTM"
import sys
b = open(sys.argv[1], "rb").read()
lines = b.split(b"\n", 6)
assert lines[0] == b"PTM_1.2" and lines[1] == b"PTM_FORMAT_LRGB", lines[:2]
assert (int(lines[2]), int(lines[3])) == (384, 384), lines[2:4]
assert len(lines[6]) == 384 * 384 * 9, len(lines[6])
PY
expect 1 "u.relume: a tiled bundle exports as --format ptm" -- "$CLI" export "$B" -o "$W/ol"
[ ! -e "$W/ol" ] && ok || bad "a refused export wrote $W/ol"

echo "cli_tiled: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
