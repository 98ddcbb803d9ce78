#!/usr/bin/env bash
# Developer timing: a short discharge stretch of the `perf` case from the settled checkpoint that
# bench/vs_liggghts.sh keeps (bench/liggghts/runs/vs/perf/granary_settled.ckpt), for one or more
# run_case binaries, alternating them (so load changes hit all alike). Prints discharge
# particle-steps/s per binary and thread count, the CPU seconds of the whole process (start-up
# included; robust to other load for 1 thread) and the discharged mass (a bit-identity smoke check).
#
# --bed T starts instead from the flowing bed that vs_liggghts.sh keeps at T s after the stopper
# went (granary_flowing_T.ckpt; steady flow, as the benchmark's timed stretches). W=DIR points at
# another --out of vs_liggghts.sh (its case folder, e.g. W=/work/vsruns/perf).
#
# usage: bench/dev_discharge.sh [--stretch S] [--bed T] [--threads "1 2"] [--repeats N] RUN_CASE...
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
STRETCH=0.02; BED=""; THREADS="1 2"; REPEATS=1; CASE=${CASE:-perf}
while [ $# -gt 0 ]; do
    case $1 in
        --stretch) STRETCH=$2; shift 2 ;;
        --bed) BED=$2; shift 2 ;;
        --threads) THREADS=$2; shift 2 ;;
        --repeats) REPEATS=$2; shift 2 ;;
        *) break ;;
    esac
done
W=${W:-$HERE/liggghts/runs/vs/$CASE}
[ -d "$W" ] && W=$(cd "$W" && pwd)   # mesh paths in a study are relative to the study file's folder
CASES_JSON=$HERE/liggghts/cases.json
K=$(python3 -c 'import json,sys; print([c.get("name") for c in json.load(open(sys.argv[1]))["cases"]].index(sys.argv[2]))' "$CASES_JSON" "$CASE")
BED_FILE=$W/granary_settled.ckpt
[ -z "$BED" ] || BED_FILE=$W/granary_flowing_$BED.ckpt
[ -f "$BED_FILE" ] || { echo "dev_discharge.sh: no bed $BED_FILE (run bench/vs_liggghts.sh first)" >&2; exit 2; }
# The run's clock starts when the stopper goes: a stretch from a flowing bed ends at BED + STRETCH.
UNTIL=$(python3 -c 'import sys; print(float(sys.argv[1] or 0) + float(sys.argv[2]))' "$BED" "$STRETCH" 2>/dev/null) ||
    { echo "dev_discharge.sh: --stretch must be a number (seconds): $STRETCH" >&2; exit 2; }
TMP=$(mktemp -d "$W/dev.XXXX")
trap 'rm -rf "$TMP"' EXIT
for r in $(seq 1 "$REPEATS"); do
  for t in $THREADS; do
    for b in "$@"; do
        cp "$BED_FILE" "$TMP/ckpt"
        OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE} /usr/bin/time -f "%M %U %S" -o "$TMP/time.txt" nice -n 10 "$b" "$CASES_JSON" --case "$CASE" --set /run/seed=1 \
            --set "/cases/$K/geometry/bin_stl=$W/geo/bin.stl" --set "/cases/$K/geometry/hopper_stl=$W/geo/hopper.stl" \
            --threads "$t" --checkpoint "$TMP/ckpt" --set "/cases/$K/run/max_discharge_time_s=$UNTIL" \
            --set "/cases/$K/run/jam_time_s=100" --out "$TMP/run.json" 2> "$TMP/stderr.txt" || { cat "$TMP/stderr.txt"; exit 1; }
        python3 - "$TMP/run.json" "$b" "$t" "$(cut -d' ' -f1 /proc/loadavg)" "$TMP/time.txt" <<'PY'
import json, sys
j = json.load(open(sys.argv[1])); d = j["discharge"]
s = j["result"]["series"][-1]
cpu = sum(float(x) for x in open(sys.argv[5]).read().split()[-2:])
print("%-28s threads %s  %.4e p-steps/s  wall %.2f s  cpu(all) %.2f s  maxrss %.1f MB  out %.17g kg  load %s" % (
    sys.argv[2][-28:], sys.argv[3], d["particles_at_start"] * d["steps"] / d["wall_seconds"],
    d["wall_seconds"], cpu, float(open(sys.argv[5]).read().split()[-3]) / 1024, sum(s["discharged_kg"]), sys.argv[4]))
PY
    done
  done
done
