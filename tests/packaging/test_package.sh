#!/usr/bin/env bash
# The Debian package: built by CPack from the already-built tree, unpacked into a scratch root
# (dpkg -x), and run from there. Also the .tar.gz. Exits 77 (skipped) without dpkg-deb or CPack.
# Usage: test_package.sh BUILD_DIR WORKDIR CPACK VERSION
set -u
BUILD=$1
W=$2
CPACK=$3
VERSION=$4
command -v dpkg-deb >/dev/null || { echo "SKIP: dpkg-deb not found"; exit 77; }
[ -x "$CPACK" ] || { echo "SKIP: cpack not found"; exit 77; }
[ -f "$BUILD/CPackConfig.cmake" ] || { echo "SKIP: no CPackConfig.cmake in $BUILD"; exit 77; }
rm -rf "$W" && mkdir -p "$W"
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

if ! (cd "$W" && "$CPACK" --config "$BUILD/CPackConfig.cmake" -G "DEB;TGZ" -B "$W/pkg") >"$W/cpack.log" 2>&1; then
  cat "$W/cpack.log"
  echo "FAIL: cpack"
  exit 1
fi
deb=$(ls "$W"/pkg/*.deb 2>/dev/null | head -n1)
tgz=$(ls "$W"/pkg/*.tar.gz 2>/dev/null | head -n1)
[ -n "$deb" ] && ok || { bad "no .deb in $W/pkg"; exit 1; }
[ -n "$tgz" ] && ok || bad "no .tar.gz in $W/pkg"

# Control fields: name, version, architecture, declared runtime dependencies.
field() { dpkg-deb -f "$deb" "$1"; }
[ "$(field Package)" = relume ] && ok || bad "Package is '$(field Package)'"
[ "$(field Version)" = "$VERSION" ] && ok || bad "Version is '$(field Version)', expected $VERSION"
[ "$(field Architecture)" = "$(dpkg --print-architecture)" ] && ok || bad "Architecture '$(field Architecture)'"
deps=$(field Depends)
grep -q "libopenimageio" <<<"$deps" && grep -q "libstdc++6" <<<"$deps" && ok ||
  bad "Depends lacks OpenImageIO or libstdc++: '$deps'"
# Every package named in Depends exists on this system (the binaries run here, so they must).
for p in $(sed 's/([^)]*)//g; s/|/,/g; s/,/ /g' <<<"$deps"); do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    bad "dependency $p is not an installed package"
done
[ -n "$(field Description)" ] && [ -n "$(field Maintainer)" ] && ok || bad "no Description or Maintainer"

dpkg-deb -x "$deb" "$W/root" && ok || { bad "dpkg-deb -x failed"; exit 1; }
R=$W/root
for f in usr/bin/relume-cli usr/share/man/man1/relume-cli.1.gz \
  usr/share/mime/packages/relume.xml usr/share/doc/relume/README.md; do
  [ -s "$R/$f" ] && ok || bad "package lacks /$f"
done
studio=0
if [ -e "$R/usr/bin/relume" ]; then
  studio=1
  for f in usr/share/applications/relume.desktop usr/share/icons/hicolor/scalable/apps/relume.svg \
    usr/share/metainfo/relume.metainfo.xml usr/share/man/man1/relume.1.gz; do
    [ -s "$R/$f" ] && ok || bad "package with the studio lacks /$f"
  done
  grep -q "^MimeType=.*application/x-relume-bundle" "$R/usr/share/applications/relume.desktop" && ok ||
    bad "relume.desktop does not declare application/x-relume-bundle"
fi
echo "package: $(basename "$deb"), $(stat -c %s "$deb") bytes, studio included: $studio"
echo "Depends: $deps"

# The installed programs run from the scratch root (relume_core is linked in statically).
CLI=$R/usr/bin/relume-cli
if ldd "$CLI" | grep -q "not found"; then bad "relume-cli misses libraries: $(ldd "$CLI" | grep 'not found')"; else ok; fi
[ "$("$CLI" --version)" = "relume-cli $VERSION" ] && ok || bad "--version printed '$("$CLI" --version 2>&1)'"
help=$("$CLI" --help)
for word in sample encode decode relight info eval bench; do
  grep -q -- "$word" <<<"$help" || bad "--help does not mention $word"
done
# Every option --help names is documented in the man page.
options=$(grep -oE -- '--[a-z][a-z-]+' <<<"$help" | sort -u)
[ "$(wc -l <<<"$options")" -ge 15 ] && ok || bad "--help names only: $options"
"$CLI" sample "$W/s" --size 32 --theta 3 --phi 4 >/dev/null && ok || bad "installed sample failed"
"$CLI" encode "$W/s" -o "$W/s.relume" --k 4 --no-sample-blocks >"$W/encode.log" 2>&1 && grep -q "PSNR" "$W/encode.log" && ok ||
  bad "installed encode failed: $(cat "$W/encode.log")"
"$CLI" decode "$W/s.relume" -o "$W/dec" >/dev/null && [ "$(ls "$W/dec" | grep -c '\.png$')" = 12 ] && ok ||
  bad "installed decode did not write 12 images"
"$CLI" info "$W/s.relume" | grep -q "k up to 4" && ok || bad "installed info failed"
"$CLI" relight "$W/s.relume" -o "$W/relit.png" --light 0.2,0.3,0.9 >/dev/null && [ -s "$W/relit.png" ] && ok ||
  bad "installed relight failed"
if command -v man >/dev/null; then
  warn=$(LC_ALL=C.UTF-8 MANWIDTH=80 man --warnings -l "$R/usr/share/man/man1/relume-cli.1.gz" 2>&1 >/dev/null)
  [ -z "$warn" ] && ok || bad "relume-cli.1 renders with warnings: $warn"
  page=$(LC_ALL=C MANWIDTH=200 man -l "$R/usr/share/man/man1/relume-cli.1.gz" 2>/dev/null)
  for word in $options --width --height --keep-temp; do
    grep -q -- "$word" <<<"$page" || bad "relume-cli.1 does not document $word"
  done
fi

# Metadata files validate with the tools that read them, where installed.
if command -v xmllint >/dev/null; then
  xmllint --noout "$R/usr/share/mime/packages/relume.xml" && ok || bad "MIME XML is not well formed"
fi
if command -v update-mime-database >/dev/null; then
  mkdir -p "$W/mime/packages" && cp "$R/usr/share/mime/packages/relume.xml" "$W/mime/packages/"
  update-mime-database "$W/mime" 2>"$W/mime.log" && grep -q "x-relume-bundle" "$W/mime/globs2" && ok ||
    bad "update-mime-database rejects the MIME type: $(cat "$W/mime.log")"
fi
if [ "$studio" = 1 ]; then
  QT_QPA_PLATFORM=offscreen "$R/usr/bin/relume" --version >"$W/studio.log" 2>&1 &&
    grep -q "$VERSION" "$W/studio.log" && ok || bad "installed relume --version: $(cat "$W/studio.log")"
  shelp=$(QT_QPA_PLATFORM=offscreen "$R/usr/bin/relume" --help 2>&1)
  grep -q -- "--open" <<<"$shelp" && ok || bad "installed relume --help does not list --open: $shelp"
  if command -v man >/dev/null; then
    page=$(LC_ALL=C MANWIDTH=200 man -l "$R/usr/share/man/man1/relume.1.gz" 2>/dev/null)
    for word in $(grep -oE -- '--[a-z][a-z-]+' <<<"$shelp" | sort -u); do
      grep -q -- "$word" <<<"$page" || bad "relume.1 does not document $word"
    done
  fi
  # A double-click runs the desktop entry's Exec line with the file: the studio must open it.
  exec_line=$(sed -n 's/^Exec=//p' "$R/usr/share/applications/relume.desktop" | head -n1)
  set -- ${exec_line//%[fFuU]/$W/s.relume}
  shift
  QT_QPA_PLATFORM=offscreen timeout 120 "$R/usr/bin/relume" "$@" --quit --timeout 60 >"$W/open.log" 2>&1
  grep -q "s.relume: k = " "$W/open.log" && ok ||
    bad "the desktop entry's 'Exec=$exec_line' does not open the bundle (the studio ignores a file given without --open): $(cat "$W/open.log")"
  QT_QPA_PLATFORM=offscreen timeout 120 "$R/usr/bin/relume" --open "$W/s.relume" --quit --timeout 60 >"$W/open2.log" 2>&1 &&
    grep -q "s.relume: k = " "$W/open2.log" && ok || bad "the installed studio does not open the bundle: $(cat "$W/open2.log")"
  # The desktop entry is the default application of the MIME type.
  if command -v update-desktop-database >/dev/null; then
    mkdir -p "$W/apps" && cp "$R/usr/share/applications/relume.desktop" "$W/apps/"
    update-desktop-database "$W/apps" && grep -q "^application/x-relume-bundle=.*relume.desktop" "$W/apps/mimeinfo.cache" && ok ||
      bad "relume.desktop is not registered for application/x-relume-bundle"
  fi
  if command -v desktop-file-validate >/dev/null; then
    out=$(desktop-file-validate "$R/usr/share/applications/relume.desktop" 2>&1)
    [ -z "$out" ] && ok || bad "desktop-file-validate: $out"
  fi
  if command -v appstreamcli >/dev/null; then
    out=$(appstreamcli validate --no-net "$R/usr/share/metainfo/relume.metainfo.xml" 2>&1)
    grep -q "^E:" <<<"$out" && bad "appstreamcli validate: $out" || ok
  fi
fi

# The .tar.gz holds the same tree.
if [ -n "$tgz" ]; then
  tar -tzf "$tgz" | grep -q "usr/bin/relume-cli$" && ok || bad "the .tar.gz lacks usr/bin/relume-cli"
fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
