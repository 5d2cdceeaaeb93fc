#!/usr/bin/env bash
# Driver of the paraview ctests (tests/paraview/CMakeLists.txt).
#   run_pv_test.sh serial   SANDPILE_EXE        WORKDIR
#   run_pv_test.sh parallel PV_WRITE_VARIANTS   WORKDIR
# Finds a pvbatch that can import paraview.simple ($SANDPILE_PVBATCH, the
# CMake cache value SANDPILE_PVBATCH, pvbatch on PATH) and
# FAILS with a clear message when there is none: CI installs ParaView.
set -euo pipefail
mode=$1 exe=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
src=${SANDPILE_SOURCE_DIR:-$(cd "$here/../.." && pwd)}
fail() { echo "FAIL: $*" >&2; exit 1; }

command -v xvfb-run >/dev/null || fail "xvfb-run not found (apt-get install xvfb xauth)"
# A display number of our own: concurrent `xvfb-run -a` calls that all start at
# :99 race for it, and a client can lose its server ("bad X server connection").
# Its Xauthority goes under WORKDIR (TMPDIR): files in a shared /tmp may be
# cleaned away under a running server.
# pvbatch (Debian 5.11) now and then fails XOpenDisplay on a live Xvfb ("bad X
# server connection", seen on a loaded machine while xdpyinfo connects fine):
# such a run is retried, up to 6 times; any other failure is final.
xvfb() {
  local try rc log="$work/pvbatch-$RANDOM.log"
  for try in 1 2 3 4 5 6; do
    rc=0
    TMPDIR="$work" xvfb-run -a -n $((200 + RANDOM % 600)) -s "-screen 0 1280x1024x24" "$@" >"$log" 2>&1 || rc=$?
    grep -v '^ *[0-9]* *0x' "$log" || true
    if [ $rc -ne 0 ] && grep -q "bad X server connection" "$log"; then
      echo "run_pv_test: X connection failure, retrying ($try/6)"; continue
    fi
    return $rc
  done
  return 1
}
rm -rf "$work"; mkdir -p "$work"
cat > "$work/probe.py" <<'PY'
import paraview.simple
from paraview import servermanager
print("pvbatch-ok", servermanager.vtkSMProxyManager.GetParaViewSourceVersion())
PY
# Debian 12: python3-paraview conflicts with libvtk9-dev's python3-vtk9, so
# scripts/install-deps.sh unpacks it into a private prefix (scripts/pvbatch.sh).
pvpython=${SANDPILE_PARAVIEW_PYTHON:-/opt/sandpile/paraview-python}/usr/lib/python3/dist-packages
if [ -d "$pvpython/paraview" ]; then export PYTHONPATH="$pvpython${PYTHONPATH:+:$PYTHONPATH}"; fi
pvbatch=""
tried=()
for c in "${SANDPILE_PVBATCH:-}" "${SANDPILE_PVBATCH_CMAKE:-}" "$(command -v pvbatch || true)"; do
  [ -n "$c" ] && [ -x "$c" ] || continue
  tried+=("$c")
  if out=$(xvfb "$c" "$work/probe.py" 2>&1) && grep -q pvbatch-ok <<<"$out"; then
    pvbatch=$c; echo "using $c: $(grep pvbatch-ok <<<"$out")"; break
  fi
  echo "pvbatch $c cannot import paraview.simple:"; tail -3 <<<"$out"
done
[ -n "$pvbatch" ] || fail "no working pvbatch (tried: ${tried[*]:-none}). Install ParaView with scripts/install-deps.sh (paraview + python3-paraview unpacked into /opt/sandpile/paraview-python; see docs/paraview.md), or set SANDPILE_PVBATCH / SANDPILE_PARAVIEW_PYTHON."

case $mode in
  serial)
    "$exe" run "$src/tests/paraview/small_funnel.json" -o "$work/run" --force -q --threads 1
    xvfb "$pvbatch" "$src/tests/paraview/check_run.py" "$work/run" \
      --baseline "$src/tests/baselines/paraview_small_funnel.png" --out "$work"
    ;;
  parallel)
    command -v mpiexec >/dev/null || fail "mpiexec not found (apt-get install mpi-default-bin)"
    mpiflags=()
    if mpiexec --version 2>&1 | grep -qi "open mpi\|openrte"; then mpiflags=(--allow-run-as-root --oversubscribe); fi
    "$exe" "$src/tests/paraview/small_funnel.json" "$work" 0.04 4
    xvfb "$pvbatch" "$src/tests/paraview/check_series.py" "$work/serial" --dump "$work/serial.json" --ranks 1
    xvfb mpiexec "${mpiflags[@]}" -n 2 "$pvbatch" "$src/tests/paraview/check_series.py" "$work/parts" \
      --dump "$work/parts.json" --ranks 2 --pieces 4
    xvfb "$pvbatch" "$src/tests/paraview/check_series.py" "$work/grains" --dump "$work/grains.json" --ranks 1
    python3 "$src/tests/paraview/compare_series.py" "$work/serial.json" "$work/parts.json" "$work/grains.json"
    ;;
  *) fail "unknown mode $mode" ;;
esac
echo "PASS"
