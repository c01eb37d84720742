#!/usr/bin/env bash
# Installs mic's Debian 12 dependencies and builds what the main job needs
# (Release): the `mic` binary, every plugin that does not link libtorch, the
# plugins' manifests and the Python module.
#   --torch     also the libtorch plugins (gpt2, duet, learned, torchscript,
#               sentence-embedding) and their tools; a build folder configured
#               with them (e.g. by scripts/test.sh) keeps them
#   --no-build  install packages only (scripts/test.sh: every package,
#               the tests' and the libtorch ones included)
# Tests build in scripts/test.sh; benchmarks on request (-DMIC_BUILD_BENCH=ON).
# Naming a plugin this build left out is an error that says how to build it.
# Usage: scripts/setup.sh [--torch] [--no-build]   (as root, or with sudo available)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
torch=OFF; build=1
for arg in "$@"; do
  case "$arg" in
    --torch) torch=ON ;;
    --no-build) build=0; torch=ON ;;
    *) echo "scripts/setup.sh: unknown option '$arg' (expected --torch, --no-build)" >&2; exit 2 ;;
  esac
done
# What the main job builds and runs with.
pkgs=(build-essential cmake pkg-config
      libboost-dev libboost-program-options-dev libboost-filesystem-dev
      libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libsqlite3-dev libcurl4-openssl-dev libxxhash-dev libhdf5-dev
      python3-dev pybind11-dev python3-pybind11 python3-numpy)
# The libtorch plugins.
torch_pkgs=(libtorch-dev libopenblas0-pthread)
# The tests (scripts/test.sh) and benchmarks.
test_pkgs=(libgtest-dev libbenchmark-dev
           python3-torch python3-networkx python3-h5py python3-pytest python3-scipy
           chromium   # chromium: the report pages' browser test (tests/core/report/browser_check.py)
           slurmctld slurmd slurm-client munge)  # a one-node SLURM for tests/examples/slurm (scripts/slurm_local.sh)
[ "$torch" = ON ] && pkgs+=("${torch_pkgs[@]}")
[ "$build" = 0 ] && pkgs+=("${test_pkgs[@]}")
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
[ "$build" = 0 ] && exit 0
# A build folder that has the libtorch plugins keeps them (never turned off here).
grep -qs "^MIC_WITH_TORCH:BOOL=ON" "$here/build/CMakeCache.txt" && torch=ON
# MIC_BUILD_TESTS=OFF drops the test targets only: a build folder that
# scripts/test.sh configured keeps its objects, and test.sh turns them on again.
cmake -S "$here" -B "$here/build" -DCMAKE_BUILD_TYPE=Release -DMIC_BUILD_TESTS=OFF -DMIC_BUILD_BENCH=OFF \
      -DMIC_WITH_TORCH="$torch"
cmake --build "$here/build" -j"$(nproc)"
