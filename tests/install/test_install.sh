#!/usr/bin/env bash
# Installs the build into a temporary prefix (cmake --install) and checks
# that the installed `sandpile` pours the built-in default scene for a few
# steps from another folder, that the scenes, the ParaView script, the
# .desktop entry and its icon are where a Debian user looks for them, and
# that `cpack -G DEB` builds a package whose dependencies are Debian
# packages (dpkg-shlibdeps) and which holds the same files.
# Usage: test_install.sh BUILD_DIR WORK_DIR
set -euo pipefail
build=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
fail() { echo "test_install: $*" >&2; exit 1; }
for f in bin/sandpile bin/sandpile-pvbatch share/sandpile/scenes/default.json share/sandpile/scenes/paper.json \
         share/sandpile/paraview/open_run.py share/doc/sandpile/README.md; do
  [ -e "$prefix/$f" ] || fail "$f is not installed"
done
[ -x "$prefix/bin/sandpile" ] || fail "bin/sandpile is not executable"
if [ -e "$build/ui/sandpile-gui" ]; then
  for f in bin/sandpile-gui share/applications/sandpile.desktop share/icons/hicolor/scalable/apps/sandpile.svg; do
    [ -e "$prefix/$f" ] || fail "$f is not installed"
  done
  grep -q '^Exec=sandpile-gui' "$prefix/share/applications/sandpile.desktop" || fail "the .desktop entry does not run sandpile-gui"
  grep -q '^Icon=sandpile$' "$prefix/share/applications/sandpile.desktop" || fail "the .desktop entry names no icon"
fi
# The installed program, from a folder that is not the source tree: the
# built-in default scene, a few steps, and an installed scene validated.
mkdir -p "$work/elsewhere"
cd "$work/elsewhere"
"$prefix/bin/sandpile" --version | grep -q . || fail "sandpile --version printed nothing"
"$prefix/bin/sandpile" run --duration 0.0005 -o run --quiet --threads 1 || fail "the installed sandpile did not run the default scene"
[ -s run/energy.csv ] && [ -s run/final_grains.csv ] && [ -s run/sandpile.pvd ] || fail "the run folder is incomplete"
[ "$(wc -l < run/energy.csv)" -eq 7 ] || fail "energy.csv of 0.5 ms should hold the header and 6 rows"
"$prefix/bin/sandpile" validate "$prefix/share/sandpile/scenes/paper-law.json" > /dev/null || fail "an installed scene does not validate"
# The Debian package.
cd "$work"
cpack -G DEB -B "$work/package" --config "$build/CPackConfig.cmake" > "$work/cpack.log" 2>&1 || { cat "$work/cpack.log"; fail "cpack -G DEB failed"; }
deb=$(ls "$work"/package/sandpile_*.deb | head -1)
[ -f "$deb" ] || fail "no .deb was made"
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
for pkg in libgomp1 libc6; do
  echo "$depends" | grep -q "$pkg" || fail "the package does not depend on $pkg"
done
if [ -e "$build/ui/sandpile-gui" ]; then
  echo "$depends" | grep -q "libqt6" || fail "the package does not depend on Qt 6"
  echo "$depends" | grep -q "libvtk9" || fail "the package does not depend on VTK 9"
fi
contents=$(dpkg-deb -c "$deb")
for f in ./usr/bin/sandpile ./usr/share/sandpile/scenes/default.json ./usr/share/applications/sandpile.desktop; do
  echo "$contents" | grep -q " $f\$" || fail "the package lacks $f"
done
echo "test_install: ok ($(basename "$deb"))"
