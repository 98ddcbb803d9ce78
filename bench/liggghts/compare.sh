#!/usr/bin/env bash
# Runs one case of bench/liggghts/cases.json in Granary and in LIGGGHTS 3.8.0 and compares the
# discharge: flow rate (20-80 % fit) and, for binary cases, phi_F/phi_F0 vs M/M0 (20 equal-time
# samples of the discharged stream). Prints a side-by-side table (bench/liggghts/analyze.py).
#
# usage: bench/liggghts/compare.sh CASE [--seeds N | --seed-list "1 2 3"] [--out DIR]
#            [--only granary|liggghts] [--sequential] [--granary-threads N] [--analyze-only]
#            [--set /json/pointer=value ...] [--save] [--with-saved]
#   CASE         a case name in bench/liggghts/cases.json: mono, binary, perf, perf_dr3, smoke
#   --seeds N    seeds 1..N in each code (default 1)
#   --out DIR    work directory (default bench/liggghts/runs/CASE); one subdirectory per code
#                and seed, kept, so a later --analyze-only (or another seed) reuses the runs
#   --only       run one code only (the other's existing runs in DIR are still analysed)
#   --sequential run the two codes one after the other (default: side by side, one core each,
#                Granary with 1 thread unless --granary-threads)
#   --set        passed to both codes (changes the study before it is expanded)
#   --save       copy every run's series (t, coarse, fines), the table and summary.json to
#                bench/liggghts/results/CASE/ (small text files, to commit: work directories are
#                scratch, so seeds can be accumulated over several invocations)
#   --with-saved also analyse the series saved there (seeds not rerun in this --out)
# Environment: BUILD_DIR (default build/), NICE (default "nice -n 10"), GRANARY_WALLS=stl|analytic
# (Granary uses the same STL meshes as LIGGGHTS unless the case scales its geometry).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

[ $# -ge 1 ] || { sed -n '2,20p' "$0"; exit 2; }
CASE=$1; shift
SEEDS="1"; OUT=""; ONLY=""; SEQUENTIAL=0; GTHREADS=1; ANALYZE_ONLY=0; EXTRA=(); SAVE=0; FROM_RESULTS=""
while [ $# -gt 0 ]; do
    case $1 in
        --seeds) SEEDS=$(seq 1 "$2"); shift 2 ;;
        --seed-list) SEEDS=$2; shift 2 ;;
        --out) OUT=$2; shift 2 ;;
        --only) ONLY=$2; shift 2 ;;
        --sequential) SEQUENTIAL=1; shift ;;
        --granary-threads) GTHREADS=$2; shift 2 ;;
        --analyze-only) ANALYZE_ONLY=1; shift ;;
        --save) SAVE=1; shift ;;
        --with-saved) FROM_RESULTS=$BENCH_LIGGGHTS_DIR/results/$CASE; shift ;;
        --set) EXTRA+=(--set "$2"); shift 2 ;;
        *) echo "unknown option $1" >&2; exit 2 ;;
    esac
done
OUT=${OUT:-$BENCH_LIGGGHTS_DIR/runs/$CASE}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

ensure_tools
ensure_build

run_liggghts() {  # seed
    local d=$OUT/liggghts_s$1
    setup_case "$CASE" "$1" "$d" "${EXTRA[@]}"
    python3 "$BENCH_LIGGGHTS_DIR/make_deck.py" "$d/case.json" "$d/geo.json" "$d" full >/dev/null
    log "LIGGGHTS $CASE seed $1 -> $d"
    local t0=$SECONDS
    (cd "$d" && $NICE liggghts -in in.silo -log log.liggghts > screen.txt 2>&1) || { log "LIGGGHTS failed (see $d/log.liggghts)"; return 1; }
    log "LIGGGHTS $CASE seed $1 done in $((SECONDS - t0)) s"
}

run_granary() {  # seed
    local d=$OUT/granary_s$1
    setup_case "$CASE" "$1" "$d" "${EXTRA[@]}"
    log "Granary $CASE seed $1 -> $d"
    local t0=$SECONDS
    $NICE "$RUN_CASE" "$CASES_JSON" --case "$CASE" "${SETS[@]}" --threads "$GTHREADS" --out "$d/run.json" 2> "$d/stderr.txt" ||
        { log "Granary failed (see $d/stderr.txt)"; return 1; }
    log "Granary $CASE seed $1 done in $((SECONDS - t0)) s"
}

if [ "$ANALYZE_ONLY" = 0 ]; then
    for s in $SEEDS; do
        if [ "$SEQUENTIAL" = 1 ] || [ -n "$ONLY" ]; then
            [ "$ONLY" = liggghts ] || run_granary "$s"
            [ "$ONLY" = granary ] || run_liggghts "$s"
        else
            run_granary "$s" & gp=$!
            run_liggghts "$s" & lp=$!
            wait $gp || true
            wait $lp || true
        fi
    done
fi

ARGS=()
for f in "$OUT"/granary_s*/run.json; do [ -s "$f" ] && ARGS+=(--granary "$f"); done
for f in "$OUT"/liggghts_s*/discharge.dat; do [ -s "$f" ] && [ "$(wc -l < "$f")" -gt 1 ] && ARGS+=(--liggghts "$f"); done
if [ -n "$FROM_RESULTS" ]; then
    # series saved earlier (--save) in bench/liggghts/results/CASE, unless rerun here
    for f in "$FROM_RESULTS"/granary_s*.dat "$FROM_RESULTS"/liggghts_s*.dat; do
        [ -s "$f" ] || continue
        b=$(basename "$f" .dat); code=${b%%_*}; seed=${b#*_}
        [ -e "$OUT/${code}_$seed" ] && continue
        [ "$code" = granary ] && ARGS+=(--series Granary "$f") || ARGS+=(--series LIGGGHTS "$f")
    done
fi
[ ${#ARGS[@]} -gt 0 ] || { echo "no finished runs in $OUT" >&2; exit 1; }
echo "== $CASE: Granary vs LIGGGHTS 3.8.0 ($OUT)"
python3 "$BENCH_LIGGGHTS_DIR/analyze.py" --json "$OUT/summary.json" --save-series "$OUT/series" "${ARGS[@]}" | tee "$OUT/table.txt"
if [ "$SAVE" = 1 ]; then
    # small text files, meant to be committed: the series of every run, the table, the summary
    R=$BENCH_LIGGGHTS_DIR/results/$CASE
    mkdir -p "$R"
    cp "$OUT"/series/*.dat "$R"/ 2>/dev/null || true
    cp "$OUT/table.txt" "$OUT/summary.json" "$R"/
    log "saved series and table in $R"
fi
