#!/usr/bin/env bash
# Scale benchmark: ingest and queries over synthetic archives of growing size
# (issue 13, item 5; see bench/README.md).
#
#   bench/scale_bench.sh [BUILD_DIR]                 # default: build
#   SIZES="1000 10000" bench/scale_bench.sh build    # the default sizes
#   SIZES=100000 nice bench/scale_bench.sh build     # the big one (hours)
#
# Builds nothing: it uses BUILD_DIR/bin/kinesphere-{synth,index,query}. For
# each size N it writes (once: archives are kept in ARCHIVES and reused by
# later runs, so a re-run after a change of the ingest or storage code
# measures the same bytes) an archive of N takes made by kinesphere-synth
# --dance (every limb moving, the seed changes the phases, so every take is
# its own recording), SECONDS_PER_TAKE long at FPS, 16 joints. Then, in a
# fresh catalog:
#   - ingest: kinesphere-index -j JOBS under /usr/bin/time -v (wall, CPU,
#     peak RSS; MB/s = BVH MB / wall), best of INGEST_REPEATS fresh catalogs;
#   - catalog size (the .db after the run, its WAL checkpointed) and the
#     pose index file's size;
#   - cold: the first `pose --keyframe` (builds and saves the pose index);
#   - warm, whole process, with hyperfine (RUNS runs after a warm-up; mean
#     and standard deviation): `list`, `summary PERF`, `pose --keyframe ID`,
#     `pose --file TAKE --time 2`, `similar PERF` (PERF and ID: the take in
#     the middle of the list and its first key-frame; TAKE: its file), each
#     also once under /usr/bin/time -v for its peak RSS.
# Output: one Markdown table row per size on stdout (paste into
# bench/README.md), the details in $OUT/scale-N.txt and hyperfine's JSON in
# $OUT/scale-N-*.json.
#
# Environment:
#   SIZES="1000 10000"     archive sizes in takes
#   SECONDS_PER_TAKE=5     FPS=60      take length and frame rate
#   JOBS=$(nproc)          kinesphere-index -j
#   RUNS=5                 hyperfine runs per query (after 1 warm-up)
#   INGEST_REPEATS=1       fresh-catalog ingests per size (the best is shown)
#   ARCHIVES=DIR           where archives are kept (default
#                          ${TMPDIR:-/tmp}/kinesphere-scale-archives)
#   WORK=DIR               catalogs (default: a temporary folder, removed on
#                          exit unless KEEP_TMP=1)
#   OUT=DIR                logs (default: WORK)
#   QUERIES_ONLY=1         keep WORK's catalogs and their ingest logs from an
#                          earlier run (and the pose index, if present):
#                          measure the queries again (after a change of
#                          the query code, or on a quieter machine)
set -euo pipefail

BUILD=${1:-build}
SIZES=${SIZES:-"1000 10000"}
SECONDS_PER_TAKE=${SECONDS_PER_TAKE:-5}
FPS=${FPS:-60}
JOBS=${JOBS:-$(nproc)}
RUNS=${RUNS:-5}
INGEST_REPEATS=${INGEST_REPEATS:-1}
ARCHIVES=${ARCHIVES:-${TMPDIR:-/tmp}/kinesphere-scale-archives}
FRAMES=$(awk -v s="$SECONDS_PER_TAKE" -v f="$FPS" 'BEGIN { printf "%d", s * f + 0.5 }')

SYNTH=$BUILD/bin/kinesphere-synth
INDEX=$BUILD/bin/kinesphere-index
QUERY=$BUILD/bin/kinesphere-query
for b in "$SYNTH" "$INDEX" "$QUERY"; do
  if [[ ! -x $b ]]; then
    echo "scale_bench.sh: $b not found: build it first, e.g." >&2
    echo "  cmake --build $BUILD --target kinesphere-synth kinesphere-index kinesphere-query" >&2
    exit 2
  fi
done
for t in /usr/bin/time hyperfine python3; do
  if ! command -v "$t" >/dev/null; then
    echo "scale_bench.sh: $t is missing (apt-get install -y time hyperfine python3)" >&2
    exit 2
  fi
done
SYNTH=$(realpath "$SYNTH")
INDEX=$(realpath "$INDEX")
QUERY=$(realpath "$QUERY")

