#!/usr/bin/env bash
# pvbatch with ParaView's Python modules from the private prefix that
# scripts/install-deps.sh unpacks (Debian 12's python3-paraview cannot be
# installed beside libvtk9-dev). Runs under xvfb-run when no display is set.
set -euo pipefail
prefix=${SANDPILE_PARAVIEW_PYTHON:-/opt/sandpile/paraview-python}
export PYTHONPATH="$prefix/usr/lib/python3/dist-packages${PYTHONPATH:+:$PYTHONPATH}"
if [ -z "${DISPLAY:-}" ]; then
  exec xvfb-run -a -s "-screen 0 1280x1024x24" pvbatch "$@"
fi
exec pvbatch "$@"
