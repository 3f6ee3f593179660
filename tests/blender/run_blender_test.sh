#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Runs one Blender test script in background mode with the built add-on enabled.
# usage: run_blender_test.sh BLENDER BUILD_DIR SCRIPT [ARGS...]
# BLENDER is a Blender executable, or bpy:PYTHON for a Python that has PyPI's
# bpy module (official Blender as a module), run through bpy_runner.py.
# BUILD_DIR/addons/skinkit is the staged add-on (cmake --build puts it there).
#
# Exits as the script did (0 pass, 77 skipped: ctest's SKIP_RETURN_CODE), but
# fails a script that exited 0 or 77 without reaching harness.run (no test
# ran), or whose whole output, Blender's own included, holds more tracebacks
# or SkinKit internal errors than its tests declared (harness.expect_traceback):
# a handler's exception never changes Blender's exit code by itself.
set -eu
blender=$1
build=$2
script=$3
shift 3
export BLENDER_USER_SCRIPTS="$build"
export PYTHONDONTWRITEBYTECODE=1
log=$(mktemp)
config=$(mktemp -d)  # Blender as a module reads the user's preferences; keep them out.
trap 'rm -rf "$log" "$config"' EXIT

run_script() {
  case "$blender" in
    bpy:*)
      BLENDER_USER_CONFIG="$config" \
        "${blender#bpy:}" "$(dirname "$0")/bpy_runner.py" --addons skinkit "$script" -- "$@"
      ;;
    *)
      "$blender" -b --factory-startup -noaudio --python-exit-code 1 --addons skinkit \
        --python "$script" -- "$@"
      ;;
  esac
}

set +e
run_script "$@" 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
set -e
[ "$rc" -eq 0 ] || [ "$rc" -eq 77 ] || exit "$rc"

fail() {
  echo "run_blender_test: FAIL $(basename "$script"): $*"
  exit 1
}
summary=$(grep -E '^harness: [0-9]+ tests ran, [0-9]+ expected tracebacks, [0-9]+ expected internal errors$' "$log" | tail -n 1 || true)
[ -n "$summary" ] || fail "exited $rc without running its tests (harness.run never finished)"
read -r ran declared_tb declared_ie <<<"$(echo "$summary" | tr -cs '0-9' ' ')"
[ "$ran" -gt 0 ] || fail "ran no test"
tracebacks=$(grep -c 'Traceback (most recent call last)' "$log" || true)
[ "$tracebacks" -le "$declared_tb" ] || \
  fail "printed $tracebacks tracebacks, its tests expected $declared_tb (an error was swallowed)"
internal=$(grep -c 'SkinKit internal error' "$log" || true)
[ "$internal" -le "$declared_ie" ] || \
  fail "printed $internal SkinKit internal errors, its tests expected $declared_ie"
exit "$rc"
