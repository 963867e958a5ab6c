#!/usr/bin/env bash
# Install what is missing, build everything and run the whole test suite.
# Tests on the real data in ../shared/mocap skip with a message when it is
# absent.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure -j"$(nproc)"
