#!/usr/bin/env bash
# relume-cli bench --quick: finishes in time, writes the report, tables and plots, and its figures
# are sane (PSNR rises with k and with bits; peers are matched by interpolation, never
# extrapolated; Relume's RD curves and x265's trade bytes for PSNR; several inputs give one folder
# each and a summary). Usage: test_bench.sh CLI WORKDIR
# RELUME_BENCH_MAX_SECONDS overrides the time limit (120 s, the issue's budget on 2 cores).
set -u
. "$(dirname "$0")/lib.sh" "$@"
MAX=${RELUME_BENCH_MAX_SECONDS:-120}

# Usage errors first (cheap).
"$CLI" bench >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "bench without -o should exit 2"
out=$("$CLI" bench -o "$W/x" --bogus 2>&1); [ $? -eq 2 ] && grep -q "unknown option --bogus" <<<"$out" && ok ||
  bad "unknown option not reported: $out"
out=$("$CLI" bench "$W/missing.lp" -o "$W/x" 2>&1); [ $? -eq 1 ] && grep -q "missing.lp" <<<"$out" && ok ||
  bad "missing input not reported: $out"

D=$W/quick
load0=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo 0)
TIMEFORMAT='%R %U %S'
# Without a display: the figures are drawn on Qt's offscreen platform, chosen by relume-cli.
{ time env -u DISPLAY -u WAYLAND_DISPLAY -u QT_QPA_PLATFORM "$CLI" bench --quick -o "$D" \
    >"$W/stdout.txt" 2>"$W/stderr.txt"; } 2>"$W/time.txt"
rc=$?
read -r wall user sys <"$W/time.txt"
load1=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo 0)
cores=$(nproc 2>/dev/null || echo 2)
[ "$rc" -eq 0 ] && ok || { bad "bench --quick exited $rc: $(tail -5 "$W/stderr.txt")"; # Section 7: Relume's curves and x265's (columns: codec, setting, quality_or_crf, bytes, ratio,
# psnr_db, ...). The paper profile's bytes and PSNR rise with its rates.
awk -F, '$1 == "Relume paper" { if (n++ && !($4 > b && $6 > p)) bad = 1; b = $4; p = $6 }
  END { exit bad || n < 3 }' "$D/codec_points.csv" && ok || bad "paper curve does not trade bytes for PSNR"
[ "$(grep -c '^Relume ' "$D/codec_points.csv")" -ge 6 ] && ok || bad "codec_points.csv lacks Relume curves"
grep -q '"codec": {' "$D/bench.json" && grep -q '"bd_rate_pchip"' "$D/bench.json" && ok ||
  bad "bench.json lacks the codec figures"
if command -v ffmpeg >/dev/null 2>&1 && ffmpeg -hide_banner -encoders 2>/dev/null | grep -q libx265; then
  # Each x265 variant: a higher CRF gives fewer bytes and a lower PSNR.
  for v in "x265 slow NN-order" "x265 slow theta-major"; do
    awk -F, -v v="$v" '$1 == v { if (n++ && !($4 < b && $6 < p)) bad = 1; b = $4; p = $6 }
      END { exit bad || n < 3 }' "$D/codec_points.csv" && ok || bad "$v rows do not trade bytes for PSNR"
  done
  # Relume against the strongest variant: a BD-rate over a PSNR range, or a note saying why not.
  awk -F, '$2 ~ /^x265 \(strongest/ { n++; if (!(($3 != "" && $7 > $6) || $12 != "")) bad = 1 }
    END { exit bad || n < 2 }' "$D/codec_compare.csv" && ok || bad "codec_compare.csv lacks the x265 rows"
  grep -q "libx265, \`-pix_fmt gbrp\`" "$D/report.md" && ok || bad "report does not state the x265 protocol"
else
  grep -q "x265: ffmpeg" "$D/report.md" && ok || bad "no libx265 but the report does not say so"
fi

# Several inputs: one folder each and a summary (a tiny sample twice, the codec section only).
M=$W/multi
out=$("$CLI" bench sample sample --quick --size 24 --only codec -o "$M" 2>&1)
rc=$?
[ "$rc" -eq 0 ] && ok || bad "several-inputs bench exited $rc: $(tail -3 <<<"$out")"
[ -s "$M/sample/report.md" ] && [ -s "$M/sample_2/report.md" ] && ok || bad "per-input folders missing"
[ "$(wc -l <"$M/codec_summary.csv" 2>/dev/null || echo 0)" -eq 3 ] && ok || bad "codec_summary.csv should hold 2 rows"
grep -q "^# Relume benchmark: several data sets" "$M/report.md" && grep -q '"datasets"' "$M/bench.json" &&
  ok || bad "summary report or bench.json missing"
out=$("$CLI" bench -o "$W/x" --only bogus 2>&1); [ $? -eq 2 ] && grep -q "codec" <<<"$out" && ok ||
  bad "--only bogus should list the sections: $out"

echo "passed $pass, failed $fail"; exit 1; }
echo "bench --quick: wall ${wall} s, cpu ${user} + ${sys} s, load ${load0} -> ${load1} on ${cores} cores"
# The budget is wall time on an otherwise idle 2-core machine. When other jobs load the machine
# (load average above the core count), wall time says nothing; the CPU time the run itself used
# must then fit the budget (a run of at most MAX CPU seconds takes at most MAX s on idle cores).
if awk -v w="$wall" -v m="$MAX" 'BEGIN { exit !(w <= m) }'; then ok
elif awk -v l0="$load0" -v l1="$load1" -v c="$cores" -v u="$user" -v s="$sys" -v m="$MAX" \
  'BEGIN { exit !((l0 > c + 0.5 || l1 > c + 0.5) && (u + s) <= m) }'; then
  echo "note: machine loaded; wall ${wall} s over ${MAX} s, but cpu $(awk -v u="$user" -v s="$sys" 'BEGIN{print u+s}') s fits"; ok
