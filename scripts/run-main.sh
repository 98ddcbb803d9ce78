#!/usr/bin/env bash
# The main job: build, then run studies/quick.json end to end on an embedded SQLite file.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/client/granary run studies/quick.json --db "${GRANARY_DB:-granary.db}" --out "${GRANARY_OUT:-results}"
