#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Every test: set up and build (with one Blender-as-a-module environment per
# tested release, see scripts/setup.sh), then ctest: C++ unit tests,
# plain-Python tests, and the Blender tests on every Blender version; then,
# unless ctest was given arguments or SKINKIT_HARDEN=0, scripts/harden.sh
# (sanitizer builds and fuzzing, ~10 minutes on 2 cores).
# Extra arguments go to ctest, e.g. -L cpp or -L blender-4.5.
# A Blender of the matrix that cannot be installed here (docs/testing.md) is
# skipped with the reason printed; with SKINKIT_REQUIRE_BLENDERS=1 (.ci/run)
# it fails the run instead.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --with-bpy

echo "Blender versions under test:"
missing=0
if binary=$(blender --version 2>/dev/null | head -n 1) && [ -n "$binary" ]; then
  echo "  $binary (binary)"
else
  echo "  Blender binary: MISSING: 'blender --version' failed"
  missing=1
fi
for dir in build/bpy/*/; do
  [ -d "$dir" ] || continue
  version=$(basename "$dir")
  if [ -e "$dir/SKIPPED" ]; then
    echo "  Blender $version: SKIPPED: $(cat "$dir/SKIPPED")"
    missing=1
  else
    echo "  Blender $("$dir/bin/python" -c 'import importlib.metadata as m; print(m.version("bpy"))') (bpy module)"
  fi
done
if [ $missing -eq 1 ] && [ "${SKINKIT_REQUIRE_BLENDERS:-0}" = 1 ]; then
  echo "test: every Blender of the matrix is required (SKINKIT_REQUIRE_BLENDERS=1); see above" >&2
  exit 1
fi

status=0
ctest --test-dir build --output-on-failure -j"$(nproc)" "$@" || status=$?

if [ $# -eq 0 ] && [ "${SKINKIT_HARDEN:-1}" != 0 ]; then
  scripts/harden.sh || status=1
fi
exit $status
