#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs one UI test script in the real Blender window under Xvfb (Mesa software GL),
# on a 1920x1080 screen: the factory layout gives the Properties editor 333 px.
# usage: run_ui_test.sh BLENDER BUILD_DIR FIXTURE SCRIPT
# An exception at the script's top level exits at once (--python-exit-code);
# a traceback or a SkinKit internal error printed anywhere in the run (a
# handler's, which never changes Blender's exit code) fails it too, and so
# does a run that never reached ui_harness.finish.
set -eu
blender=$1
build=$2
fixture=$3
script=$4
export BLENDER_USER_SCRIPTS="$build"
export PYTHONDONTWRITEBYTECODE=1
export LIBGL_ALWAYS_SOFTWARE=1
log=$(mktemp)
trap 'rm -f "$log"' EXIT
set +e
# timeout: only a guard against a window that never returns (ctest's TIMEOUT is longer).
timeout 300 xvfb-run -a -s "-screen 0 1920x1080x24" "$blender" --factory-startup -noaudio \
  --python-exit-code 1 --addons skinkit "$fixture" --python "$script" 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
set -e
[ "$rc" -eq 0 ] || exit "$rc"
fail() {
  echo "run_ui_test: FAIL $(basename "$script"): $*"
  exit 1
}
grep -qE '^1 passed, 0 failed$' "$log" || fail "exited 0 without reaching ui_harness.finish"
if grep -q -e 'Traceback (most recent call last)' -e 'SkinKit internal error' "$log"; then
  fail "printed a traceback or a SkinKit internal error (an error was swallowed)"
fi
