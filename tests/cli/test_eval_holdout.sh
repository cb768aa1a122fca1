#!/usr/bin/env bash
# relume-cli eval INPUT --holdout N: the held-out evaluation's contract.
# Usage: test_eval_holdout.sh CLI WORKDIR
set -u
. "$(dirname "$0")/lib.sh" "$@"
"$CLI" sample "$W/s" --size 32 --theta 6 --phi 8 >/dev/null || bad "sample"
# 48 lights, every 6th held out: 8 held out, 40 kept; a table row per held-out image.
expect 0 "8 held out, 40 kept" -- "$CLI" eval "$W/s" --holdout 6 --threads 2
expect 0 "^img_000_000.png +[0-9.]+ +[0-9.]+" -- "$CLI" eval "$W/s" --holdout 6 --threads 2
expect 0 '"held_out": 8' -- "$CLI" eval "$W/s" --holdout 6 --threads 2 --json
expect 0 '"hsh16": [0-9.]+' -- "$CLI" eval "$W/s" --holdout 6 --threads 2 --json --quality 30
# Usage errors: a stride under 2, a bundle given as well, an unknown option.
expect 2 "holdout" -- "$CLI" eval "$W/s" --holdout 1
expect 2 "no BUNDLE" -- "$CLI" eval "$W/s" some.relume --holdout 6
expect 2 "" -- "$CLI" eval "$W/s" --holdout 6 --bogus
# A missing input names the file.
expect 1 "nowhere" -- "$CLI" eval "$W/nowhere" --holdout 6
echo "eval --holdout: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
