#!/usr/bin/env bash
# Merges what a fuzz run grew into the committed corpus, keeping it small:
# libFuzzer's set-cover merge keeps only the inputs that add coverage beyond
# the seeds (which stay where they are and are not copied into the corpus).
#   update_corpus.sh FUZZER NAME WORKDIR      (then: git add fuzz/corpus/NAME)
set -euo pipefail
fuzzer=$1 name=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
source "$here/seeds.sh"
fresh=$(mktemp -d)
copySeeds "$name" "$root" "$fresh/merged"
seedNames=$(ls "$fresh/merged")
mkdir -p "$here/corpus/$name" "$work/corpus"
"$fuzzer" -merge=1 -use_counters=0 -max_len=8192 "$fresh/merged" "$here/corpus/$name" "$work/corpus"
(cd "$fresh/merged" && for s in $seedNames; do rm -f "$s"; done)
rm -f "$here/corpus/$name"/*
cp "$fresh/merged"/* "$here/corpus/$name"/ 2>/dev/null || true
rm -rf "$fresh"
echo "update_corpus.sh: fuzz/corpus/$name has $(ls "$here/corpus/$name" | wc -l) inputs, $(du -sh "$here/corpus/$name" | cut -f1)"
