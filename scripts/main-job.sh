#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The main job: set up, build, then bake the humanoid fixture with SkinKit's
# LBS and DQS side by side in background mode and print the figures.
# usage: scripts/main-job.sh [FIXTURE.blend] [-- bake_compare options]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
fixture=${1:-blend_fixtures/03_humanoid.blend}
[ $# -gt 0 ] && shift
BLENDER_USER_SCRIPTS="$PWD/build" blender -b --factory-startup -noaudio --python-exit-code 1 \
  "$fixture" --addons skinkit --python scripts/bake_compare.py "$@"
