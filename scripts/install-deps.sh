#!/usr/bin/env bash
# Installs the Debian packages tofarm needs that are missing. Run as root or with sudo
# available; otherwise it lists what is missing and fails.
set -euo pipefail
packages=(
  cmake make g++ pkg-config
  clang libclang-rt-dev
  libeigen3-dev libceres-dev libyaml-cpp-dev libcli11-dev libpng-dev
  libmujoco-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopencv-imgproc-dev liborocos-kdl-dev
  python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest python3-yaml
  libjs-chart.js chromium-headless-shell
)
# libjs-chart.js: the charts `tofarm report` inlines; chromium-headless-shell: its browser test.
# Optional, not installed here: python3-matplotlib (examples/python draws its figure with it).
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
if [ "$(id -u)" -eq 0 ]; then
  sudo=""
elif command -v sudo >/dev/null 2>&1; then
  sudo="sudo"
else
  echo "install-deps: missing Debian packages: ${missing[*]} (run as root or install sudo)" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
