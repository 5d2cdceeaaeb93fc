#!/bin/sh
# Runs a GUI test binary under a private X server: xvfb-run -a picks a free
# display, so the tests need no DISPLAY of their own. Listing tests
# (gtest discovery at build time) needs no display and runs directly.
case " $* " in
  *" --gtest_list_tests"*) exec "$@" ;;
esac
if ! command -v xvfb-run >/dev/null 2>&1; then
  echo "run_under_xvfb.sh: xvfb-run not found; the GUI tests need it (Debian: apt-get install xvfb xauth)" >&2
  exit 1
fi
if ! command -v xauth >/dev/null 2>&1; then
  echo "run_under_xvfb.sh: xauth not found; xvfb-run needs it (Debian: apt-get install xauth)" >&2
  exit 1
fi
export QT_QPA_PLATFORM=xcb
export OMP_WAIT_POLICY=PASSIVE
exec xvfb-run -a -s "-screen 0 1600x1000x24 -nolisten tcp" "$@"
