#!/usr/bin/env bash
# Installs the peer DEM codes that `sandpile bench` compares against, from
# Debian 12's apt repositories: LIGGGHTS 3.8.0 (package liggghts, binary
# `liggghts`) and LAMMPS stable 2022-01-06 (package lammps, binary `lmp`).
# Idempotent: packages already present are skipped.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

packages=(liggghts lammps)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "install-peers: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-peers: all packages present"
fi

for b in liggghts lmp; do
  if ! command -v "$b" >/dev/null 2>&1; then
    echo "install-peers: '$b' not on PATH after installing" >&2
    exit 1
  fi
done
echo "install-peers: liggghts at $(command -v liggghts), lmp at $(command -v lmp)"
