#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs one Blender test script in background mode with the built add-on enabled.
# usage: run_blender_test.sh BLENDER BUILD_DIR SCRIPT [ARGS...]
# BLENDER is a Blender executable, or bpy:PYTHON for a Python that has PyPI's
# bpy module (official Blender as a module), run through bpy_runner.py.
# BUILD_DIR/addons/skinkit is the staged add-on (cmake --build puts it there).
set -eu
blender=$1
build=$2
script=$3
shift 3
export BLENDER_USER_SCRIPTS="$build"
export PYTHONDONTWRITEBYTECODE=1
case "$blender" in
  bpy:*)
    # Blender as a module reads the user's preferences; keep them out.
    config=$(mktemp -d)
    trap 'rm -rf "$config"' EXIT
    export BLENDER_USER_CONFIG="$config"
    "${blender#bpy:}" "$(dirname "$0")/bpy_runner.py" --addons skinkit "$script" -- "$@"
    ;;
  *)
    exec "$blender" -b --factory-startup -noaudio --python-exit-code 1 --addons skinkit \
      --python "$script" -- "$@"
    ;;
esac
