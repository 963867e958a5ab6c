#!/usr/bin/env bash
# Runs the libFuzzer targets of fuzz/ for a given time each.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#
# SECONDS: how long each target runs (default 60). TARGET: bvh, c3d, trc,
# asf_amc, pose_json, pose_index (default: all). JOBS=N runs N targets at once (default 1).
# BUILD=dir is the build folder (default build-fuzz; configured with clang
# and -DKINESPHERE_BUILD_FUZZERS=ON when absent).
#
# Each target starts from a seed corpus of the project's fixtures (and the
# regression inputs in fixtures/fuzz/; for pose_json and pose_index, inputs
# made by fuzz/make_seeds with the project's code) and keeps what it learns in
# $BUILD/corpus/<target>; crashing inputs land in $BUILD/artifacts/<target>/
# and should become regression fixtures in fixtures/fuzz/<target>/ (see
# fixtures/fuzz/README.md). The last lines of each log (exec count, result)
# are printed at the end; the logs are $BUILD/logs/<target>.log.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
SECONDS_EACH=${1:-60}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] &&
  TARGETS=(bvh c3d trc asf_amc pose_json pose_index)
JOBS=${JOBS:-1}
BUILD=${BUILD:-build-fuzz}

if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER=clang++ -DKINESPHERE_BUILD_FUZZERS=ON \
    -DKINESPHERE_BUILD_TESTS=OFF -DKINESPHERE_BUILD_BENCH=OFF \
    -DKINESPHERE_BUILD_PROGRAMS=OFF
fi
names=()
for t in "${TARGETS[@]}"; do names+=("${t}_fuzzer"); done
cmake --build "$BUILD" -j"$JOBS" --target "${names[@]}" make_seeds

# The seed corpus: fixtures by extension; ASF+AMC pairs joined by the
# separator asf_amc_fuzzer splits on.
seed() {
  local t=$1 dir=$2
  mkdir -p "$dir"
  case $t in
    asf_amc)
      for amc in $(find fixtures -name '*.amc'); do
        local asf=${amc%.amc}.asf
        [ -f "$asf" ] || continue
        { cat "$asf"; printf '\n#--AMC--\n'; cat "$amc"; } \
          >"$dir/seed_$(basename "${amc%.amc}")"
      done ;;
    pose_index) "$BUILD/fuzz/make_seeds" index "$dir" ;;
    pose_json) "$BUILD/fuzz/make_seeds" pose-json "$dir" ;;
    *)
      find fixtures -name "*.$t" -not -path 'fixtures/fuzz/*' \
        -exec cp {} "$dir/" \; ;;
  esac
  if [ -d "fixtures/fuzz/$t" ]; then
    find "fixtures/fuzz/$t" -type f -not -name '*.expect' \
      -not -name '*.asf' -exec cp {} "$dir/" \;
  fi
}

run() {
  local t=$1
  local corpus=$BUILD/corpus/$t seeds=$BUILD/seeds/$t
  rm -rf "$seeds"
  seed "$t" "$seeds"
  mkdir -p "$corpus" "$BUILD/artifacts/$t" "$BUILD/logs"
  "$BUILD/fuzz/${t}_fuzzer" "$corpus" "$seeds" \
    -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$BUILD/artifacts/$t/" >"$BUILD/logs/$t.log" 2>&1 &&
    echo "$t: clean" || echo "$t: FAILED (exit $?), see $BUILD/logs/$t.log"
}

pids=()
for t in "${TARGETS[@]}"; do
  run "$t" &
  pids+=($!)
  while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n || true; done
done
wait
for t in "${TARGETS[@]}"; do
  echo "== $t"
  grep -E 'stat::number_of_executed_units|Done [0-9]+ runs|ERROR:|SUMMARY:' \
    "$BUILD/logs/$t.log" || true
  ls "$BUILD/artifacts/$t" 2>/dev/null | sed 's/^/  artifact: /'
done
