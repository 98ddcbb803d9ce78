#!/usr/bin/env bash
# Per-phase profiles of the engine at 1 and 2 threads (perf, on bench_settled_bed's settled bed)
# and the speed-up they predict at more threads (bench/scaling_model.py: its header says how and
# what it assumes). Repeats alternate 1 and 2 threads (the machine's speed drifts); the model
# takes the medians. Then the bed is stepped at 1, 2, 3 and 4 threads, in one process, to check
# that the results stay bit-identical when the threads outnumber the cores (a check only: on a
# machine with fewer cores than threads those timings are no speed-ups).
#
# usage: bench/scaling_profile.sh [--particles N] [--steps S] [--repeats R] [--out DIR]
#                                 [--threads LIST] [--speedup-two S] [--model-only]
#   defaults: 20000 particles (bench_settled_bed's), 2000 steps, 3 repeats, out
#   bench/runs/scaling, predicted at 4,8,16 threads; --model-only re-runs the model on DIR's profiles;
#   --speedup-two S: the 2-thread speed-up the model's residual comes from (default: the one these
#   runs measured, which on a loaded machine is the load's, not the code's)
# Needs perf (linux-perf; kernel.perf_event_paranoid <= 2 for a user's own processes). Environment:
# BUILD_DIR (default build/), NICE (default "nice -n 10").
set -euo pipefail
BENCH_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO_DIR=$(cd "$BENCH_DIR/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$REPO_DIR/build}
NICE=${NICE:-nice -n 10}
PARTICLES=20000; STEPS=2000; REPEATS=3; OUT=$BENCH_DIR/runs/scaling; THREADS=4,8,16; MODEL_ONLY=0; SPEEDUP=()
while [ $# -gt 0 ]; do
    case $1 in
        --particles) PARTICLES=$2; shift 2 ;;
        --steps) STEPS=$2; shift 2 ;;
        --repeats) REPEATS=$2; shift 2 ;;
        --out) OUT=$2; shift 2 ;;
        --threads) THREADS=$2; shift 2 ;;
        --model-only) MODEL_ONLY=1; shift ;;
        --speedup-two) SPEEDUP=(--speedup-two "$2"); shift 2 ;;
        -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
        *) echo "scaling_profile.sh: unknown option $1" >&2; exit 2 ;;
    esac
done
[[ $REPEATS =~ ^[1-9][0-9]*$ ]] || { echo "scaling_profile.sh: --repeats must be a positive integer, got '$REPEATS'" >&2; exit 2; }
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
log() { echo "[$(date +%H:%M:%S)] $*" >&2; }
BENCH=$BUILD_DIR/bench/bench_settled_bed
FREQ=2000   # samples per CPU second

if [ "$MODEL_ONLY" = 0 ]; then
    command -v perf >/dev/null || { echo "scaling_profile.sh: perf is not installed (apt-get install linux-perf)" >&2; exit 1; }
    [ -f "$BUILD_DIR/CMakeCache.txt" ] || $NICE cmake -S "$REPO_DIR" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
    $NICE cmake --build "$BUILD_DIR" --target bench_settled_bed -j "$(nproc)" >/dev/null
    ARGS=(--particles "$PARTICLES" --bed "$OUT/bed_$PARTICLES.bin")
    log "settled bed of $PARTICLES particles in $OUT/bed_$PARTICLES.bin (built once, then reused)"
    $NICE "$BENCH" "${ARGS[@]}" --steps 1 --thread-counts 1 > "$OUT/bed.txt"
    rm -f "$OUT"/profile_t*_r*.tsv "$OUT"/bench_t*_r*.txt
    for ((r = 1; r <= REPEATS; r++)); do
        for t in 1 2; do
            log "repeat $r, $t thread(s) (load $(cut -d' ' -f1 /proc/loadavg))"
            perf record -q -e cpu-clock -F $FREQ -o "$OUT/perf.data" -- $NICE "$BENCH" "${ARGS[@]}" --steps "$STEPS" --thread-counts $t \
                > "$OUT/bench_t${t}_r$r.txt" 2>/dev/null
            perf script -i "$OUT/perf.data" -F tid,ip,sym,dso 2>/dev/null |
                python3 "$BENCH_DIR/scaling_model.py" aggregate "$(python3 -c "print(1 / $FREQ)")" > "$OUT/profile_t${t}_r$r.tsv"
            rm -f "$OUT/perf.data"
        done
    done
    log "bit-identity at 1, 2, 3, 4 threads (oversubscribed beyond $(nproc) cores: not a speed-up)"
    $NICE "$BENCH" "${ARGS[@]}" --steps "$STEPS" --thread-counts 1,2,3,4 | tee "$OUT/identity.txt"
fi
shopt -s nullglob
ONE=("$OUT"/profile_t1_r*.tsv); TWO=("$OUT"/profile_t2_r*.tsv)
B1=("$OUT"/bench_t1_r*.txt); B2=("$OUT"/bench_t2_r*.txt)
[ ${#ONE[@]} -gt 0 ] && [ ${#TWO[@]} -gt 0 ] || { echo "scaling_profile.sh: no profiles in $OUT" >&2; exit 1; }
echo "== many-thread model: $PARTICLES-particle settled bed, $STEPS steps, ${#ONE[@]} + ${#TWO[@]} profiles ($OUT)"
python3 "$BENCH_DIR/scaling_model.py" model --one "${ONE[@]}" --two "${TWO[@]}" --bench-one "${B1[@]}" --bench-two "${B2[@]}" \
    --threads "$THREADS" "${SPEEDUP[@]}" --json "$OUT/model.json" | tee "$OUT/model.txt"
