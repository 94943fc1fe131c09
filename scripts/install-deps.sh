#!/usr/bin/env bash
# Installs every Debian 12 package btfkit needs to build, test and run.
# Safe to re-run: when everything is present it changes nothing and skips apt-get update.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libembree-dev libtbb-dev
  libopenimageio-dev openimageio-tools
  libserialport-dev
  libeigen3-dev
  libyaml-cpp-dev
  libcli11-dev libfmt-dev libspdlog-dev
  libopencv-dev libopencv-contrib-dev
  catch2 clang-format
  python3 python3-numpy
  python3-dev pybind11-dev python3-pybind11 python3-pytest
  libopenblas0-pthread libopenmpi-dev openmpi-bin
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  SUDO=sudo
else
  SUDO=
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
