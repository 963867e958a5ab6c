#!/usr/bin/env bash
# Whole-program benchmark of kinesphere-index (see bench/README.md).
#
#   bench/index_bench.sh [BUILD_DIR]        # default: build
#
# Builds nothing: it uses BUILD_DIR/bin/kinesphere-index and
# BUILD_DIR/bin/kinesphere-synth. In a temporary folder (removed on exit) it
# writes a synthetic archive of 200 takes of 31 joints at 120 fps (about
# 100 MB of BVH: --frames is tuned to that), indexes it into a fresh
# catalog with -j 1 and -j <all cores> under /usr/bin/time -v, and prints
# MB/s, frames/s (per run and per core) and the peak RSS. It then indexes a
# 50-take archive of the same takes to show that the peak RSS does not grow
# with the archive, and ../shared/mocap (the real-data corpus) if present.
#
# Environment:
#   REPEATS=N      runs per row; the fastest (wall clock) is shown (default 3)
#   TARGET_MB=N    size of the big archive in MB (default 100)
#   TAKES=N        takes of the big archive (default 200)
#   MOCAP_DIR=DIR  real-data folder (default <repo>/../shared/mocap)
#   KEEP_TMP=1     keep the temporary folder (its path is printed)
set -euo pipefail

BUILD=${1:-build}
REPEATS=${REPEATS:-3}
TARGET_MB=${TARGET_MB:-100}
TAKES=${TAKES:-200}
SMALL_TAKES=50
JOINTS_EXTRA=15  # 16-joint body + 15 still joints = 31 joints
FPS=120
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
MOCAP_DIR=${MOCAP_DIR:-$REPO/../shared/mocap}

INDEX=$BUILD/bin/kinesphere-index
SYNTH=$BUILD/bin/kinesphere-synth
for b in "$INDEX" "$SYNTH"; do
  if [[ ! -x $b ]]; then
    echo "index_bench.sh: $b not found: build it first, e.g." >&2
    echo "  cmake --build $BUILD --target kinesphere-index kinesphere-synth" >&2
    exit 2
  fi
done
if [[ ! -x /usr/bin/time ]]; then
  echo "index_bench.sh: /usr/bin/time is missing: apt-get install -y time" >&2
  exit 2
fi

CORES=$(nproc)
TMP=$(mktemp -d "${TMPDIR:-/tmp}/kinesphere-index-bench.XXXXXX")
cleanup() {
  if [[ ${KEEP_TMP:-0} == 1 ]]; then
    echo "kept $TMP"
  else
    rm -rf "$TMP"
  fi
}
trap cleanup EXIT

synth() {  # synth DIR TAKES FRAMES
  "$SYNTH" --archive "$1" --takes "$2" --frames "$3" --fps "$FPS" \
    --extra-joints "$JOINTS_EXTRA"
}

