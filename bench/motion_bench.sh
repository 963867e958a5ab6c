#!/usr/bin/env bash
# The player's motion API on a long take (issue 23): what serving
# /api/performances/ID/motion of a 10-minute take at 120 fps costs (see
# bench/README.md).
#
#   bench/motion_bench.sh [BUILD_DIR]     # default: build
#   MINUTES=10 FPS=120 ROUNDS=5 bench/motion_bench.sh build
#
# Builds nothing: it uses BUILD_DIR/bin/kinesphere-{synth,index,serve}. It
# writes one synthetic dance (kinesphere-synth --dance) of MINUTES at FPS,
# indexes it, starts kinesphere-serve on a free loopback port under
# /usr/bin/time -v, and asks for the take's motion ROUNDS times with the
# cache cold (a server started afresh each round: the file is read, the
# body formed, the answer encoded) and ROUNDS times warm (the cached answer),
# then ?fps=30. Output: the answer's bytes, curl's total times (median and
# largest, ms) and the server's peak resident memory.
set -euo pipefail

BUILD=${1:-build}
MINUTES=${MINUTES:-10}
FPS=${FPS:-120}
ROUNDS=${ROUNDS:-5}
for b in kinesphere-synth kinesphere-index kinesphere-serve; do
  [[ -x $BUILD/bin/$b ]] || { echo "motion_bench.sh: $BUILD/bin/$b is missing: build it first" >&2; exit 2; }
done
command -v /usr/bin/time >/dev/null || { echo "motion_bench.sh: /usr/bin/time is missing (apt-get install time)" >&2; exit 2; }
command -v curl >/dev/null || { echo "motion_bench.sh: curl is missing" >&2; exit 2; }

WORK=$(mktemp -d "${TMPDIR:-/tmp}/kinesphere-motion.XXXXXX")
SERVER=
cleanup() {
  if [[ -n $SERVER ]]; then kill "$(pgrep -P "$SERVER")" 2>/dev/null; wait "$SERVER" 2>/dev/null; fi
  rm -rf "$WORK"
}
trap cleanup EXIT
FRAMES=$(awk -v m="$MINUTES" -v f="$FPS" 'BEGIN { printf "%d", m * 60 * f }')
mkdir -p "$WORK/takes"
"$BUILD/bin/kinesphere-synth" --dance --frames "$FRAMES" --fps "$FPS" -o "$WORK/takes/long.bvh"
"$BUILD/bin/kinesphere-index" --db "$WORK/k.db" "$WORK/takes" >/dev/null
echo "take: $FRAMES frames at $FPS fps ($MINUTES min), $(stat -c %s "$WORK/takes/long.bvh") bytes of BVH"

PORT=
start() {
  PORT=$(( 20000 + RANDOM % 20000 ))
  /usr/bin/time -v -o "$WORK/time" "$BUILD/bin/kinesphere-serve" --db "$WORK/k.db" \
    --port "$PORT" -q >"$WORK/serve.out" 2>&1 &
  SERVER=$!
  for _ in $(seq 100); do
    curl -s -o /dev/null "http://127.0.0.1:$PORT/api/performances" && return
    sleep 0.05
  done
  echo "motion_bench.sh: the server did not start" >&2; cat "$WORK/serve.out" >&2; exit 1
}
stop() {  # the server (the child of /usr/bin/time); prints its peak RSS (KB)
  kill -TERM "$(pgrep -P "$SERVER")"; wait "$SERVER" 2>/dev/null || true; SERVER=
  awk '/Maximum resident/ { print $6 }' "$WORK/time"
}
get() {  # get QUERY: "bytes seconds"
  curl -s -o "$WORK/body" -w "%{size_download} %{time_total}\n" \
    "http://127.0.0.1:$PORT/api/performances/1/motion$1"
}
summary() {  # times in s on stdin -> "median ms, max ms"
  sort -n | awk '{ t[NR] = $1 * 1000 } END { printf "median %.0f ms, max %.0f ms", t[int((NR + 1) / 2)], t[NR] }'
}

: >"$WORK/cold"; : >"$WORK/warm"; RSS=0
for _ in $(seq "$ROUNDS"); do
  start
  get "" | tee -a "$WORK/sizes" | awk '{ print $2 }' >>"$WORK/cold"
  for _ in 1 2; do get "" | awk '{ print $2 }' >>"$WORK/warm"; done
  R=$(stop); (( R > RSS )) && RSS=$R
done
start
get "?fps=30" >"$WORK/fps30"
R=$(stop); (( R > RSS )) && RSS=$R
echo "answer: $(head -1 "$WORK/sizes" | awk '{ print $1 }') bytes at $FPS fps, $(awk '{ print $1 }' "$WORK/fps30") bytes at 30 fps"
echo "cold (file read, body formed, encoded): $(summary <"$WORK/cold") over $ROUNDS rounds"
echo "warm (cached): $(summary <"$WORK/warm")"
echo "?fps=30 cold: $(awk '{ printf "%.0f ms", $2 * 1000 }' "$WORK/fps30")"
echo "server peak RSS: $((RSS / 1024)) MB"
