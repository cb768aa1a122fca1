#!/usr/bin/env bash
# relume-cli relight --mode normals|specular|raking: exit codes, messages and outputs.
# Usage: test_relight_modes.sh CLI WORKDIR
set -u
. "$(dirname "$0")/lib.sh" "$@"

expect 0 "wrote 48 images" -- "$CLI" sample "$W/s" --size 48 --theta 6 --phi 8
expect 0 "" -- "$CLI" encode "$W/s" -o "$W/s.relume"
B=$W/s.relume

expect 2 "--mode must be relit, normals, specular or raking, got 'shiny'" -- \
  "$CLI" relight "$B" -o "$W/x.png" --mode shiny
expect 2 "--light does not go with --mode raking" -- \
  "$CLI" relight "$B" -o "$W/x.png" --mode raking --light 0,0,1
expect 2 "--light does not go with --mode normals" -- \
  "$CLI" relight "$B" -o "$W/x.png" --mode normals --light 0,0,1
expect 2 "give at least one --light" -- "$CLI" relight "$B" -o "$W/x.png" --mode specular
expect 2 "go with --mode raking" -- "$CLI" relight "$B" -o "$W/x.png" --light 0,0,1 --elevation 10
expect 2 "go with --mode specular" -- \
  "$CLI" relight "$B" -o "$W/x.png" --mode raking --specular-exponent 9
expect 2 "--elevation must be" -- "$CLI" relight "$B" -o "$W/x.png" --mode raking --elevation 95
expect 2 "normal map: give OUT.png" -- "$CLI" relight "$B" -o "$W/x.exr" --mode normals
[ ! -e "$W/x.png" ] && ok || bad "a refused command wrote $W/x.png"
expect 1 "missing.relume" -- "$CLI" relight "$W/missing.relume" -o "$W/x.png" --mode normals
[ ! -e "$W/x.png" ] && ok || bad "a failed command wrote $W/x.png"

expect 0 "^normals .*n.png from 47 of 48 lights: 48x48" -- \
  "$CLI" relight "$B" -o "$W/n.png" --mode normals --normal-lights 47
[ -s "$W/n.png" ] && ok || bad "no normal map written"
expect 0 "^specular .*sp.png under 1 light" -- "$CLI" relight "$B" -o "$W/sp.png" --mode specular \
  --light 0.3,0.2,0.9 --specular-exponent 30 --specular-strength 1
expect 0 "^raking .*rk.png under 1 light" -- "$CLI" relight "$B" -o "$W/rk.png" --mode raking \
  --elevation 10 --azimuth 45 --contrast 1.5
expect 0 "^relit " -- "$CLI" relight "$B" -o "$W/r.png" --light 0.3,0.2,0.9
for f in sp rk r; do [ -s "$W/$f.png" ] && ok || bad "no $f.png written"; done
ls "$W"/*.tmp* >/dev/null 2>&1 && bad "temporary files left in $W" || ok

echo "relight modes: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
