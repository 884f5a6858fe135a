#!/usr/bin/env bash
# Installs the Debian packages trackride needs, only those missing.
set -euo pipefail
pkgs=(cmake g++ make libsundials-dev libeigen3-dev nlohmann-json3-dev libcli11-dev
      libgtest-dev libbenchmark-dev python3-matplotlib python3-numpy hyperfine chromium
      clang libclang-rt-14-dev emscripten
      python3-dev pybind11-dev python3-pybind11 python3-pytest python3-dask python3-distributed python3-pandas)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "installing: ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
