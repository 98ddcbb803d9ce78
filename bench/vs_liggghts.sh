#!/usr/bin/env bash
# Granary vs LIGGGHTS 3.8.0: speed of the same silo discharge, on 1 core and on 2.
#
# usage: bench/vs_liggghts.sh [--quick] [--dr3] [--repeats N] [--stretch S] [--preflow S]
#                             [--configs "1 2"] [--out DIR] [--case NAME] [--report-only]
#   default   case `perf` of bench/liggghts/cases.json: thesis rig (STL meshes, 96 facets
#             around, the same file in both codes), Test 15, dt 1e-5 s, DR 2.16, 30 % fines,
#             0.3 kg (about 31 800 particles); 0.2 s of discharge timed, 3 repeats, the first
#             from 0.2 s after the stopper went and each from where the one before ended
#   --preflow S  seconds of discharge before the first timed stretch (default 0.2; 0: the first
#             starts from the settled bed, the stopper's start-up included)
#   --dr3     also case `perf_dr3`: DR 3 (1.227 mm fines), 30 % fines, 0.15 kg (about 37 500)
#   --quick   smoke invocation: case `tiny` (full rig, 0.02 kg, about 2 100 particles), 0.05 s, 1 repeat
#   --out     work directory (default bench/liggghts/runs/vs); the settled and the flowing beds
#             are kept there and reused by later invocations (delete the directory to fill again)
#   --report-only  print the report of the runs already in --out (nothing is built or run)
#
# The report (bench/liggghts/vs_report.py) ends with each ratio beside its target, met or not:
# >= 4.0x LIGGGHTS on 1 core, >= 3.6x on 2, >= 1.9x from the second thread, <= 1.0 KB per
# particle, flow rates within 5 % (TARGETS in vs_report.py, the one place that sets them).
#
# Method (symmetrical): each code fills and settles the case once from the same insertion
# settings (thesis section 5.2) and keeps the settled bed (Granary: run_case --stop-at-discharge
# checkpoint; LIGGGHTS: write_restart). Each then removes the stopper and runs on, untimed and
# once, to the start of every repeat (PREFLOW, PREFLOW + STRETCH, ...), keeping a flowing bed there
# (run_case --stop-after-discharge-s; a stretch deck with write_restart). Repeat r of every
# configuration starts from bed r and runs the stretch, so the repeats together cover
# REPEATS x STRETCH s of steady flow:
#   LIGGGHTS  `run N` of the stretch in one deck; its "Loop time of T ... for N steps" is the time
#   Granary   run_case resumed from the checkpoint; the discharge phase's wall time between its
#             first and last progress reports (all but the first 100-step chunk of the stretch)
# particle-steps/s = particles in the system at the start of the stretch (those falling below the
# outlet included) x steps / wall seconds (same definition for both). Wall seconds are given per
# full stretch (Granary's scaled by N / steps it timed).
# W_kg_s: least-squares slope of the discharged mass over each timed stretch (from the settled bed,
# over its second half only, past the start-up), and the mean of the repeats: the flow rate over
# REPEATS x STRETCH s, in the very runs that are timed. Why the chain: in the first 0.1 s after
# the stopper goes the flow is still starting, differently in each code (6-12 % apart over
# 0.05-0.1 s), and a single 0.2 s window of steady flow scatters by a few per cent in either code,
# while whole discharges agree within about 1 %
# (bench/liggghts/README.md, Results).
# cpu_s / proc_s: CPU seconds (user + system, all processes) and wall seconds of the whole timed
# invocation (start-up and restart/checkpoint loading included); cpu_s well below P x proc_s
# means the run was starved by other load on the machine; p-steps/cpu = particles x steps /
# cpu_s, the contention-robust figure (it includes the start-up, so it slightly favours neither).
# Memory: peak of the summed VmRSS of the process tree (both MPI ranks), sampled every 0.25 s
# over the whole timed invocation (loading the restart/checkpoint included), per particle.
# LIGGGHTS runs under `mpirun -np P` with `processors 2 1 1` for P = 2 (a cut through the axis,
# so both halves hold the same number of particles); Granary with --threads P, held fixed
# (GRANARY_FIXED_THREADS=1: the thread governor of silo runs, which drops to one thread while
# that is faster on a loaded machine, is off, as LIGGGHTS's rank count is fixed). Waiting ranks
# yield; Granary's threads yield at the barriers of its run between rebuilds and sleep at the
# ends of OpenMP regions (OMP_WAIT_POLICY=PASSIVE: around each rebuild); POLITE=0 makes both spin.
# Runs are sequential, each with `nice`, repeat by repeat (repeat 1 of every configuration, then
# repeat 2, ...: the machine's speed drifts by tens of per cent within minutes, and timing all of
# one configuration before the next would bias the 1 -> 2 speed-up); the machine may be shared: the
# 1-minute load average before each timing is printed with it.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/liggghts/common.sh"

