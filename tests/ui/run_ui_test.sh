#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs one UI test script in the real Blender window under Xvfb (Mesa software GL),
# on a 1920x1080 screen: the factory layout gives the Properties editor 333 px.
# usage: run_ui_test.sh BLENDER BUILD_DIR FIXTURE SCRIPT
set -eu
blender=$1
build=$2
fixture=$3
script=$4
export BLENDER_USER_SCRIPTS="$build"
export PYTHONDONTWRITEBYTECODE=1
export LIBGL_ALWAYS_SOFTWARE=1
exec timeout 300 xvfb-run -a -s "-screen 0 1920x1080x24" "$blender" --factory-startup -noaudio \
  --addons skinkit "$fixture" --python "$script"
