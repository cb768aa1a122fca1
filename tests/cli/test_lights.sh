#!/usr/bin/env bash
# relume-cli lights: light directions from the sample scene's black glossy reference sphere.
# Usage: test_lights.sh CLI WORKDIR
set -u
. "$(dirname "$0")/lib.sh" "$@"
# max_error TRUTH.lp FOUND.lp: the largest angle (degrees) between the two files' directions of
# the same image (by file name), over lights above 15 degrees of elevation; and how many were compared.
max_error() {
  awk 'FNR == 1 { next }
       { k = $1; sub(/.*\//, "", k) }
       NR == FNR { x[k] = $2; y[k] = $3; z[k] = $4; next }
       (k in x) && z[k] > sin(15 * 3.14159265 / 180) {
         d = x[k] * $2 + y[k] * $3 + z[k] * $4; if (d > 1) d = 1
         a = atan2(sqrt(1 - d * d), d) * 180 / 3.14159265; if (a > m) m = a; n++ }
       END { printf "%.3f %d\n", m, n }' "$1" "$2"
}

out=$("$CLI" sample "$W/s" --size 112 --theta 4 --phi 3 --sphere)
grep -q "wrote 12 images" <<<"$out" && ok || bad "sample --sphere: $out"
circle=$(sed -n 's/^reference sphere at \([0-9.]*\),\([0-9.]*\) radius \([0-9.]*\) pixels.*/\1,\2,\3/p' <<<"$out")
[ -n "$circle" ] && ok || bad "sample --sphere did not say where the sphere is: $out"

# An image where the sphere shows no highlight (all black) is reported and left out.
oiiotool --create 112x112 3 -d uint8 -o "$W/s/zz_dark.png" || bad "oiiotool failed"
expect 0 "wrote $W/l.lp: 12 of 13 images" -- "$CLI" lights "$W/s" --sphere "$circle" -o "$W/l.lp"
expect 0 "no highlight found in 1 of 13 images \(left out of" -- "$CLI" lights "$W/s" --sphere "$circle" -o "$W/l.lp"
expect 0 "zz_dark.png: no bright spot on the sphere" -- "$CLI" lights "$W/s" --sphere "$circle" -o "$W/l.lp"
[ "$(head -n1 "$W/l.lp")" = "12" ] && ok || bad "l.lp does not start with 12"
grep -q zz_dark "$W/l.lp" && bad "the dark image is in l.lp" || ok
read -r err n < <(max_error "$W/s/lights.lp" "$W/l.lp")
if [ "$n" -ge 9 ] && awk -v e="$err" 'BEGIN { exit !(e < 2) }'; then ok; else bad "given circle: max error $err deg over $n lights"; fi
echo "lights, given circle: max error $err deg over $n lights above 15 degrees"

# --sphere auto finds the circle (and says so); the lights it gives stay close.
expect 0 "^sphere [0-9.]+,[0-9.]+ radius [0-9.]+ \(found on the" -- "$CLI" lights "$W/s" --sphere auto -o "$W/a.lp"
read -r err n < <(max_error "$W/s/lights.lp" "$W/a.lp")
if [ "$n" -ge 9 ] && awk -v e="$err" 'BEGIN { exit !(e < 4) }'; then ok; else bad "auto: max error $err deg over $n lights"; fi
echo "lights, --sphere auto: max error $err deg over $n lights above 15 degrees"
# Files rather than a folder, and a .lp elsewhere: names relative to the .lp.
mkdir -p "$W/out"
expect 0 "wrote $W/out/f.lp: 2 of 2 images" -- "$CLI" lights "$W/s/img_000_000.png" "$W/s/img_001_002.png" --sphere "$circle" -o "$W/out/f.lp"
grep -q '^../s/img_000_000.png ' "$W/out/f.lp" && ok || bad "f.lp names: $(cat "$W/out/f.lp")"

# Usage errors (exit 2) and bad input (exit 1), no file written.
expect 2 "--sphere must be X,Y,R" -- "$CLI" lights "$W/s" --sphere 10,20 -o "$W/x.lp"
expect 2 "--sphere must be X,Y,R" -- "$CLI" lights "$W/s" --sphere a,b,c -o "$W/x.lp"
expect 2 "--sphere must be X,Y,R" -- "$CLI" lights "$W/s" --sphere 10,20,-3 -o "$W/x.lp"
expect 2 "--sphere must be X,Y,R" -- "$CLI" lights "$W/s" --sphere 10,20,30,40 -o "$W/x.lp"
expect 2 "missing --sphere" -- "$CLI" lights "$W/s" -o "$W/x.lp"
expect 2 "missing -o" -- "$CLI" lights "$W/s" --sphere auto
expect 2 "expected IMAGES" -- "$CLI" lights --sphere auto -o "$W/x.lp"
expect 2 "unknown option --bogus" -- "$CLI" lights "$W/s" --sphere auto -o "$W/x.lp" --bogus
expect 1 "does not fit in the 112x112 images" -- "$CLI" lights "$W/s" --sphere 100,100,30 -o "$W/x.lp"
expect 1 "nope.png: no such file" -- "$CLI" lights "$W/nope.png" --sphere auto -o "$W/x.lp"
expect 1 "no image has a usable highlight" -- "$CLI" lights "$W/s/zz_dark.png" --sphere "$circle" -o "$W/x.lp"
[ -e "$W/x.lp" ] && bad "a failed run left $W/x.lp" || ok

echo "lights: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
