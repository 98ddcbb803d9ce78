# Shared by compare.sh and ../vs_liggghts.sh: tools, build, case set-up. Source it.
# Variables honoured: BUILD_DIR (default <repo>/build), NICE (default "nice -n 10").
BENCH_LIGGGHTS_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO_DIR=$(cd "$BENCH_LIGGGHTS_DIR/../.." && pwd)
BUILD_DIR=${BUILD_DIR:-$REPO_DIR/build}
NICE=${NICE:-nice -n 10}
CASES_JSON=${CASES_JSON:-$BENCH_LIGGGHTS_DIR/cases.json}

log() { echo "[$(date +%H:%M:%S)] $*" >&2; }

apt_install() {
    # apt_install PACKAGE...: installs with apt-get (as root, or with sudo if available).
    local sudo=""
    [ "$(id -u)" = 0 ] || sudo=sudo
    $sudo apt-get update -qq >/dev/null 2>&1 || true
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >/dev/null
}

ensure_tools() {
    command -v liggghts >/dev/null || { log "installing liggghts"; apt_install liggghts; }
    command -v python3 >/dev/null || { log "installing python3"; apt_install python3; }
    [ -x /usr/bin/time ] || { log "installing time"; apt_install time; }
}

ensure_mpirun() {
    command -v mpirun >/dev/null || { log "installing openmpi-bin"; apt_install openmpi-bin; }
}

ensure_build() {
    # Builds run_case and write_silo_stl, or brings them up to date with the source tree (a
    # no-op when they are): a binary left from an older commit would be timed otherwise.
    log "building Granary in $BUILD_DIR (up to date with the source tree)"
    [ -f "$BUILD_DIR/CMakeCache.txt" ] || $NICE cmake -S "$REPO_DIR" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
    $NICE cmake --build "$BUILD_DIR" --target run_case write_silo_stl -j "$(nproc)" >/dev/null
    RUN_CASE=$BUILD_DIR/bench/run_case
    WRITE_STL=$BUILD_DIR/bench/write_silo_stl
}

# case_index CASE: index of CASE in the cases array of $CASES_JSON (for /cases/K/... pointers:
# a case's own sections override the base ones, so per-case values must be set there).
case_index() {
    python3 -c 'import json,sys; print([c.get("name") for c in json.load(open(sys.argv[1]))["cases"]].index(sys.argv[2]))' "$CASES_JSON" "$1"
}

# setup_case CASE SEED DIR [extra --set ...]: writes DIR/case.json (expanded Granary case),
# DIR/geo/{bin,hopper,outlet}.stl and DIR/geo.json. Sets SETS (the --set list used for Granary:
# seed, and the STL walls unless the case scales its geometry).
setup_case() {
    local case=$1 seed=$2 dir=$3; shift 3
    mkdir -p "$dir"
    "$WRITE_STL" "$dir/geo" "$CASES_JSON" --case "$case" > "$dir/geo.json"
    SETS=(--set "/run/seed=$seed" "$@")
    local scaled
    scaled=$("$RUN_CASE" "$CASES_JSON" --case "$case" "${SETS[@]}" --print-case | python3 -c 'import json,sys; print(int(json.load(sys.stdin)["scale_geometry"]))')
    if [ "$scaled" = 0 ] && [ "${GRANARY_WALLS:-stl}" = stl ]; then
        # Same meshes in both codes (the study format refuses STL with scale_geometry).
        # Set on the case itself: other cases of the file may scale their geometry.
        # Absolute paths: a study's mesh paths are relative to the study file's folder.
        local k geo
        k=$(case_index "$case")
        geo=$(cd "$dir/geo" && pwd)
        SETS+=(--set "/cases/$k/geometry/bin_stl=$geo/bin.stl" --set "/cases/$k/geometry/hopper_stl=$geo/hopper.stl")
    fi
    "$RUN_CASE" "$CASES_JSON" --case "$case" "${SETS[@]}" --print-case > "$dir/case.json"
}
