#!/usr/bin/env bash
# Runs one fuzz target for a fixed time (docs/bad-input.md).
#   run_fuzzer.sh FUZZER NAME SECONDS WORKDIR
# First replays every input in fuzz/regressions/NAME/ (crashes found before:
# each must now pass), then fuzzes for SECONDS seconds starting from the
# committed corpus fuzz/corpus/NAME/ and the seeds (for scenes: the scenes
# under resources/ and tests/). New inputs go to WORKDIR/corpus, never into the
# source tree; a crash, sanitizer report, leak, out-of-memory or slow input
# fails the run and is saved under WORKDIR/artifacts/ (the path is printed):
# copy it to fuzz/regressions/NAME/, fix the bug, commit both.
# fuzz/update_corpus.sh merges WORKDIR/corpus into fuzz/corpus/NAME.
set -euo pipefail
if [ $# -ne 4 ]; then
  echo "usage: run_fuzzer.sh FUZZER NAME SECONDS WORKDIR" >&2
  exit 2
fi
fuzzer=$1 name=$2 seconds=$3 work=$4
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
# shellcheck source=fuzz/seeds.sh
source "$here/seeds.sh"
mkdir -p "$work/corpus" "$work/artifacts"
flags=(-timeout=10 -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1 -artifact_prefix="$work/artifacts/")
[ -f "$here/$name.dict" ] && flags+=(-dict="$here/$name.dict")
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

regressions=("$here/regressions/$name"/*)
if [ -e "${regressions[0]}" ]; then
  echo "run_fuzzer.sh: replaying ${#regressions[@]} regression input(s) of $name"
  "$fuzzer" "${flags[@]}" "${regressions[@]}"
fi
copySeeds "$name" "$root" "$work/seeds"
echo "run_fuzzer.sh: fuzzing $name for $seconds s from fuzz/corpus/$name ($(ls "$here/corpus/$name" | wc -l) inputs) and $(ls "$work/seeds" | wc -l) seed(s)"
"$fuzzer" "${flags[@]}" -max_total_time="$seconds" "$work/corpus" "$here/corpus/$name" "$work/seeds"
echo "run_fuzzer.sh: $name: no crash in $seconds s; $(ls "$work/corpus" | wc -l) new input(s) in $work/corpus"
