#!/usr/bin/env bash
# Whole runs of one case in Granary and LIGGGHTS 3.8.0, fill to empty, timed per phase (fill,
# settle, discharge) on one core each: wall and CPU seconds, particle-steps/s, Granary/LIGGGHTS,
# and both flow rates (bench/liggghts/whole_run.py prints the table; its header defines every
# column). The same case, seed, particle count, time step and physics as compare.sh: the same
# decks (make_deck.py full) and the same run_case.
#
# usage: bench/liggghts/whole_run.sh [CASE] [--seed S] [--granary-runs N] [--out DIR] [--report-only]
#   CASE            a case of bench/liggghts/cases.json (default binary_reduced: ~8 000 particles,
#                   ~1.3 s simulated; tiny or smoke to check the script in minutes)
#   --seed S        the seed of both codes (default 1)
#   --granary-runs N  Granary runs (default 2): one before LIGGGHTS and N-1 after it, so that
#                   Granary's figures (their median) bracket LIGGGHTS's on a machine whose speed
#                   drifts; every run's wall seconds are printed
#   --out DIR       work directory (default bench/liggghts/runs/whole_CASE), kept
#   --report-only   re-print the table of the runs in DIR
# Environment: BUILD_DIR, NICE (default "nice -n 10"), as common.sh. Granary runs on one thread
# with the thread governor off (GRANARY_FIXED_THREADS=1), LIGGGHTS serially (no mpirun).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

CASE=binary_reduced; SEED=1; GRUNS=2; OUT=""; REPORT_ONLY=0
while [ $# -gt 0 ]; do
    case $1 in
        --seed) SEED=$2; shift 2 ;;
        --granary-runs) GRUNS=$2; shift 2 ;;
        --out) OUT=$2; shift 2 ;;
        --report-only) REPORT_ONLY=1; shift ;;
        -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
        -*) echo "whole_run.sh: unknown option $1" >&2; exit 2 ;;
        *) CASE=$1; shift ;;
    esac
done
[[ $GRUNS =~ ^[1-9][0-9]*$ ]] || { echo "whole_run.sh: --granary-runs must be a positive integer, got '$GRUNS'" >&2; exit 2; }
[[ $SEED =~ ^[0-9]+$ ]] || { echo "whole_run.sh: --seed must be a non-negative integer, got '$SEED'" >&2; exit 2; }
OUT=${OUT:-$BENCH_LIGGGHTS_DIR/runs/whole_$CASE}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
TRACE="python3 $BENCH_LIGGGHTS_DIR/cpu_trace.py"

run_granary() {  # run number
    local d=$OUT/granary_$1
    rm -rf "$d"; mkdir -p "$d"
    setup_case "$CASE" "$SEED" "$d"
    log "Granary $CASE seed $SEED run $1 -> $d (load $(cut -d' ' -f1 /proc/loadavg))"
    GRANARY_FIXED_THREADS=1 $TRACE "$d/cpu.trace" "$d/stderr.txt" -- $NICE "$RUN_CASE" "$CASES_JSON" --case "$CASE" \
        "${SETS[@]}" --threads 1 --out "$d/run.json" 2> "$d/stderr.txt" || { log "Granary failed: $d/stderr.txt"; return 1; }
}

run_liggghts() {
    local d=$OUT/liggghts
    rm -rf "$d"; mkdir -p "$d"
    setup_case "$CASE" "$SEED" "$d"
    python3 "$BENCH_LIGGGHTS_DIR/make_deck.py" "$d/case.json" "$d/geo.json" "$d" full >/dev/null
    log "LIGGGHTS $CASE seed $SEED -> $d (load $(cut -d' ' -f1 /proc/loadavg))"
    (cd "$d" && $TRACE cpu.trace log.liggghts -- $NICE liggghts -in in.silo -log log.liggghts > screen.txt 2>&1) ||
        { log "LIGGGHTS failed: $d/log.liggghts"; return 1; }
}

if [ "$REPORT_ONLY" = 0 ]; then
    ensure_tools
    ensure_build
    run_granary 1
    run_liggghts
    for ((k = 2; k <= GRUNS; k++)); do run_granary "$k"; done
fi

GARGS=()
for f in "$OUT"/granary_*/run.json; do [ -s "$f" ] && GARGS+=(--granary "$f"); done
[ ${#GARGS[@]} -gt 0 ] && [ -s "$OUT/liggghts/log.liggghts" ] || { echo "whole_run.sh: no finished runs in $OUT" >&2; exit 1; }
echo "== $CASE seed $SEED, whole runs on one core each: Granary (median of $((${#GARGS[@]} / 2)) run(s)) vs LIGGGHTS 3.8.0 ($OUT)"
python3 "$BENCH_LIGGGHTS_DIR/whole_run.py" --liggghts "$OUT/liggghts/log.liggghts" "${GARGS[@]}" --json "$OUT/whole_run.json" |
    tee "$OUT/table.txt"
