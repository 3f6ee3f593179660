#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The live-update benchmark (benchmarks/blender_live_update.py) on every
# Blender this checkout tests: the `blender` binary and each Blender-as-a-
# module environment in build/bpy/VERSION (scripts/setup.sh --with-bpy).
# usage: scripts/bench-live.sh [benchmark options, e.g. --vertices 50000 1000000]
set -euo pipefail
cd "$(dirname "$0")/.."
export BLENDER_USER_SCRIPTS="$PWD/build"
bench=benchmarks/blender_live_update.py
echo "== $(blender --version 2>/dev/null | head -n 1) (binary)"
blender -b --factory-startup -noaudio --python-exit-code 1 --addons skinkit --python "$bench" -- "$@"
for python in build/bpy/*/bin/python; do
  [ -x "$python" ] || continue
  echo "== Blender $("$python" -c 'import importlib.metadata as m; print(m.version("bpy"))') (bpy module)"
  BLENDER_USER_CONFIG=$(mktemp -d) "$python" tests/blender/bpy_runner.py --addons skinkit "$bench" -- "$@"
done