CASES="perf"; REPEATS=3; STRETCH=0.2; PREFLOW=0.2; CONFIGS="1 2"; OUT=""; REPORT_ONLY=0
while [ $# -gt 0 ]; do
    case $1 in
        --quick) CASES="tiny"; REPEATS=1; STRETCH=0.05; PREFLOW=0.02; shift ;;
        --dr3) CASES="$CASES perf_dr3"; shift ;;
        --case) CASES=$2; shift 2 ;;
        --repeats) REPEATS=$2; shift 2 ;;
        --stretch) STRETCH=$2; shift 2 ;;
        --preflow) PREFLOW=$2; shift 2 ;;
        --configs) CONFIGS=$2; shift 2 ;;
        --out) OUT=$2; shift 2 ;;
        --report-only) REPORT_ONLY=1; shift ;;
        -h|--help) sed -n '2,57p' "$0"; exit 0 ;;
        *) echo "unknown option $1" >&2; exit 2 ;;
    esac
done
# (Checked before anything runs: the chain's start times are computed from them.)
number_at_least() {  # NAME VALUE LOW: VALUE a number >= LOW (> LOW when STRICT=1)
    python3 -c "import math, sys; v = float(sys.argv[1]); lo = float(sys.argv[2])
sys.exit(0 if math.isfinite(v) and (v > lo if sys.argv[3] == '1' else v >= lo) else 1)" "$2" "$3" "${STRICT:-0}" 2>/dev/null ||
        { echo "$1: '$2' is not a number $([ "${STRICT:-0}" = 1 ] && echo '>' || echo '>=') $3" >&2; exit 2; }
}
number_at_least --preflow "$PREFLOW" 0
STRICT=1 number_at_least --stretch "$STRETCH" 0
[[ "$REPEATS" =~ ^[1-9][0-9]{0,2}$ ]] || { echo "--repeats: '$REPEATS' is not a whole number from 1 to 999" >&2; exit 2; }
OUT=${OUT:-$BENCH_LIGGGHTS_DIR/runs/vs}
mkdir -p "$OUT"; OUT=$(cd "$OUT" && pwd)

