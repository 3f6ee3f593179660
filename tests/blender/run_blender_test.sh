#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs one Blender test script in background mode with the built add-on enabled.
# usage: run_blender_test.sh BLENDER BUILD_DIR SCRIPT [ARGS...]
# BUILD_DIR/addons/skinkit is the staged add-on (cmake --build puts it there).
set -eu
blender=$1
build=$2
script=$3
shift 3
export BLENDER_USER_SCRIPTS="$build"
export PYTHONDONTWRITEBYTECODE=1
exec "$blender" -b --factory-startup -noaudio --python-exit-code 1 --addons skinkit \
  --python "$script" -- "$@"
