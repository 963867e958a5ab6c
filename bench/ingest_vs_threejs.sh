#!/usr/bin/env bash
# kinesphere-index -j1 (the whole ingest: walk, read, hash, parse + forward
# kinematics, volume curve, extrema, selection, descriptors, SQLite) against
# three.js's BVHLoader doing only parse + forward kinematics of every joint
# of every frame (bench/threejs_peer/peer.mjs), over the same BVH files, each
# as one whole process. See bench/README.md.
#
#   bench/ingest_vs_threejs.sh [BUILD_DIR]      # default: build
#
# Environment:
#   MOCAP_DIR=DIR   the BVH files under DIR (default <repo>/../shared/mocap)
#   RUNS=N          hyperfine runs per command (default 10)
#   PEER_DIR=DIR    where three.js is installed (default: a temporary folder,
#                   removed on exit; give a folder to keep it between runs)
#   PIN=1           run both on one core (taskset -c 0): the single-core
#                   comparison, whatever the other core does
#
# Needs node + npm (three.js is fetched by `npm install` into PEER_DIR; the
# version is pinned in bench/threejs_peer/package.json) and hyperfine
# (apt-get install -y hyperfine).
set -euo pipefail

BUILD=${1:-build}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
MOCAP_DIR=${MOCAP_DIR:-$REPO/../shared/mocap}
RUNS=${RUNS:-10}
INDEX=$(cd "$BUILD" && pwd)/bin/kinesphere-index
for tool in node npm hyperfine; do
  command -v "$tool" >/dev/null || {
    echo "ingest_vs_threejs.sh: $tool is missing" >&2
    exit 2
  }
done
[[ -x $INDEX ]] || {
  echo "ingest_vs_threejs.sh: $INDEX not found: build it first" >&2
  exit 2
}
[[ -d $MOCAP_DIR ]] || {
  echo "ingest_vs_threejs.sh: $MOCAP_DIR is not a folder" >&2
  exit 2
}

TMP=$(mktemp -d "${TMPDIR:-/tmp}/kinesphere-vs-threejs.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
PEER_DIR=${PEER_DIR:-$TMP/peer}
mkdir -p "$PEER_DIR"
cp "$REPO/bench/threejs_peer/package.json" "$REPO/bench/threejs_peer/peer.mjs" \
  "$PEER_DIR/"
if [[ ! -f $PEER_DIR/node_modules/three/package.json ]]; then
  (cd "$PEER_DIR" && npm install --no-audit --no-fund --no-package-lock \
    --loglevel=error >/dev/null)
fi
THREE_VERSION=$(node -p "require('$PEER_DIR/node_modules/three/package.json').version")

# The same files for both, in one sorted list.
find "$MOCAP_DIR" -type f -name '*.bvh' | LC_ALL=C sort >"$TMP/files.txt"
NFILES=$(wc -l <"$TMP/files.txt")
MB=$(xargs -d '\n' cat <"$TMP/files.txt" | wc -c | awk '{ printf "%.1f", $1 / 1e6 }')
# A folder of links, so that kinesphere-index is given one PATH, not 193.
mkdir -p "$TMP/bvh"
i=0
while IFS= read -r f; do
  ln -s "$f" "$TMP/bvh/$(printf '%04d' $i)_$(basename "$f")"
  i=$((i + 1))
done <"$TMP/files.txt"

PREFIX=()
[[ ${PIN:-0} == 1 ]] && PREFIX=(taskset -c 0)
echo "ingest vs three.js $THREE_VERSION (node $(node --version)): $NFILES BVH" \
  "files, $MB MB, $(nproc) cores, load: $(cut -d' ' -f1-3 /proc/loadavg)" \
  "${PREFIX[*]:+(pinned: ${PREFIX[*]})}"
echo "  peer check: $("${PREFIX[@]}" node "$PEER_DIR/peer.mjs" $(cat "$TMP/files.txt"))"
echo "  ingest check: $("${PREFIX[@]}" "$INDEX" --db "$TMP/check.db" -j1 "$TMP/bvh" | tail -n 1)"
rm -f "$TMP"/check.db*

hyperfine -N --style basic --runs "$RUNS" --warmup 1 \
  --export-json "$TMP/h.json" \
  --prepare "rm -f $TMP/h.db $TMP/h.db-wal $TMP/h.db-shm $TMP/h.db-ids" \
  -n "kinesphere-index -j1" "${PREFIX[*]} $INDEX --db $TMP/h.db -j1 $TMP/bvh" \
  -n "three.js parse+FK" "${PREFIX[*]} node $PEER_DIR/peer.mjs $(tr '\n' ' ' <"$TMP/files.txt")" \
  >/dev/null
node -e '
const r = require(process.argv[1]).results;
const f = (x) => x.toFixed(3);
for (const b of r)
  console.log(`  ${b.command.padEnd(22)} mean ${f(b.mean)} s  min ${f(b.min)} s  median ${f(b.median)} s  (user ${f(b.user)} s, system ${f(b.system)} s)`);
const [k, t] = r;
console.log(`  three.js / ingest: mean ${(t.mean / k.mean).toFixed(1)}x, min ${(t.min / k.min).toFixed(1)}x, median ${(t.median / k.median).toFixed(1)}x, CPU (user+system) ${((t.user + t.system) / (k.user + k.system)).toFixed(1)}x`);
' "$TMP/h.json"
echo "  load after: $(cut -d' ' -f1-3 /proc/loadavg)"
