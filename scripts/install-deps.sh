#!/usr/bin/env bash
# Installs everything osimskin needs on a fresh Debian 12 machine, with apt.
# Idempotent: when every package is present it does nothing and prints nothing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libpugixml-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  zlib1g-dev libsuitesparse-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev clang-format
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libepoxy-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libavfilter-dev
  libstb-dev fonts-dejavu-core ffmpeg
  libtinygltf-dev libmeshoptimizer-dev libxxhash-dev
  libglfw3-dev libimgui-dev xvfb xauth
  chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# The web page (web/) is built with npm. This machine kind ships Node.js with npm; a fresh Debian
# gets Debian's nodejs and npm (installing Debian's npm over another Node.js would conflict).
command -v npm >/dev/null 2>&1 || missing+=(nodejs npm)
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