# --frames for TARGET_MB over TAKES takes: the size of a take is linear in
# its frame count, so two small probes give the bytes per frame and header.
synth "$TMP/probe1" 10 100
synth "$TMP/probe2" 10 200
b1=$(cat "$TMP"/probe1/*.bvh | wc -c)
b2=$(cat "$TMP"/probe2/*.bvh | wc -c)
rm -rf "$TMP/probe1" "$TMP/probe2"
FRAMES=$(awk -v b1="$b1" -v b2="$b2" -v mb="$TARGET_MB" -v t="$TAKES" \
  'BEGIN { per = (b2 - b1) / 1000; head = b1 / 10 - 100 * per;
           f = (mb * 1e6 / t - head) / per; printf "%d", f + 0.5 }')

echo "kinesphere-index benchmark: $(uname -m), $CORES cores, $(date -u +%F)"
echo "  $INDEX"
echo "  synthetic takes: 31 joints (96 channels), $FPS fps, $FRAMES frames;" \
  "best of $REPEATS runs per row"
synth "$TMP/big" "$TAKES" "$FRAMES"
synth "$TMP/small" "$SMALL_TAKES" "$FRAMES"

ROWS=()
# run LABEL DIR JOBS: indexes DIR into a fresh catalog REPEATS times and
# appends the fastest run's row to ROWS.
run() {
  local label=$1 dir=$2 jobs=$3
  local best_wall="" best_row="" rss_max=0
  for ((r = 0; r < REPEATS; ++r)); do
    rm -f "$TMP"/bench.db*
    local rc=0
    /usr/bin/time -v -o "$TMP/time.txt" \
      "$INDEX" --db "$TMP/bench.db" -j "$jobs" "$dir" \
      >"$TMP/out.txt" 2>"$TMP/err.txt" || rc=$?
    if ((rc > 1)); then  # 1 = some files failed, the others are indexed
      echo "index_bench.sh: kinesphere-index failed ($rc):" >&2
      cat "$TMP/err.txt" "$TMP/out.txt" >&2
      exit 1
    fi
    # "indexed 200, unchanged 0, failed 0, pruned 0: 120000 frames, 82.5 MB
    # in 4.28 s (...)"
    local summary indexed failed frames mb wall user sys rss
    summary=$(tail -n 1 "$TMP/out.txt")
    indexed=$(sed -E 's/^indexed ([0-9]+),.*/\1/' <<<"$summary")
    failed=$(sed -E 's/.*failed ([0-9]+),.*/\1/' <<<"$summary")
    frames=$(sed -E 's/.*: ([0-9]+) frames,.*/\1/' <<<"$summary")
    mb=$(sed -E 's/.* frames, ([0-9.]+) MB in.*/\1/' <<<"$summary")
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {
             n = split($2, p, ":"); s = 0;
             for (i = 1; i <= n; ++i) s = s * 60 + p[i]; print s }' \
      "$TMP/time.txt")
    user=$(awk -F': ' '/User time/ { print $2 }' "$TMP/time.txt")
    sys=$(awk -F': ' '/System time/ { print $2 }' "$TMP/time.txt")
    rss=$(awk -F': ' '/Maximum resident set size/ { print $2 }' \
      "$TMP/time.txt")
    ((rss > rss_max)) && rss_max=$rss
    if [[ -z $best_wall ]] || awk -v a="$wall" -v b="$best_wall" \
      'BEGIN { exit !(a < b) }'; then
      best_wall=$wall
      best_row=$(awk -v l="$label" -v j="$jobs" -v n="$indexed" \
        -v fl="$failed" -v fr="$frames" -v mb="$mb" -v w="$wall" \
        -v u="$user" -v s="$sys" -v rss="$rss" 'BEGIN {
          cpu = u + s; if (w <= 0) w = 0.001; if (cpu <= 0) cpu = 0.001;
          files = n; if (fl > 0) files = n "+" fl "f";
          printf "%-22s %3d %6s %8d %7.1f %7.2f %7.1f %9.0f %7.1f %9.0f %6.2f %8.1f %7.1f",
            l, j, files, fr, mb, w, mb / w, fr / w, mb / w / j, fr / w / j,
            cpu, mb / cpu, rss / 1024 }')
    fi
  done
  # The peak RSS column is the largest over the repeats.
  ROWS+=("$(awk -v row="$best_row" -v rss="$rss_max" \
    'BEGIN { sub(/ +[0-9.]+$/, "", row); printf "%s %7.1f", row, rss / 1024 }')")
}

run "synthetic ${TAKES} takes" "$TMP/big" 1
run "synthetic ${TAKES} takes" "$TMP/big" "$CORES"
run "synthetic ${SMALL_TAKES} takes" "$TMP/small" 1
run "synthetic ${SMALL_TAKES} takes" "$TMP/small" "$CORES"
if [[ -d $MOCAP_DIR ]]; then
  MOCAP_DIR=$(cd "$MOCAP_DIR" && pwd)
  run "real: shared/mocap" "$MOCAP_DIR" 1
  run "real: shared/mocap" "$MOCAP_DIR" "$CORES"
  if [[ -s $TMP/err.txt ]]; then
    echo "(shared/mocap: $(wc -l <"$TMP/err.txt") files could not be" \
      "indexed; they are left out of the figures)"
  fi
else
  echo "($MOCAP_DIR absent: no real-data rows)"
fi

echo
printf "%-22s %3s %6s %8s %7s %7s %7s %9s %7s %9s %6s %8s %7s\n" \
  "archive" "-j" "files" "frames" "MB" "wall s" "MB/s" "frames/s" \
  "MB/s/c" "frames/s/c" "CPU s" "MB/CPU-s" "RSS MB"
printf '%.0s-' {1..124}
echo
for row in "${ROWS[@]}"; do echo "$row"; done
echo
echo "MB = 10^6 bytes of motion files indexed; wall s = whole program" \
  "(/usr/bin/time, includes the"
echo "directory scan, SQLite and exit); /c = per core (divided by -j);" \
  "CPU s = user + system time;"
echo "MB/CPU-s = MB per CPU-second (the per-core rate, insensitive to other" \
  "load on the machine);"
echo "RSS MB = maximum resident set size (largest of the repeats)."
