#!/usr/bin/env bash
# Regenerate every SkinKit .blend fixture in this folder.
# Uses $BLENDER if set, otherwise the `blender` found on PATH.
# Each NN_*.py script writes NN_*.blend next to itself; works from any cwd.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
blender_bin="${BLENDER:-blender}"

if ! command -v "$blender_bin" >/dev/null 2>&1; then
    echo "regenerate.sh: Blender not found (set BLENDER or put blender on PATH)" >&2
    exit 1
fi

shopt -s nullglob
scripts=("$here"/[0-9][0-9]_*.py)
if [ ${#scripts[@]} -eq 0 ]; then
    echo "regenerate.sh: no fixture scripts found" >&2
    exit 1
fi

for script in "${scripts[@]}"; do
    echo "== $(basename "$script")"
    "$blender_bin" -b --factory-startup -noaudio --python-exit-code 1 --python "$script"
done
echo "All ${#scripts[@]} fixtures regenerated."
