#!/usr/bin/env bash
# Identical copies at scale (issue 19, point 12): N byte-identical takes (a
# calibration pose copied into every session folder) and what kinesphere-query
# answers about them cost (see bench/README.md).
#
#   bench/copies_bench.sh [BUILD_DIR]          # default: build
#   SIZES="100 1000 2000" bench/copies_bench.sh build
#
# Builds nothing: it uses BUILD_DIR/bin/kinesphere-{index,query}. For each N
# it writes N session folders, each holding the same take
# (fixtures/generated/arms_wave_60fps.bvh, byte for byte), indexes them
# into a fresh catalog, and
# measures with /usr/bin/time -v (peak resident memory, wall time) and wc -c
# (bytes written to stdout):
#   list --format json, list (the table), summary ID --format json and
#   summary ID (the table), ID being the first copy.
# Output: one Markdown table row per size and command on stdout.
set -euo pipefail

BUILD=${1:-build}
SIZES=${SIZES:-"100 1000 2000"}
INDEX=$BUILD/bin/kinesphere-index
QUERY=$BUILD/bin/kinesphere-query
HERE=$(cd "$(dirname "$0")/.." && pwd)
for b in "$INDEX" "$QUERY"; do
  [[ -x $b ]] || { echo "copies_bench.sh: $b is missing: build it first" >&2; exit 2; }
done
command -v /usr/bin/time >/dev/null || { echo "copies_bench.sh: /usr/bin/time is missing (apt-get install time)" >&2; exit 2; }

WORK=$(mktemp -d "${TMPDIR:-/tmp}/kinesphere-copies.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
COPY=$HERE/fixtures/generated/arms_wave_60fps.bvh

# measure LABEL CMD...: one table row (bytes of stdout, peak RSS, wall).
measure() {
  local label=$1
  shift
  /usr/bin/time -v -o "$WORK/time" "$@" >"$WORK/out" 2>"$WORK/err" || {
    echo "copies_bench.sh: $label failed:" >&2
    cat "$WORK/err" >&2
    exit 1
  }
  local bytes rss wall
  bytes=$(wc -c <"$WORK/out")
  rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$WORK/time")
  wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$WORK/time")
  printf '| %s | %s | %s | %.1f | %s |\n' "$N" "$label" "$bytes" \
    "$(awk -v k="$rss" 'BEGIN { print k / 1024 }')" "$wall"
}

echo "| N | command | stdout bytes | peak RSS MB | wall (m:ss) |"
echo "|---|---|---|---|---|"
for N in $SIZES; do
  archive=$WORK/archive-$N
  rm -rf "$archive" "$WORK/k.db"*
  for ((i = 0; i < N; ++i)); do
    d=$archive/session_$(printf '%05d' "$i")
    mkdir -p "$d"
    cp "$COPY" "$d/calibration.bvh"
  done
  "$INDEX" --db "$WORK/k.db" "$archive" >/dev/null
  id=$("$QUERY" --db "$WORK/k.db" list --format csv |
    awk -F, '/calibration.bvh/ && !id { id = $1 } END { print id }')
  measure "list --format json" "$QUERY" --db "$WORK/k.db" list --format json
  measure "list" "$QUERY" --db "$WORK/k.db" list
  measure "summary ID --format json" "$QUERY" --db "$WORK/k.db" summary "$id" --format json
  measure "summary ID" "$QUERY" --db "$WORK/k.db" summary "$id"
done
