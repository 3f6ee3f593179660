#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Installs what SkinKit needs from Debian 12's packages (only what is missing),
# then configures and builds into build/. Run as root or with sudo available.
# usage: scripts/setup.sh [--with-bpy]
#   --with-bpy  also make one virtual environment per Blender-as-a-module
#               version in SKINKIT_BPY_VERSIONS (default: the matrix in
#               scripts/setup-bpy.sh) under build/bpy/VERSION, for the Blender
#               tests on those versions (SKINKIT_BPY_VERSIONS="" for none).
#               With SKINKIT_REQUIRE_BLENDERS=1 (CI) a version that cannot be
#               installed fails setup, with the reason.
set -euo pipefail
cd "$(dirname "$0")/.."

with_bpy=0
[ "${1:-}" = "--with-bpy" ] && with_bpy=1

PACKAGES=(cmake make g++ blender libglm-dev libeigen3-dev libosd-dev libgtest-dev libbenchmark-dev python3-numpy python3-pytest
          xvfb xauth libgl1-mesa-dri
          clang-14 libclang-rt-14-dev)  # scripts/harden.sh: sanitizers, libFuzzer
# PyPI's bpy wheels: CPython 3.11 in a venv (4.5), and the X/GL libraries they
# link. 5.1 and later are built for CPython 3.13, which Debian 12 does not
# package: scripts/setup-bpy.sh looks for one on PATH or installed by pyenv.
BPY_PACKAGES=(python3.11 python3.11-venv libgl1 libglx0 libice6 libsm6 libx11-6 libxext6 libxfixes3
              libxi6 libxkbcommon0 libxrender1)
[ $with_bpy -eq 1 ] && PACKAGES+=("${BPY_PACKAGES[@]}")
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${missing[@]}"
fi

if [ $with_bpy -eq 1 ] && [ "${SKINKIT_BPY_VERSIONS-unset}" != "" ]; then
  require=()
  [ "${SKINKIT_REQUIRE_BLENDERS:-0}" = 1 ] && require=(--require)
  # shellcheck disable=SC2086  # one argument per version; none: the matrix
  scripts/setup-bpy.sh "${require[@]}" ${SKINKIT_BPY_VERSIONS-}
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"
