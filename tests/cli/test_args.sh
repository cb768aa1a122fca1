#!/usr/bin/env bash
# relume-cli's option rules (CLI11), its JSON numbers (nlohmann-json), the rate and k limits and
# truncated input images. Usage: test_args.sh CLI WORKDIR
set -u
. "$(dirname "$0")/lib.sh" "$@"

"$CLI" sample "$W/s" --size 32 --theta 4 --phi 5 >/dev/null || bad "sample failed"
"$CLI" encode "$W/s" -o "$W/s.relume" --no-eval >/dev/null || bad "encode failed"

# A scalar option given twice is a usage error (it used to keep the first value silently).
expect 2 "option --k given more than once \('3', then '5'\)" -- "$CLI" encode "$W/s" -o "$W/x.relume" --k 3 --k 5
expect 2 "option --quality given more than once" -- "$CLI" encode "$W/s" -o "$W/x.relume" --quality=30 --quality 40
expect 2 "option -o/--output given more than once" -- "$CLI" decode "$W/s.relume" -o "$W/d1" --output "$W/d2"
[ ! -e "$W/x.relume" ] && ok || bad "a usage error wrote a bundle"
# A valued option without its value; an unknown option, named, also in the --name=value form.
expect 2 "option --k needs a value" -- "$CLI" encode "$W/s" -o "$W/x.relume" --k
expect 2 "unknown option --frobnicate" -- "$CLI" decode "$W/s.relume" -o "$W/d" --frobnicate=3
expect 2 "unknown option -q" -- "$CLI" info "$W/s.relume" -q
# A flag takes an explicit boolean: --json=0 / =false / =off is off (it used to turn JSON on).
expect 0 "^bundle +" -- "$CLI" info "$W/s.relume" --json=0
expect 0 "^bundle +" -- "$CLI" info "$W/s.relume" --json=false
expect 0 "^bundle +" -- "$CLI" info "$W/s.relume" --json=off
expect 0 '^  "path": ' -- "$CLI" info "$W/s.relume" --json=true
expect 0 '^  "path": ' -- "$CLI" info "$W/s.relume" --json
expect 2 "--json: takes no value, or one of 1/0, true/false" -- "$CLI" info "$W/s.relume" --json=maybe
# Repeatable options still repeat; negative numbers are values, not options.
expect 0 "relit" -- "$CLI" relight "$W/s.relume" -o "$W/r.png" --light -0.3,0.2,0.9 --light=0.5,-0.1,0.8
expect 0 "relit" -- "$CLI" relight "$W/s.relume" -o "$W/r.png" --light 0,0,1 --exposure -1

# k: the format's maximum is 255; 256 is a usage error before any data is read.
expect 2 "--k must be an integer from 0 to 255 \(got '256'\)" -- "$CLI" encode "$W/no_such_input" -o "$W/x.relume" --k 256
expect 2 "--k must be an integer from 0 to 255" -- "$CLI" eval "$W/no_such_input" --holdout 3 --k 256

# JSON numbers: u64 in full, doubles round-trip exact (the ratio is input bytes / bundle bytes
# to the last bit; the old writer printed 10 significant digits).
json=$("$CLI" eval "$W/s" "$W/s.relume" --json)
inb=$(sed -n '/"input"/,/}/s/^    "bytes": \([0-9]*\),*$/\1/p' <<<"$json")
bub=$(sed -n '/"bundle"/,/}/s/^    "bytes": \([0-9]*\),*$/\1/p' <<<"$json")
ratio=$(sed -n 's/^  "ratio": \([0-9.e+-]*\),*$/\1/p' <<<"$json")
[ "$bub" = "$(stat -c %s "$W/s.relume")" ] && ok || bad "bundle bytes '$bub' is not the file size"
awk -v r="$ratio" -v a="$inb" -v b="$bub" 'BEGIN { exit !(r != "" && r + 0 == a / b) }' && ok ||
  bad "json ratio '$ratio' does not read back as $inb / $bub"
expect 0 '"coeff_bytes": [0-9]+' -- "$CLI" encode "$W/s" -o "$W/j.relume" --profile paper --json

# Rate control with rates beyond 0.25..12 bits: a stated warning, and no wrong "raise --k".
out=$("$CLI" encode "$W/s" -o "$W/rc.relume" --profile paper --rb 0 --ra 12 --target-psnr 25 2>&1); rc=$?
[ $rc -eq 0 ] && ok || bad "rate control with --rb 0 --ra 12 exited $rc: $out"
grep -q "warning: R_B 0.00 bits is outside the range rate control moves the rates in" <<<"$out" && ok ||
  bad "no warning for --rb 0 under rate control: $out"
grep -q "raise --k" <<<"$out" && bad "rate control said 'raise --k' for a reachable target: $out" || ok
grep -q "rate control to 25.00 dB: [0-9]* trial encodes, chose R_B" <<<"$out" && ok || bad "no rate control line: $out"

# Truncated images are bad input naming the file (a JPEG cut short used to encode, mostly grey).
mkdir -p "$W/jpg"
: >"$W/jpg/lights.lp.tmp"
n=0
while read -r name x y z; do
  [ -n "${z:-}" ] || continue
  oiiotool "$W/s/$name" -o "$W/jpg/${name%.png}.jpg" 2>/dev/null || { bad "oiiotool cannot write JPEG"; break; }
  echo "${name%.png}.jpg $x $y $z" >>"$W/jpg/lights.lp.tmp"
  n=$((n + 1))
done <"$W/s/lights.lp"
{ echo "$n"; cat "$W/jpg/lights.lp.tmp"; } >"$W/jpg/lights.lp" && rm "$W/jpg/lights.lp.tmp"
expect 0 "PSNR" -- "$CLI" encode "$W/jpg" -o "$W/jpg.relume"
victim=$(sed -n 3p "$W/jpg/lights.lp" | cut -d' ' -f1)
full=$(stat -c %s "$W/jpg/$victim")
cp "$W/jpg/$victim" "$W/whole.jpg"
for frac in 40 70 90; do
  head -c $((full * frac / 100)) "$W/whole.jpg" >"$W/jpg/$victim"
  expect 1 "$victim" -- "$CLI" encode "$W/jpg" -o "$W/cut.relume"
  [ ! -e "$W/cut.relume" ] && ok || bad "a truncated JPEG left a bundle"
done
cp "$W/s/$(sed -n 2p "$W/s/lights.lp" | cut -d' ' -f1)" "$W/p.png"
mkdir -p "$W/png" && cp "$W"/s/* "$W/png/"
pv=$(sed -n 2p "$W/png/lights.lp" | cut -d' ' -f1)
head -c $(($(stat -c %s "$W/png/$pv") / 2)) "$W/p.png" >"$W/png/$pv"
expect 1 "$pv" -- "$CLI" encode "$W/png" -o "$W/cut.relume"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
