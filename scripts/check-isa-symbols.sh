#!/usr/bin/env bash
# The instruction-set units of the pair stage (pair_kernel_sse2/avx2/avx512)
# are compiled with their own -m flags. Any inline function they emit as a
# weak symbol that other units share (std::min, a header's helper) could be
# the copy the linker keeps, and a CPU without that instruction set would
# fault in it. So each unit may define, as weak symbols, only the kernels
# instantiated for its own xsimd architecture.
# Usage: check-isa-symbols.sh libsandpile_solver.a
set -euo pipefail
lib=$1
bad=$(nm -C --defined-only "$lib" | awk '
  /^pair_kernel_(sse2|avx2|avx512)\.cpp\.o:$/ { unit = $0; sub(/\.cpp\.o:$/, "", unit); sub(/^pair_kernel_/, "", unit); next }
  /\.o:$/ { unit = ""; next }
  unit != "" && $2 == "W" {
    arch = (unit == "avx512") ? "xsimd::avx512bw" : "xsimd::" unit
    if (index($0, arch ">") == 0) print unit ": " substr($0, index($0, $3))
  }')
units=$(nm -C --defined-only "$lib" | grep -cE '^pair_kernel_(sse2|avx2|avx512)\.cpp\.o:$' || true)
if [[ "$units" -eq 0 ]]; then
  echo "check-isa-symbols: no instruction-set units in $lib" >&2
  exit 1
fi
if [[ -n "$bad" ]]; then
  echo "check-isa-symbols: weak symbols not of the unit's own architecture:" >&2
  echo "$bad" >&2
  exit 1
fi
echo "check-isa-symbols: $units units, only their own kernels as weak symbols"
