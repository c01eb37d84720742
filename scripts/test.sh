#!/usr/bin/env bash
# The test suite: installs dependencies if missing, builds (Release) mic and
# every test, and runs every GoogleTest and pytest suite through ctest
# (benchmarks are built on request only: -DMIC_BUILD_BENCH=ON). Exits
# non-zero when any test fails.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/setup.sh" --no-build
jobs=$(nproc)
cmake -S "$here" -B "$here/build" -DCMAKE_BUILD_TYPE=Release -DMIC_BUILD_TESTS=ON -DMIC_BUILD_BENCH=OFF -DMIC_WITH_TORCH=ON
cmake --build "$here/build" -j"$jobs"
cd "$here/build"
ctest --output-on-failure -j"$jobs" --timeout 900
