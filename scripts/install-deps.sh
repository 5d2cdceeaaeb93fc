#!/usr/bin/env bash
# Installs every build, test and benchmark dependency of Sandpile from Debian's
# apt repositories. Idempotent: packages already present are skipped by apt.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

packages=(
  build-essential cmake ninja-build pkg-config
  libvtk9-dev
  qt6-base-dev qt6-charts-dev libqt6opengl6-dev libgl-dev
  libeigen3-dev libfftw3-dev libxsimd-dev
  libepoxy-dev libegl-dev libgl1-mesa-dri libegl-mesa0 mesa-utils
  nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libomp-dev
  clang libclang-rt-14-dev
  xvfb xauth
  paraview mpi-default-bin
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all packages present"
fi

# ParaView's Python modules. Debian 12's python3-paraview conflicts with
# python3-vtk9, which libvtk9-dev (our build dependency) needs, so apt cannot
# install both. We take python3-paraview from Debian's archive with
# `apt-get download` and unpack it into a private prefix that only
# scripts/pvbatch.sh puts on PYTHONPATH; nothing of the system is replaced.
pv_prefix=/opt/sandpile/paraview-python
if [ ! -d "$pv_prefix/usr/lib/python3/dist-packages/paraview" ]; then
  echo "install-deps: unpacking python3-paraview into $pv_prefix"
  tmp=$(mktemp -d)
  chmod 777 "$tmp"
  (cd "$tmp" && apt-get download -qq python3-paraview)
  $SUDO mkdir -p "$pv_prefix"
  $SUDO dpkg-deb -x "$tmp"/python3-paraview_*.deb "$pv_prefix"
  rm -rf "$tmp"
fi
