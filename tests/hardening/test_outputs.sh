#!/usr/bin/env bash
# Outputs are atomic and encoding is deterministic, checked on the relume-cli executable.
# Usage: test_outputs.sh CLI WORKDIR
#  - the same input encoded twice (separate processes, 1 and 2 threads) gives identical bundles;
#    decoding twice gives identical images;
#  - a run that fails while writing (a file size limit, so write() fails with EFBIG as on a full
#    disk) exits 1, leaves the previous bundle / images intact and removes its temporary file;
#  - a run killed with SIGKILL at various moments of encode, decode and relight leaves every
#    target either as it was or complete, never partial, and no other file. A killed process
#    cannot remove its temporary file, so one may remain; it must carry the documented name
#    .<stem>.relume-tmp-<pid>-<n>-<stamp><ext> beside its target (counted, not failed).
set -u
CLI=$1
W=$2
rm -rf "$W" && mkdir -p "$W"
pass=0 fail=0 leftovers=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
sum() { md5sum <"$1" | cut -d' ' -f1; }
temps() { find "$1" -maxdepth 1 -name '.*.relume-tmp-*' -printf '%f\n'; }
# listing DIR: the names in DIR other than documented temporaries.
listing() { find "$1" -mindepth 1 -maxdepth 1 ! -name '.*.relume-tmp-*' -printf '%f\n' | sort; }
# sums DIR: "name sum" of every file.
sums() { (cd "$1" && md5sum -- * | awk '{ print $2, $1 }' | sort); }
# images_ok DIR OLD_DIR NEW_DIR: every file of DIR equals the one in OLD_DIR or in NEW_DIR.
images_ok() {
  join <(sums "$1") <(sums "$2") | join - <(sums "$3") | awk '$2 != $3 && $2 != $4 { n++ } END { exit n > 0 }' &&
    [ "$(listing "$1")" = "$(listing "$2")" ]
}

"$CLI" sample "$W/s" --size 96 --theta 6 --phi 8 >/dev/null || { echo "sample failed"; exit 1; }

# ---- determinism ----
"$CLI" encode "$W/s" -o "$W/a1.relume" --no-eval --threads 1 >/dev/null &&
  "$CLI" encode "$W/s" -o "$W/a2.relume" --no-eval --threads 2 >/dev/null &&
  "$CLI" encode "$W/s/lights.lp" -o "$W/a3.relume" --no-eval >/dev/null || bad "encode failed"
cmp -s "$W/a1.relume" "$W/a2.relume" && ok || bad "bundles differ between 1 and 2 threads"
cmp -s "$W/a1.relume" "$W/a3.relume" && ok || bad "bundles differ between two runs"
"$CLI" encode "$W/s" -o "$W/p1.relume" --target-psnr 30 --no-eval --threads 1 >/dev/null &&
  "$CLI" encode "$W/s" -o "$W/p2.relume" --target-psnr 30 --no-eval --threads 2 >/dev/null ||
  bad "encode --target-psnr failed"
cmp -s "$W/p1.relume" "$W/p2.relume" && ok || bad "rate-controlled bundles differ between runs"
"$CLI" encode "$W/s" -o "$W/b.relume" --k 4 --rb 2 --no-eval >/dev/null || bad "encode b failed"
cmp -s "$W/a1.relume" "$W/b.relume" && bad "different settings gave the same bundle" || ok
"$CLI" decode "$W/a1.relume" -o "$W/dA" >/dev/null &&
  "$CLI" decode "$W/a1.relume" -o "$W/dA2" --threads 1 >/dev/null || bad "decode failed"
diff -r "$W/dA" "$W/dA2" >/dev/null && ok || bad "two decodes of one bundle differ"
"$CLI" decode "$W/b.relume" -o "$W/dB" >/dev/null || bad "decode b failed"
"$CLI" relight "$W/a1.relume" -o "$W/rA.png" --light 0.3,0.2,0.9 >/dev/null &&
  "$CLI" relight "$W/b.relume" -o "$W/rB.png" --light 0.3,0.2,0.9 >/dev/null || bad "relight failed"
images_ok "$W/dA" "$W/dA" "$W/dB" && ! images_ok "$W/dB" "$W/dA" "$W/dA" && ok ||
  bad "the two decodes do not differ (the checks below would prove nothing)"

