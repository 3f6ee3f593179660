#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# One virtual environment per Blender-as-a-module version, build/bpy/VERSION,
# with PyPI's bpy (official Blender) and numpy. A version that cannot be
# installed gets build/bpy/VERSION/SKIPPED with the reason instead; ctest
# reports its tests as skipped with that reason.
# usage: scripts/setup-bpy.sh [VERSION...]   (default: 4.5 5.0)
set -uo pipefail
cd "$(dirname "$0")/.."

# The releases the suite is tested with; bump together with the README.
declare -A PIN=([4.5]="4.5.15" [5.0]="5.0.1")

versions=("$@")
[ ${#versions[@]} -eq 0 ] && versions=(4.5 5.0)
for version in "${versions[@]}"; do
  dir="build/bpy/$version"
  pin=${PIN[$version]:-}
  if [ -x "$dir/bin/python" ] && [ ! -e "$dir/SKIPPED" ] &&
     [ "$("$dir/bin/python" -c 'import importlib.metadata as m; print(m.version("bpy"))' 2>/dev/null)" = "$pin" ]; then
    echo "setup-bpy: bpy $pin ready in $dir"
    continue
  fi
  rm -rf "$dir"
  mkdir -p "$dir"
  skip() {
    echo "setup-bpy: bpy $version skipped: $1"
    printf '%s\n' "$1" > "$dir/SKIPPED"
  }
  if [ -z "$pin" ]; then skip "no pinned bpy release for Blender $version in scripts/setup-bpy.sh"; continue; fi
  python=$(command -v python3.11 || true)
  if [ -z "$python" ]; then skip "CPython 3.11 not found (PyPI's bpy $pin is built for 3.11 only)"; continue; fi
  echo "setup-bpy: installing bpy $pin into $dir"
  if ! log=$("$python" -m venv "$dir" 2>&1); then skip "python3.11 -m venv failed: ${log##*$'\n'}"; continue; fi
  if ! log=$("$dir/bin/pip" install -q --disable-pip-version-check "bpy==$pin" "numpy<2" 2>&1); then
    rm -rf "$dir/bin" "$dir/lib" "$dir/include"
    skip "pip install bpy==$pin failed: $(printf '%s' "$log" | tail -n 1)"
    continue
  fi
  if ! log=$("$dir/bin/python" -c "import bpy" 2>&1); then
    skip "bpy $pin does not import on this machine: $(printf '%s' "$log" | tail -n 1)"
    continue
  fi
done
exit 0
