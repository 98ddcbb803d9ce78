#!/usr/bin/env bash
# The test command: bootstrap, build, run every GoogleTest suite through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
cd build && ctest --output-on-failure -j"$(nproc)" "$@"
