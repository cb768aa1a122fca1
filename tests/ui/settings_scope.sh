#!/bin/sh
# An automation run (--open FILE --quit, as the tests and --screenshot runs do) leaves the
# user's settings and Recent list alone: nothing appears under XDG_CONFIG_HOME. And a light
# colour that does not say its scale (255,0,0) is refused with a message, exit 2.
# usage: settings_scope.sh RELUME RELUME_CLI
set -u
RELUME=$1
CLI=$2
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
export XDG_CONFIG_HOME="$W/config" HOME="$W/home" QT_QPA_PLATFORM=offscreen
export XDG_RUNTIME_DIR="$W/runtime"
mkdir -p "$XDG_CONFIG_HOME" "$HOME" "$XDG_RUNTIME_DIR"
chmod 700 "$XDG_RUNTIME_DIR"
fail=0
"$CLI" sample "$W/data" --size 24 --theta 3 --phi 4 >/dev/null 2>&1 || { echo "sample failed"; exit 1; }
if ! "$RELUME" --open "$W/data/lights.lp" --quit --timeout 120 >"$W/log" 2>&1; then
    echo "FAIL: relume --open --quit exited non-zero"; cat "$W/log"; fail=1
fi
found=$(find "$XDG_CONFIG_HOME" "$HOME" -type f 2>/dev/null)
if [ -n "$found" ]; then
    echo "FAIL: the run wrote settings: $found"; fail=1
else
    echo "ok: no settings written by an automation run"
fi
"$RELUME" --open "$W/data/lights.lp" --quit --lights 0,0,1,1,255,0,0 >"$W/log2" 2>&1
rc=$?
if [ $rc -ne 2 ] || ! grep -q "outside 0–1" "$W/log2"; then
    echo "FAIL: --lights 0,0,1,1,255,0,0 gave exit $rc:"; cat "$W/log2"; fail=1
else
    echo "ok: $(cat "$W/log2")"
fi
"$RELUME" --open "$W/data/lights.lp" --quit --timeout 120 --lights "0,0,1,1,255,0,0/255;0.3,0,1,1,#00ff00" >"$W/log3" 2>&1 \
    || { echo "FAIL: explicit 0-255 and #hex colours refused:"; cat "$W/log3"; fail=1; }
exit $fail
