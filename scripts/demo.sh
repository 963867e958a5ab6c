#!/usr/bin/env bash
# Quick start: install what is missing, build, index the bundled generated
# takes into build/demo.db and print the catalog, one take's summary (and its
# picture, build/demo.svg) and a query by pose.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target kinesphere-index kinesphere-query >/dev/null
rm -f build/demo.db build/demo.db-wal build/demo.db-shm
build/bin/kinesphere-index --db build/demo.db fixtures/generated
build/bin/kinesphere-query --db build/demo.db list
build/bin/kinesphere-query --db build/demo.db summary arms_wave_60fps.bvh --svg build/demo.svg
echo "(the summary as a picture: build/demo.svg)"
echo
build/bin/kinesphere-query --db build/demo.db pose \
  --file fixtures/generated/arms_wave_noisy_120fps.bvh --time 0.5 -n 3