# ---- failure while writing: RLIMIT_FSIZE with SIGXFSZ ignored, so write() returns EFBIG ----
limited() { (trap '' XFSZ; ulimit -f "$1"; exec "${@:2}") >"$W/limited.log" 2>&1; }
mkdir -p "$W/f" && cp "$W/a1.relume" "$W/f/t.relume" && cp "$W/rA.png" "$W/f/r.png"
before=$(listing "$W/f")
limited 4 "$CLI" encode "$W/s" -o "$W/f/t.relume" --k 4 --rb 2 --no-eval
rc=$?
[ "$rc" -eq 1 ] && ok || bad "encode over the size limit exited $rc: $(cat "$W/limited.log")"
grep -q "t.relume" "$W/limited.log" && ok || bad "the failed encode does not name the file: $(cat "$W/limited.log")"
cmp -s "$W/f/t.relume" "$W/a1.relume" && ok || bad "a failed encode changed the previous bundle"
limited 4 "$CLI" relight "$W/b.relume" -o "$W/f/r.png" --light 0.3,0.2,0.9
rc=$?
[ "$rc" -eq 1 ] && ok || bad "relight over the size limit exited $rc: $(cat "$W/limited.log")"
cmp -s "$W/f/r.png" "$W/rA.png" && ok || bad "a failed relight changed the previous image ($(stat -c %s "$W/f/r.png") bytes)"
[ "$(listing "$W/f")" = "$before" ] && [ -z "$(temps "$W/f")" ] && ok ||
  bad "failed writes left $(temps "$W/f") $(listing "$W/f")"
cp -r "$W/dA" "$W/dF"
limited 8 "$CLI" decode "$W/b.relume" -o "$W/dF"
rc=$?
[ "$rc" -eq 1 ] && ok || bad "decode over the size limit exited $rc: $(cat "$W/limited.log")"
images_ok "$W/dF" "$W/dA" "$W/dB" && ok || bad "a failed decode left partial images"
[ -z "$(temps "$W/dF")" ] && ok || bad "a failed decode left $(temps "$W/dF")"

# ---- killed in the middle of a write: the same limit with SIGXFSZ's default action ----
killed_writing() { (ulimit -f "$1"; exec "${@:2}") >/dev/null 2>&1; }
mkdir -p "$W/x" && cp "$W/a1.relume" "$W/x/t.relume" && cp "$W/rA.png" "$W/x/r.png"
killed_writing 4 "$CLI" encode "$W/s" -o "$W/x/t.relume" --k 4 --rb 2 --no-eval
rc=$?
[ "$rc" -gt 128 ] && ok || bad "encode over the size limit was not killed (exit $rc)"
cmp -s "$W/x/t.relume" "$W/a1.relume" && ok || bad "an encode killed mid-write changed the previous bundle"
killed_writing 4 "$CLI" relight "$W/b.relume" -o "$W/x/r.png" --light 0.3,0.2,0.9
cmp -s "$W/x/r.png" "$W/rA.png" && ok || bad "a relight killed mid-write changed the previous image"
left=$(temps "$W/x")
[ "$(listing "$W/x")" = "$(printf 'r.png\nt.relume')" ] && ok || bad "killed writes left $(listing "$W/x")"
echo "killed mid-write: left $(wc -w <<<"$left") temporary file(s): $left"
leftovers=$((leftovers + $(wc -w <<<"$left")))

# ---- SIGKILL at various moments ----
# killed DELAY CMD...: runs CMD, kills it with SIGKILL after DELAY seconds (if still running).
killed() {
  local delay=$1
  shift
  "$@" >/dev/null 2>&1 &
  local pid=$!
  sleep "$delay"
  kill -KILL "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
}
count_temps() {
  local t
  t=$(temps "$1")
  [ -z "$t" ] && return
  leftovers=$((leftovers + $(wc -l <<<"$t")))
  rm -f "$1"/.*.relume-tmp-*
}
mkdir -p "$W/k"
for delay in 0.02 0.1 0.25 0.5; do
  cp "$W/a1.relume" "$W/k/t.relume" && cp "$W/rA.png" "$W/k/r.png"
  before=$(listing "$W/k")
  killed "$delay" "$CLI" encode "$W/s" -o "$W/k/t.relume" --k 4 --rb 2 --no-eval
  cmp -s "$W/k/t.relume" "$W/a1.relume" || cmp -s "$W/k/t.relume" "$W/b.relume" && ok ||
    bad "encode killed after $delay s left a partial bundle"
  killed "$delay" "$CLI" relight "$W/b.relume" -o "$W/k/r.png" --light 0.3,0.2,0.9
  cmp -s "$W/k/r.png" "$W/rA.png" || cmp -s "$W/k/r.png" "$W/rB.png" && ok ||
    bad "relight killed after $delay s left a partial image"
  [ "$(listing "$W/k")" = "$before" ] && ok || bad "killed runs left $(listing "$W/k")"
  count_temps "$W/k"

  rm -rf "$W/dK" && cp -r "$W/dA" "$W/dK"
  killed "$delay" "$CLI" decode "$W/b.relume" -o "$W/dK"
  images_ok "$W/dK" "$W/dA" "$W/dB" && ok || bad "decode killed after $delay s left partial images"
  count_temps "$W/dK"
done

echo "$pass passed, $fail failed; killed runs left $leftovers temporary file(s) named .<stem>.relume-tmp-* (removed)"
[ "$fail" -eq 0 ]