if [[ -n ${WORK:-} ]]; then
  mkdir -p "$WORK"
else
  WORK=$(mktemp -d "${TMPDIR:-/tmp}/kinesphere-scale-bench.XXXXXX")
  if [[ ${KEEP_TMP:-0} != 1 ]]; then
    trap 'rm -rf "$WORK"' EXIT
  else
    echo "keeping $WORK" >&2
  fi
fi
OUT=${OUT:-$WORK}
mkdir -p "$OUT" "$ARCHIVES"

# Seconds and peak RSS (MB) of a run, from its /usr/bin/time -v log:
# "wall user+sys rss_mb".
timed_log() {  # timed_log LOG
  awk -F': ' '
    /Elapsed \(wall clock\)/ { n = split($2, p, ":"); w = 0;
                               for (i = 1; i <= n; i++) w = w * 60 + p[i] }
    /User time/ { u = $2 } /System time/ { s = $2 }
    /Maximum resident set size/ { r = $2 / 1024 }
    END { printf "%.2f %.2f %.0f\n", w, u + s, r }' "$1.time"
}

# One run: LOG.out, LOG.err, LOG.time, and timed_log's line.
timed() {  # timed LOG CMD...
  local log=$1
  shift
  /usr/bin/time -v -o "$log.time" "$@" </dev/null >"$log.out" 2>"$log.err"
  timed_log "$log"
}

# hyperfine's mean and standard deviation: "mean±sd" in seconds.
hyper() {  # hyper JSON NAME CMD...
  local json=$1 name=$2
  shift 2
  hyperfine -N --warmup 1 --runs "$RUNS" --export-json "$json" \
    --command-name "$name" -- "$(printf "%q " "$@")" </dev/null >/dev/null 2>&1 ||
    { echo "FAILED"; return; }
  python3 -c 'import json,sys
r = json.load(open(sys.argv[1]))["results"][0]
print("%.3f±%.3f" % (r["mean"], r["stddev"] or 0))' "$json"
}

echo "# scale benchmark: $(uname -m), $(nproc) cores, $(date -u +%F), load $(cut -d' ' -f1-3 /proc/loadavg)" >&2
echo "# takes: kinesphere-synth --dance, $SECONDS_PER_TAKE s at $FPS fps ($FRAMES frames), 16 joints; index -j $JOBS; queries: mean±sd of $RUNS runs" >&2
echo "| takes | BVH MB | frames | key-frames | ingest s | MB/s | CPU s | ingest RSS MB | catalog MB (% of BVH) | pose index MB | cold pose s | list s | summary s | pose s | pose --file s | similar s | query RSS MB |"
echo "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"

