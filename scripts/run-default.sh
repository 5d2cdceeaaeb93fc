#!/usr/bin/env bash
# One command from a fresh Debian 12 machine: install dependencies, build in
# Release, and pour the built-in default funnel scene into runs/default-funnel.
# Extra arguments go to `sandpile run` (e.g. --force, --duration 0.1).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target sandpile
./build/app/sandpile run "$@"
