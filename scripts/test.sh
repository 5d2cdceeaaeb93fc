#!/usr/bin/env bash
# Builds (Release) and runs the whole test suite with ctest.
# Usage: scripts/test.sh [extra ctest args]   (BUILD_DIR overrides build-test/)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build-test}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSANDPILE_BUILD_BENCH=OFF
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" "$@"