if [ "$REPORT_ONLY" = 0 ]; then
    ensure_tools
    ensure_mpirun
    ensure_build
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Idle waiting, the same in both codes: MPI ranks yield, OpenMP threads sleep (a shared machine
# otherwise starves the spinning ones). On a quiet machine POLITE=0 lets both spin.
if [ "${POLITE:-1}" = 1 ]; then
    MPIRUN=(mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 1)
    export OMP_WAIT_POLICY=PASSIVE
else
    MPIRUN=(mpirun --oversubscribe --bind-to none --mca mpi_yield_when_idle 0)
    export OMP_WAIT_POLICY=ACTIVE
fi
PEAK="python3 $BENCH_LIGGGHTS_DIR/peakrss.py"

procs_for() { [ "$1" = 1 ] && echo "1 1 1" || echo "$1 1 1"; }

liggghts_argv() {  # NP: sets LCMD, the command that runs in.silo of the current directory
    if [ "$1" = 1 ]; then
        LCMD=($NICE liggghts -in in.silo -log log.liggghts)
    else
        LCMD=($NICE "${MPIRUN[@]}" -np "$1" liggghts -in in.silo -log log.liggghts)
    fi
}

# The chain of flowing beds (seconds after the stopper went, as %.9g): repeat r starts at
# start_of r; bed CODE T is the bed a stretch starting at T reads (T = 0: the settled one).
add_s() { python3 -c "print('%.9g' % ($1 + $2))"; }
start_of() { python3 -c "print('%.9g' % ($PREFLOW + ($1 - 1) * $STRETCH))"; }
chain_starts() { for r in $(seq 1 "$REPEATS"); do start_of "$r"; done | tr '\n' ' '; }
bed() {
    if [ "$2" = 0 ]; then
        [ "$1" = granary ] && echo "$W/granary_settled.ckpt" || echo "$W/liggghts_settled.restart"
    else
        [ "$1" = granary ] && echo "$W/granary_flowing_$2.ckpt" || echo "$W/liggghts_flowing_$2.restart"
    fi
}
needs_chain() { local t; for t in $(chain_starts); do [ -s "$(bed "$1" "$t")" ] || return 0; done; return 1; }
# Each bed is run on from the one before (checkpoint / restart), on one core, and renamed only
# once complete: an interrupted chain is not taken for a flowing bed.
run_granary_chain() {
    local prev=0 t out
    for t in $(chain_starts); do
        if [ "$t" != 0 ] && [ ! -s "$(bed granary "$t")" ]; then
            out=$W/granary_chain_$t.json
            cp "$(bed granary "$prev")" "$(bed granary "$t").part"
            GRANARY_FIXED_THREADS=1 $NICE "$RUN_CASE" "$CASES_JSON" --case "$CASE" "${GSETS[@]}" --threads 1 \
                --checkpoint "$(bed granary "$t").part" --stop-after-discharge-s "$t" --set "/cases/$K/run/jam_time_s=100" \
                --out "$out" || return 1
            grep -q stopped_after_discharge_s "$out" || { echo "the bed ran out before $t s" >&2; return 1; }
            mv "$(bed granary "$t").part" "$(bed granary "$t")"
        fi
        prev=$t
    done
}
run_liggghts_chain() {
    local prev=0 t d
    for t in $(chain_starts); do
        if [ "$t" != 0 ] && [ ! -s "$(bed liggghts "$t")" ]; then
            d=$W/liggghts_chain_$t
            python3 "$BENCH_LIGGGHTS_DIR/make_deck.py" "$W/case.json" "$W/geo.json" "$d" stretch --restart "$(bed liggghts "$prev")" \
                --stretch-s "$(python3 -c "print('%.9g' % ($t - $prev))")" --write-restart "$(bed liggghts "$t").part" >/dev/null
            liggghts_argv 1
            (cd "$d" && "${LCMD[@]}" > screen.txt 2>&1) && [ -s "$(bed liggghts "$t").part" ] || return 1
            mv "$(bed liggghts "$t").part" "$(bed liggghts "$t")"
        fi
        prev=$t
    done
}

for CASE in $CASES; do
    W=$OUT/$CASE
    mkdir -p "$W"
    if [ "$REPORT_ONLY" = 0 ]; then
        setup_case "$CASE" 1 "$W"
        GSETS=("${SETS[@]}")
        K=$(case_index "$CASE")
        # --- settle once per code (side by side, one core each) ---
        if [ ! -s "$W/granary_settled.ckpt" ]; then
            log "Granary: fill and settle $CASE"
            rm -f "$W/granary_settled.ckpt"
            $NICE "$RUN_CASE" "$CASES_JSON" --case "$CASE" "${GSETS[@]}" --threads 1 \
                --checkpoint "$W/granary_settled.ckpt" --stop-at-discharge --out "$W/granary_settle.json" \
                2> "$W/granary_settle.stderr" &
            gpid=$!
        else
            gpid=""
        fi
        if [ ! -s "$W/liggghts_settled.restart" ]; then
            log "LIGGGHTS: fill and settle $CASE"
            python3 "$BENCH_LIGGGHTS_DIR/make_deck.py" "$W/case.json" "$W/geo.json" "$W/liggghts_settle" fill \
                --restart "$W/liggghts_settled.restart" >/dev/null
            liggghts_argv 1
            (cd "$W/liggghts_settle" && "${LCMD[@]}" > screen.txt 2>&1) &
            lpid=$!
        else
            lpid=""
        fi
        [ -z "$gpid" ] || wait "$gpid" || { log "Granary settle failed: $W/granary_settle.stderr"; exit 1; }
        [ -z "$lpid" ] || wait "$lpid" || { log "LIGGGHTS settle failed: $W/liggghts_settle/log.liggghts"; exit 1; }
        grep -h GRANARY_SETTLED "$W/liggghts_settle/log.liggghts" | tail -1 >&2 || true

        # --- the flowing beds: repeat r starts PREFLOW + (r - 1) x STRETCH s after the stopper went,
        #     from a bed of its own; each code makes its chain once (side by side, one core each) ---
        gpid=""; lpid=""
        if needs_chain granary; then
            log "Granary: flowing $CASE beds at $(chain_starts) s"
            run_granary_chain > "$W/granary_chain.log" 2>&1 &
            gpid=$!
        fi
        if needs_chain liggghts; then
            log "LIGGGHTS: flowing $CASE beds at $(chain_starts) s"
            run_liggghts_chain > "$W/liggghts_chain.log" 2>&1 &
            lpid=$!
        fi
        [ -z "$gpid" ] || wait "$gpid" || { log "Granary flowing beds failed: $W/granary_chain.log"; exit 1; }
        [ -z "$lpid" ] || wait "$lpid" || { log "LIGGGHTS flowing beds failed: $W/liggghts_chain.log"; exit 1; }

        # --- timed stretches, one at a time; repeat by repeat, every configuration of a repeat
        #     in turn, so that a slow spell of the machine hits all of them alike ---
        for r in $(seq 1 "$REPEATS"); do
            for np in $CONFIGS; do
                t0=$(start_of "$r")
                d=$W/liggghts_np${np}_r$r
                python3 "$BENCH_LIGGGHTS_DIR/make_deck.py" "$W/case.json" "$W/geo.json" "$d" stretch \
                    --restart "$(bed liggghts "$t0")" --stretch-s "$STRETCH" --procs $(procs_for "$np") >/dev/null
                cut -d' ' -f1 /proc/loadavg > "$d/loadavg"
                log "LIGGGHTS $CASE np $np repeat $r from t = $t0 s (load $(cat "$d/loadavg"))"
                liggghts_argv "$np"
                (cd "$d" && $PEAK "$d/peak.json" -- "${LCMD[@]}" > screen.txt 2>&1) || log "LIGGGHTS failed: $d/log.liggghts"

                d=$W/granary_t${np}_r$r
                mkdir -p "$d"
                cp "$(bed granary "$t0")" "$d/ckpt"
                cut -d' ' -f1 /proc/loadavg > "$d/loadavg"
                log "Granary $CASE threads $np repeat $r from t = $t0 s (load $(cat "$d/loadavg"))"
                GRANARY_FIXED_THREADS=1 $PEAK "$d/peak.json" -- $NICE "$RUN_CASE" "$CASES_JSON" --case "$CASE" "${GSETS[@]}" --threads "$np" \
                    --checkpoint "$d/ckpt" --set "/cases/$K/run/max_discharge_time_s=$(add_s "$t0" "$STRETCH")" \
                    --set "/cases/$K/run/jam_time_s=100" \
                    --out "$d/run.json" 2> "$d/stderr.txt" || log "Granary failed: $d/stderr.txt"
                rm -f "$d/ckpt"
            done
        done
    fi

    # --- report ---
    python3 "$BENCH_LIGGGHTS_DIR/vs_report.py" "$W" "$STRETCH" "$CONFIGS" "$REPEATS" "$PREFLOW" | tee "$W/report.txt"
done
