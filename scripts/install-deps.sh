#!/usr/bin/env bash
# Installs every Debian 12 package Relume needs to build, test and run. Idempotent: when all are
# present it only checks (no apt-get update).
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libopenimageio-dev openimageio-tools
  libgtest-dev nlohmann-json3-dev libcli11-dev zlib1g-dev
  qt6-base-dev qt6-base-dev-tools libqt6opengl6-dev libgl-dev libglx-dev
  xvfb xauth libgl1-mesa-dri
  ffmpeg clang dpkg-dev file
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "installing: ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
