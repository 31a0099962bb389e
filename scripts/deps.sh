#!/usr/bin/env bash
# Installs the Debian 12 packages mrac needs that are missing (apt-get; sudo when not root).
set -euo pipefail
pkgs=(cmake g++ clang-14 libclang-rt-14-dev make pkg-config libeigen3-dev liburdfdom-dev libcli11-dev nlohmann-json3-dev
      coinor-libipopt-dev libhdf5-dev libgtest-dev libgmock-dev libbenchmark-dev libmujoco-dev)
# --test: also what the test suite needs beyond the build (headless Chromium for the report page
# test, h5py to read the HDF5 output with a reader we did not write, numpy and PyYAML to read the
# npz and ROS 2 exports the same way (tests/test_export.cpp) and to write the synthetic SMPL-H body
# model and AMASS motions with their FK (tests/tools/smpl_fixture.py, tests/test_amass.cpp), clang-format for CI's layout check:
# scripts/format.sh; Slurm and munge for the sharded batch on a real single-node Slurm the test
# starts itself: tests/test_slurm.cpp, docs/cluster.md).
[ "${1:-}" = "--test" ] && pkgs+=(chromium python3-h5py python3-numpy python3-scipy python3-yaml clang-format-14 slurm-wlm munge)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "mrac: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
