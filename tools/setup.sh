#!/usr/bin/env bash
# Installs the Debian packages segsweep needs, if any are missing.
set -euo pipefail
packages=(g++ cmake make libeigen3-dev libhdf5-dev hdf5-tools nlohmann-json3-dev libgtest-dev
          libcli11-dev libbenchmark-dev python3-matplotlib python3-h5py python3-numpy python3-meshio
          python3-pil)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""; [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi
