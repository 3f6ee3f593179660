#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# One virtual environment per Blender-as-a-module version, build/bpy/VERSION,
# with PyPI's bpy (official Blender) and numpy. A version that cannot be
# installed gets build/bpy/VERSION/SKIPPED with the reason instead; ctest
# reports its tests as skipped with that reason, or fails them where
# SKINKIT_REQUIRE_BLENDERS=1 (CI).
# usage: scripts/setup-bpy.sh [--require] [VERSION...]
#   (default: every version of the matrix below, see docs/testing.md)
#   --require  exit 1, after trying every version, when one was skipped.
set -uo pipefail
cd "$(dirname "$0")/.."

# The matrix: the releases the suite is tested with, each with the CPython
# its PyPI wheels are built for and the numpy it is built against. Bump
# together with the README and docs/testing.md.
MATRIX=(4.5 5.2)
declare -A PIN=([4.5]="4.5.18" [5.0]="5.0.1" [5.2]="5.2.4")
declare -A PYTHON=([4.5]="3.11" [5.0]="3.11" [5.2]="3.13")
declare -A NUMPY=([4.5]="numpy<2" [5.0]="numpy<2" [5.2]="numpy>=2")

require=0
if [ "${1:-}" = "--require" ]; then require=1; shift; fi
versions=("$@")
[ ${#versions[@]} -eq 0 ] && versions=("${MATRIX[@]}")

# A working CPython X.Y found the way a user's machine has it: pythonX.Y on
# PATH (run, since a pyenv shim is on PATH even where that version is not
# selected), else the newest pyenv-installed X.Y.* under $PYENV_ROOT
# (default ~/.pyenv).
works() { "$1" -c "import sys, venv; sys.exit(sys.version_info[:2] != ($2,))" >/dev/null 2>&1; }
find_python() {
  local want=$1 candidate
  candidate=$(command -v "python$want" 2>/dev/null) &&
    works "$candidate" "${want/./, }" && { echo "$candidate"; return 0; }
  local root=${PYENV_ROOT:-$HOME/.pyenv}
  for candidate in $(ls -d "$root/versions/$want".* 2>/dev/null | sort -rV); do
    works "$candidate/bin/python$want" "${want/./, }" && { echo "$candidate/bin/python$want"; return 0; }
  done
  return 1
}

skipped=0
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
    skipped=1
  }
  if [ -z "$pin" ]; then skip "no pinned bpy release for Blender $version in scripts/setup-bpy.sh"; continue; fi
  want=${PYTHON[$version]}
  if ! python=$(find_python "$want"); then
    skip "CPython $want not found (python$want on PATH or pyenv's under ${PYENV_ROOT:-~/.pyenv}/versions; PyPI's bpy $pin is built for $want only)"
    continue
  fi
  echo "setup-bpy: installing bpy $pin into $dir with $python"
  if ! log=$("$python" -m venv "$dir" 2>&1); then skip "python$want -m venv failed: ${log##*$'\n'}"; continue; fi
  if ! log=$("$dir/bin/pip" install -q --disable-pip-version-check "bpy==$pin" "${NUMPY[$version]}" 2>&1); then
    rm -rf "$dir/bin" "$dir/lib" "$dir/include"
    skip "pip install bpy==$pin failed: $(printf '%s' "$log" | tail -n 1)"
    continue
  fi
  if ! log=$("$dir/bin/python" -c "import bpy" 2>&1); then
    skip "bpy $pin does not import on this machine: $(printf '%s' "$log" | tail -n 1)"
    continue
  fi
done
if [ $require -eq 1 ] && [ $skipped -eq 1 ]; then
  echo "setup-bpy: a Blender of the matrix is missing (reasons above); it is required here" >&2
  exit 1
fi
exit 0