for N in $SIZES; do
  ARCH=$ARCHIVES/dance-$N-${SECONDS_PER_TAKE}s-${FPS}fps
  if [[ ! -f $ARCH/.complete ]]; then
    rm -rf "$ARCH"
    echo "writing $N takes into $ARCH" >&2
    "$SYNTH" --archive "$ARCH" --takes "$N" --frames "$FRAMES" --fps "$FPS" --dance
    touch "$ARCH/.complete"
  fi
  LOG=$OUT/scale-$N
  : >"$LOG.txt"
  CAT=$WORK/scale-$N.db
  best_wall="" best=""
  if [[ ${QUERIES_ONLY:-0} == 1 ]]; then
    [[ -f $CAT && -f $LOG-ingest.time ]] ||
      { echo "scale_bench.sh: QUERIES_ONLY=1 but no $CAT or $LOG-ingest.time" >&2; exit 2; }
    best=$(timed_log "$LOG-ingest")
    summary_line=$(cat "$LOG-ingest.out" "$LOG-ingest.err" | grep -E "^indexed " | tail -1 || true)
    echo "ingest (an earlier run): wall CPU RSS = $best; $summary_line" >>"$LOG.txt"
  fi
  for r in $(seq 1 "$INGEST_REPEATS"); do
    [[ ${QUERIES_ONLY:-0} == 1 ]] && break
    rm -f "$CAT" "$CAT"-* "$CAT".*
    sync
    res=$(timed "$LOG-ingest" "$INDEX" --db "$CAT" -j "$JOBS" "$ARCH")
    echo "ingest run $r: wall CPU RSS = $res; $(cat "$LOG-ingest.out" "$LOG-ingest.err" | grep -E "^indexed " | tail -1)" >>"$LOG.txt"
    wall=${res%% *}
    if [[ -z $best_wall ]] || awk -v a="$wall" -v b="$best_wall" 'BEGIN { exit !(a < b) }'; then
      best_wall=$wall best=$res
      summary_line=$(cat "$LOG-ingest.out" "$LOG-ingest.err" | grep -E "^indexed " | tail -1 || true)
    fi
  done
  read -r ING_WALL ING_CPU ING_RSS <<<"$best"
  # "indexed N, ...: F frames, M MB in S s (...)" from kinesphere-index.
  MB=$(sed -nE 's/.* frames, ([0-9.]+) MB in .*/\1/p' <<<"$summary_line")
  ALLFRAMES=$(sed -nE 's/.*: ([0-9]+) frames, .*/\1/p' <<<"$summary_line")
  MBPS=$(awk -v m="$MB" -v w="$ING_WALL" 'BEGIN { printf "%.1f", m / w }')
  sqlite3 "$CAT" 'PRAGMA wal_checkpoint(TRUNCATE);' >/dev/null 2>&1 || true
  CAT_MB=$(awk -v b="$(stat -c %s "$CAT")" 'BEGIN { printf "%.1f", b / 1e6 }')
  CAT_PCT=$(awk -v c="$CAT_MB" -v m="$MB" 'BEGIN { printf "%.1f", 100 * c / m }')

  # The performance in the middle of the list, its first key-frame, its file.
  "$QUERY" --db "$CAT" list --format csv >"$LOG-list.csv"
  MID=$(awk -F, -v n="$N" 'NR == int(n / 2) + 1 { print $1 }' "$LOG-list.csv")
  TAKE=$(awk -F, -v n="$N" 'NR == int(n / 2) + 1 { print $2 }' "$LOG-list.csv")
  KEYS=$(awk -F, 'NR > 1 { s += $6 } END { print s }' "$LOG-list.csv")
  KF=$("$QUERY" --db "$CAT" summary "$MID" --format json |
    python3 -c 'import json,sys; print(json.load(sys.stdin)["keyframes"][0]["id"])')
  echo "middle: performance $MID ($TAKE), key-frame $KF; $KEYS selected key-frames" >>"$LOG.txt"

  if [[ ${QUERIES_ONLY:-0} == 1 && -f $LOG-cold.time ]] &&
    [[ -f $CAT.poses-selected-context.idx || $KEYS -lt 8000 ]]; then
    cold=$(timed_log "$LOG-cold")  # the index was built by that run
  else
    cold=$(timed "$LOG-cold" "$QUERY" --db "$CAT" pose --keyframe "$KF")
  fi
  COLD=${cold%% *}
  IDX_MB=$(awk -v b="$(stat -c %s "$CAT.poses-selected-context.idx" 2>/dev/null || echo 0)" \
    'BEGIN { printf "%.1f", b / 1e6 }')
  echo "cold pose (builds the index): wall CPU RSS = $cold" >>"$LOG.txt"

  declare -A T
  RSS=0
  while IFS='|' read -r name args; do
    read -r -a argv <<<"$args"
    T[$name]=$(hyper "$LOG-$name.json" "$name" "$QUERY" --db "$CAT" "${argv[@]}")
    one=$(timed "$LOG-$name" "$QUERY" --db "$CAT" "${argv[@]}")
    echo "$name: ${T[$name]} s (hyperfine); one run wall CPU RSS = $one" >>"$LOG.txt"
    r=${one##* }
    ((r > RSS)) && RSS=$r
  done <<EOF
list|list
summary|summary $MID
pose|pose --keyframe $KF
posefile|pose --file $TAKE --time 2
similar|similar $MID
EOF
  echo "| $N | $MB | $ALLFRAMES | $KEYS | $ING_WALL | $MBPS | $ING_CPU | $ING_RSS | $CAT_MB ($CAT_PCT%) | $IDX_MB | $COLD | ${T[list]} | ${T[summary]} | ${T[pose]} | ${T[posefile]} | ${T[similar]} | $RSS |"
  unset T
done