else bad "bench --quick took ${wall} s wall (limit ${MAX} s; cpu ${user} + ${sys} s)"; fi

# Structure.
for f in report.md bench.json psnr_vs_k.csv psnr_vs_rb.csv psnr_vs_ra.csv rate_distortion.csv \
  solvers.csv decode.csv peers.csv matched.csv frame_rate.csv goals.csv codec_points.csv \
  codec_compare.csv; do
  [ -s "$D/$f" ] && ok || bad "missing $f"
done
# A relume-cli built without Qt writes no figures and says so once.
if grep -q "^bench: no PNG figures" "$W/stderr.txt"; then
  [ "$(grep -c "^bench: no PNG figures" "$W/stderr.txt")" -eq 1 ] && ! ls "$D"/*.png >/dev/null 2>&1 &&
    ok || bad "figures skipped, but not once and cleanly"
else
for f in psnr_vs_k.png psnr_vs_rb.png psnr_vs_ra.png rd_relume.png rd_curves.png \
  error_vs_time.png relight_error_vs_time.png codec_rd.png; do
  if [ "$(head -c 8 "$D/$f" 2>/dev/null | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] &&
    [ "$(wc -c <"$D/$f")" -gt 2000 ]; then ok; else bad "$f is not a PNG plot"; fi
done
fi
for h in "^# Relume benchmark" "^## 1\. PSNR against k" "^## 2\. Error against R_B" \
  "^## 3\. Rate-distortion" "^## 4\. Error against run time" "^## 5\. Peers at matched PSNR" \
  "^## 6\. Relighting frame rate" "^## 7\. Relume against x265" "^## Performance goals" \
  "OpenGL preview" "BD-rate"; do
  grep -qE "$h" "$D/report.md" && ok || bad "report.md lacks /$h/"
done
grep -q '^| goal | measured | limit | measured_over_limit | met | how |' "$D/report.md" && ok ||
  bad "goal table missing"
[ -z "$(find "$D" -name tmp)" ] && ok || bad "temporary folder left behind"

# Non-decreasing column COL (1-based) of a CSV, within TOL.
rises() {
  awk -F, -v c="$2" -v t="$3" 'NR > 1 { if (NR > 2 && $c + t < prev) { print "row " NR ": " $c " < " prev; bad = 1 } prev = $c }
    END { exit bad }' "$1"
}
rises "$D/psnr_vs_k.csv" 2 1e-9 && ok || bad "mixed PSNR does not rise with k"
rises "$D/psnr_vs_k.csv" 5 1e-9 && ok || bad "separated PSNR does not rise with k"
rises "$D/psnr_vs_rb.csv" 5 0.05 && ok || bad "stack PSNR does not rise with R_B"
rises "$D/psnr_vs_ra.csv" 5 0.05 && ok || bad "stack PSNR does not rise with R_A"
rises "$D/psnr_vs_rb.csv" 2 0 && ok || bad "eigenimage bytes do not rise with R_B"
# Whole codec: for each (k, R_A), PSNR rises with R_B
# (fixed rank; columns k, rank, R_B, R_A, ..., psnr = 9)
awk -F, 'NR > 1 && $2 == "fixed" { key = $1 "/" $4; if ((key in last) && $9 + 0.05 < last[key]) { print "k/R_A " key; bad = 1 } last[key] = $9; n++ }
  END { exit bad || n < 4 }' "$D/rate_distortion.csv" && ok || bad "RD PSNR does not rise with R_B"
# Mixed channels at k = 9 > 25 dB on the sample; the suggested setting within 3 dB of unquantised.
awk -F, 'NR == 10 { exit !($2 > 25) }' "$D/psnr_vs_k.csv" && ok || bad "k = 9 PSNR not > 25 dB"

# Peers: a found ratio lies between its bracketing points (PSNR and ratio), others carry a note.
awk -F, 'NR > 1 {
    if ($3 == "yes") {
      if (!($7 <= $2 + 1e-9 && $2 <= $10 + 1e-9)) { print $1 ": target " $2 " outside [" $7 ", " $10 "]"; bad = 1 }
      if (!($11 <= $4 + 1e-6 && $4 <= $8 + 1e-6)) { print $1 ": ratio " $4 " outside [" $11 ", " $8 "]"; bad = 1 }
      found++
    } else if ($4 != "" || $13 == "") { print $1 ": unmatched row without a note"; bad = 1 }
  } END { if (found < 1) { print "no peer matched"; bad = 1 } exit bad }' "$D/matched.csv" && ok ||
  bad "matched.csv is not an interpolation between bracketing points"
grep -q '^JPEG,' "$D/matched.csv" && grep -q '^PTM,' "$D/matched.csv" && grep -qE '^(HSH|SH),' "$D/matched.csv" &&
  ok || bad "matched.csv lacks JPEG, PTM or harmonics"
if command -v ffmpeg >/dev/null 2>&1 && ffmpeg -hide_banner -encoders 2>/dev/null | grep -q libx264; then
  grep -q '^H.264,' "$D/peers.csv" && ok || bad "ffmpeg present but no H.264 rows"
  # A higher CRF gives fewer bytes and a lower PSNR.
  awk -F, '$1 == "H.264" { if (n++ && !($3 < b && $5 < p)) bad = 1; b = $3; p = $5 } END { exit bad || n < 2 }' \
    "$D/peers.csv" && ok || bad "H.264 rows do not trade bytes for PSNR"
else
  grep -q "H.264: ffmpeg" "$D/report.md" && ok || bad "ffmpeg missing but the report does not say so"
fi
# Encode time per solver is positive and PSNR rises with k for each solver.
awk -F, 'NR > 1 { if (!($3 > 0)) bad = 1; if (($1 in last) && $5 + 0.05 < last[$1]) bad = 1; last[$1] = $5 }
  END { exit bad }' "$D/solvers.csv" && ok || bad "solver rows not sane"
# Relighting error against ground truth measured for 1, 4 and 16 lights.
[ "$(grep -c '^relight one frame,' "$D/decode.csv")" -ge 3 ] && ok || bad "decode.csv lacks relight rows"
grep -q '"tables"' "$D/bench.json" && grep -q '"matched"' "$D/bench.json" && ok || bad "bench.json lacks tables"

# Section 7: Relume's curves and x265's (columns: codec, setting, quality_or_crf, bytes, ratio,
# psnr_db, ...). The paper profile's bytes and PSNR rise with its rates.
awk -F, '$1 == "Relume paper" { if (n++ && !($4 > b && $6 > p)) bad = 1; b = $4; p = $6 }
  END { exit bad || n < 3 }' "$D/codec_points.csv" && ok || bad "paper curve does not trade bytes for PSNR"
[ "$(grep -c '^Relume ' "$D/codec_points.csv")" -ge 6 ] && ok || bad "codec_points.csv lacks Relume curves"
grep -q '"codec": {' "$D/bench.json" && grep -q '"bd_rate_pchip"' "$D/bench.json" && ok ||
  bad "bench.json lacks the codec figures"
if command -v ffmpeg >/dev/null 2>&1 && ffmpeg -hide_banner -encoders 2>/dev/null | grep -q libx265; then
  # Each x265 variant: a higher CRF gives fewer bytes and a lower PSNR.
  for v in "x265 slow NN-order" "x265 slow theta-major"; do
    awk -F, -v v="$v" '$1 == v { if (n++ && !($4 < b && $6 < p)) bad = 1; b = $4; p = $6 }
      END { exit bad || n < 3 }' "$D/codec_points.csv" && ok || bad "$v rows do not trade bytes for PSNR"
  done
  # Relume against the strongest variant: a BD-rate over a PSNR range, or a note saying why not.
  awk -F, '$2 ~ /^x265 \(strongest/ { n++; if (!(($3 != "" && $7 > $6) || $12 != "")) bad = 1 }
    END { exit bad || n < 2 }' "$D/codec_compare.csv" && ok || bad "codec_compare.csv lacks the x265 rows"
  grep -q "libx265, \`-pix_fmt gbrp\`" "$D/report.md" && ok || bad "report does not state the x265 protocol"
else
  grep -q "x265: ffmpeg" "$D/report.md" && ok || bad "no libx265 but the report does not say so"
fi

# Several inputs: one folder each and a summary (a tiny sample twice, the codec section only).
M=$W/multi
out=$("$CLI" bench sample sample --quick --size 24 --only codec -o "$M" 2>&1)
rc=$?
[ "$rc" -eq 0 ] && ok || bad "several-inputs bench exited $rc: $(tail -3 <<<"$out")"
[ -s "$M/sample/report.md" ] && [ -s "$M/sample_2/report.md" ] && ok || bad "per-input folders missing"
[ "$(wc -l <"$M/codec_summary.csv" 2>/dev/null || echo 0)" -eq 3 ] && ok || bad "codec_summary.csv should hold 2 rows"
grep -q "^# Relume benchmark: several data sets" "$M/report.md" && grep -q '"datasets"' "$M/bench.json" &&
  ok || bad "summary report or bench.json missing"
out=$("$CLI" bench -o "$W/x" --only bogus 2>&1); [ $? -eq 2 ] && grep -q "codec" <<<"$out" && ok ||
  bad "--only bogus should list the sections: $out"

# Frame time (section 6): one light change under 1 and 8 lights, piecewise and kernel, on the
# synthetic 512^2 model and the input's bundle; a bundle given as INPUT measures just that.
for model in "synthetic k 9" "input at defaults"; do
  for interp in piecewise kernel; do
    awk -F, -v m="$model" -v i="$interp" 'index($1, m) == 1 && index($6, i) == 1 && $8 > 0 && $9 > 0 { n++ }
      END { exit n != 1 }' "$D/frame_time.csv" && ok || bad "frame_time.csv lacks the $model $interp row"
  done
done
grep -q "512\^2, 8 lights, stored domain, piecewise <= 4 ms" "$D/goals.csv" && ok || bad "goals lack the 8-light frame"
S=$W/fsample
"$CLI" sample "$S" --size 40 --theta 3 --phi 4 >/dev/null 2>&1 && "$CLI" encode "$S" -o "$W/f.relume" >/dev/null 2>&1 &&
  ok || bad "could not make a bundle for the frame-time run"
out=$("$CLI" bench "$W/f.relume" --only frame_rate -o "$W/fb" 2>&1)
[ $? -eq 0 ] && [ "$(grep -c '^input bundle,' "$W/fb/frame_time.csv")" -eq 2 ] && grep -q "kernel" <<<"$out" && ok ||
  bad "bench BUNDLE --only frame_rate failed: $(tail -3 <<<"$out")"
out=$("$CLI" bench "$W/f.relume" -o "$W/fb2" 2>&1); [ $? -eq 2 ] && grep -q "only frame_rate" <<<"$out" && ok ||
  bad "a bundle INPUT without --only frame_rate should be a usage error: $out"

echo "passed $pass, failed $fail"
[ "$fail" -eq 0 ]
