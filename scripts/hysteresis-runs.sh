#!/usr/bin/env bash
# The tilt experiments of docs/calibration.md ("Hysteresis"): each scene of
# resources/scenes/experiments/hysteresis*.json poured, then tilted at
# 1 deg/s, into OUT/NAME (default build/hysteresis), and analysed.
# Resumable: a folder with a checkpoint goes on where it stopped.
# Usage: scripts/hysteresis-runs.sh [OUT] [THREADS]
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-build/hysteresis}
threads=${2:-2}
exe=${SANDPILE:-build-test/app/sandpile}
mkdir -p "$out"
for name in hysteresis hysteresis-mur03 hysteresis-spheres hysteresis-spheres-mur03; do
  scene=resources/scenes/experiments/$name.json
  dir="$out/$name"
  if [ -f "$dir/run.json" ] && grep -q '"status": "finished"' "$dir/run.json"; then
    echo "$name: finished"
  elif [ -f "$dir/checkpoint.bin" ]; then
    echo "$name: resuming"
    "$exe" run --resume "$dir" --threads "$threads" --quiet >> "$out/$name.log" 2>&1
  else
    echo "$name: starting"
    "$exe" run "$scene" -o "$dir" --force --threads "$threads" --per-grain --quiet >> "$out/$name.log" 2>&1
  fi
  "$exe" analyze "$dir" >> "$out/$name.log" 2>&1
done
