#!/usr/bin/env bash
# Builds (Release) and runs the test suite with ctest.
# Usage: scripts/test.sh [--long] [extra ctest args]   (BUILD_DIR overrides build-test/)
# By default the tests labelled `long` (~15 min on 2 cores: the 1,000-grain column for 1e6
# steps, docs/hard-cases.md) are left out (ctest -LE long); --long runs only
# them (ctest -L long).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build-test}
select=(-LE long)
if [[ "${1:-}" == "--long" ]]; then
  shift
  select=(-L long)
fi
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSANDPILE_BUILD_BENCH=OFF
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" "${select[@]}" "$@"
