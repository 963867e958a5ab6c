#!/usr/bin/env bash
# Quick start: install what is missing, build, index the bundled generated
# takes into build/demo.db and print the catalog and one take's summary.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target kinesphere-index kinesphere-query >/dev/null
rm -f build/demo.db build/demo.db-wal build/demo.db-shm
build/bin/kinesphere-index --db build/demo.db fixtures/generated
build/bin/kinesphere-query --db build/demo.db list
build/bin/kinesphere-query --db build/demo.db summary arms_wave_60fps.bvh
