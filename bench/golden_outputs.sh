#!/usr/bin/env bash
# The answers of the programs on a fixed set of real takes, written to a
# folder so that two builds can be compared byte for byte (issue 20: a
# restructuring changes no answer).
#
#   bench/golden_outputs.sh BIN_DIR OUT_DIR        # write the answers
#   diff -r OUT_BEFORE OUT_AFTER                   # compare two builds
#
# BIN_DIR holds kinesphere-index and kinesphere-query. The takes are those
# of ../shared/mocap, indexed into OUT_DIR/catalog.db (the indexer's own
# summary line, with its timings, is left out). Every JSON answer and SVG
# picture goes to OUT_DIR/<name>; timings and the catalog itself are not
# compared.
set -euo pipefail
bin=$(cd "$1" && pwd)
out=$2
here=$(cd "$(dirname "$0")/.." && pwd)
mocap="$here/../shared/mocap"
if [ ! -d "$mocap" ]; then
  echo "golden_outputs: $mocap is absent (it holds the real takes)" >&2
  exit 2
fi
mocap=$(cd "$mocap" && pwd)
rm -rf "$out"
mkdir -p "$out"
db="$out/catalog.db"
index() { "$bin/kinesphere-index" --db "$db" "$@" >/dev/null 2>&1 || true; }
query() {  # NAME ARGS...: the answer (and its exit status) into OUT/NAME
  local name=$1
  shift
  local rc=0
  "$bin/kinesphere-query" --db "$db" "$@" >"$out/$name" 2>"$out/$name.err" ||
    rc=$?
  echo "exit $rc" >>"$out/$name.err"
}
index -j 1 "$mocap"  # one thread: the ids are in path order, the same every run

query list.json list --format json
query list.csv list --format csv
query list.txt list
# Takes of every format, with and without pose descriptors.
takes=(assimp/01_01.bvh bandai1/dataset-1_walk_proud_001.bvh
       c3dio/sample_13/Dance.c3d pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh
       pyomeca/markers_analogs.c3d)
for t in "${takes[@]}"; do
  n=$(echo "$t" | tr '/' '_')
  query "summary_$n.json" summary "$t" --format json
  query "summary_all_$n.csv" summary "$t" --all --format csv
  query "summary_$n.txt" summary "$t"
  query "summary_$n.svg.err2" summary "$t" --svg "$out/summary_$n.svg"
  query "info_$n.json" info "$mocap/$t" --format json
  query "info_catalog_$n.txt" info "$t"
  query "similar_$n.json" similar "$t" --format json
done
# Poses: from key-frames of a few takes, from a file's frame, mirrored.
for t in assimp/01_01.bvh bandai1/dataset-1_walk_proud_001.bvh; do
  n=$(echo "$t" | tr '/' '_')
  ids=$("$bin/kinesphere-query" --db "$db" summary "$t" --format json |
        python3 -c 'import json,sys; print(" ".join(str(k["id"]) for k in json.load(sys.stdin)["keyframes"][:3]))')
  for id in $ids; do
    query "pose_kf_$id.json" pose --keyframe "$id" -n 10 --format json
    query "pose_kf_mirror_$id.json" pose --keyframe "$id" -n 10 --mirror --format json
    query "pose_of_$id.json" pose-of "$id"
  done
  query "pose_file_$n.json" pose --file "$mocap/$t" --frame 10 -n 10 --format json
done
query compare_bandai.json compare bandai1/dataset-1_walk_proud_001.bvh \
  bandai1/dataset-1_walk_normal_001.bvh --format json
query compare_bandai.svg.err2 compare bandai1/dataset-1_walk_proud_001.bvh \
  bandai1/dataset-1_walk_normal_001.bvh --svg "$out/compare_bandai.svg"
query compare_assimp.json compare assimp/01_01.bvh assimp/Boxing_Toes.bvh \
  --format json
rm -f "$db" "$db-wal" "$db-shm" "$db-ids"
# The catalog's path is the only thing that differs between two runs into
# two folders: name it by a placeholder.
for f in "$out"/*; do sed -i "s#$out#OUT#g" "$f"; done
echo "golden_outputs: $(ls "$out" | wc -l) answers in $out"
